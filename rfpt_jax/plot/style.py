"""Colours and scales shared by the figures."""

from __future__ import annotations

import numpy as np

REGIME_COLORS = {
    "monotone": "#2c7fb8",
    "precursor": "#7fcdbb",
    "periodic": "#fdae61",
    "chaotic": "#d7191c",
    "divergent": "#404040",
    "spurious": "#984ea3",
}
CATEGORICAL_MAX = 12  #: axes with at most this many values are drawn as categories
LYAPUNOV_PERCENTILES = (2.0, 98.0)  #: colour range of the Lyapunov map over the bounded points


def regime_colors(codes: np.ndarray, names: dict) -> list:
    """The regime colour of each code (``names``: code -> regime name; unknown: grey)."""
    return [REGIME_COLORS.get(names.get(int(c), ""), "#cccccc") for c in codes]
