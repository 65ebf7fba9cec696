"""The period-doubling cascade, followed automatically: continue a cycle to its first flip, switch
to the doubled cycle, continue that to its flip, and so on (:func:`cascade`).

With ``a_k`` the flip of the ``2^{k-1} p``-cycle, the Feigenbaum ratio estimates are
``delta_k = (a_{k+1} - a_k) / (a_{k+2} - a_{k+1})`` (tending to 4.6692016091... for maps with a
quadratic extremum) and the accumulation point is extrapolated geometrically from the last two
flips, ``a_inf = a_n + (a_n - a_{n-1}) / (delta - 1)`` with the last ``delta``.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional

import numpy as np

from rfpt_jax.bifurcation.branch import (
    Bounds,
    ContinuationSettings,
    continue_cycles,
    parameter_bounds,
    switch_at_flip,
)
from rfpt_jax.bifurcation.cycles import Map, segment_count
from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve, SpecialPoint


def feigenbaum_ratios(flips: np.ndarray) -> np.ndarray:
    """``delta_k = (a_{k+1} - a_k) / (a_{k+2} - a_{k+1})``."""
    gaps = np.diff(np.asarray(flips, float))
    return gaps[:-1] / gaps[1:] if gaps.size >= 2 else np.zeros(0)


def accumulation_point(flips: np.ndarray) -> float:
    """Geometric extrapolation of the flips to their limit (NaN with fewer than three)."""
    flips = np.asarray(flips, float)
    deltas = feigenbaum_ratios(flips)
    if deltas.size == 0:
        return float("nan")
    return float(flips[-1] + (flips[-1] - flips[-2]) / (deltas[-1] - 1.0))


def _first_flip(curve: ContinuedCurve, along: str, beyond: float, direction: int) -> Optional[SpecialPoint]:
    flips = [s for s in curve.special if s.label == "PD" and (s.params[along] - beyond) * direction > 0]
    if not flips:
        return None
    return min(flips, key=lambda s: abs(s.params[along] - beyond))


def _level_settings(settings: ContinuationSettings, length: float, period: int) -> ContinuationSettings:
    """Step sizes for the branch of ``period``-cycles, scaled by the length (in ``(x_0, a)``) of the
    previous branch from its start to its flip; multiple shooting spreads that over the segments."""
    ds_max = length * np.sqrt(segment_count(period, settings.max_segments)) / 4.0
    arclength = settings.arclength._replace(ds0=ds_max / 8.0, ds_max=ds_max, ds_min=ds_max * 1e-7)
    return ContinuationSettings(arclength, settings.max_segments, ("PD",), settings.locate_tol, settings.smooth_delta)


def _distance(curve: ContinuedCurve, point: SpecialPoint, along: str) -> float:
    start = np.concatenate([curve.x[0], [curve.params[along][0]]])
    end = np.concatenate([np.asarray(point.x, float), [point.params[along]]])
    return float(np.linalg.norm(end - start))


def cascade(
    F: Map,
    x0,
    params: Mapping[str, Any],
    along: str,
    bounds: Bounds,
    depth: int = 10,
    period: int = 1,
    settings: ContinuationSettings = ContinuationSettings(),
    direction: int = 1,
) -> Cascade:
    """Follow the period-doubling cascade of the ``period``-cycle through ``x0`` at ``params`` as
    ``params[along]`` moves in ``direction`` (+1: increasing): up to ``depth`` flips, fewer where a
    branch ends first (bounds, or the flips come closer than double precision resolves). Each
    flip is located to about 1e-13 on its branch; see :class:`~rfpt_jax.bifurcation.types.Cascade`.
    """
    lo, hi = parameter_bounds(bounds, along)
    start = float(params[along])
    first = continue_cycles(F, x0, params, along, (lo, hi), period, settings)
    branches = [first]
    flip = _first_flip(first, along, start, direction)
    flips: list[float] = []
    while flip is not None and len(flips) < depth:
        flips.append(flip.params[along])
        # the first branch spans the whole bounds; a switched one starts at the previous flip
        length = _distance(branches[-1], flip, along) / (4.0 if len(branches) == 1 else 1.0)
        if len(flips) >= 2:
            gap = abs(flips[-1] - flips[-2])
            if gap < 1e-12 * (1.0 + abs(flips[-1])):
                break  # closer than double precision resolves
            # the next flip lies about gap / 4.67 further on
            lo_k, hi_k = (flips[-1], flips[-1] + gap) if direction > 0 else (flips[-1] - gap, flips[-1])
        else:
            lo_k, hi_k = (flips[-1], hi) if direction > 0 else (lo, flips[-1])
        level = _level_settings(settings, length, 2 * flip.period)
        pad = 1e-3 * (hi_k - lo_k)
        doubled = switch_at_flip(F, flip, along, (lo_k - pad, hi_k + pad), level)
        branches.append(doubled)
        flip = _first_flip(doubled, along, flips[-1], direction)
    flips_array = np.asarray(flips, float)
    return Cascade(
        along=along,
        flips=flips_array,
        deltas=feigenbaum_ratios(flips_array),
        accumulation=accumulation_point(flips_array),
        branches=tuple(branches),
    )
