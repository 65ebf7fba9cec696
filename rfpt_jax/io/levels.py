"""Refinement levels in a result file (group ``refined``): which are complete, and the rasterised
regime map of a level (the algorithm is :mod:`rfpt_jax.analysis.refinement`)."""

from __future__ import annotations

import json
from typing import Optional

import numpy as np

from rfpt_jax.analysis.refinement import LevelMaps, fine_axis

GROUP = "refined"


def _complete_groups(f) -> list:
    """The groups of the complete refinement levels of an open result file, coarsest first."""
    if GROUP not in f:
        return []
    g = f[GROUP]
    if "fine_index" in g:  # one-level layout
        return [g]
    out = []
    for level in range(1, int(g.attrs["levels"]) + 1):
        lv = g.get(f"level{level}")
        if lv is None or not lv.attrs["complete"]:
            break
        out.append(lv)
    return out


def level_count(f) -> int:
    """How many complete refinement levels an open result file holds (0: none)."""
    return len(_complete_groups(f))


def read_levels(f) -> tuple[int, list[tuple[int, np.ndarray, np.ndarray]]]:
    """``(k, [(k^l, fine_index, regime) for every complete level])`` of an open result file
    (``(1, [])`` without refinement)."""
    groups = _complete_groups(f)
    k = int(f[GROUP].attrs["factor"]) if GROUP in f else 1
    return k, [(int(g.attrs["factor"]), g["fine_index"][()], g["regime"][()]) for g in groups]


def level_regime_map(path, level: Optional[int] = None, fixed: Optional[dict[str, int]] = None):
    """Rasterise the regime map of a refinement level (default: the finest complete one).

    Returns ``(regime, axes)``: every point of the level grid takes the regime computed there,
    else that of its owner on the next coarser map (:class:`LevelMaps`). ``fixed``: axis name ->
    *coarse* index for axes to hold at one coarse value (the result keeps them with length 1),
    so a 2-D slice of a many-axis grid costs only its own points. Without a ``refined`` group:
    the coarse map (``level`` must then be 0 or None).
    """
    from rfpt_jax.io.storage import load_result, open_result

    res = load_result(path, fields=["regime"])
    with open_result(path) as f:
        k, found = read_levels(f)
        log = set(json.loads(f[GROUP].attrs["log_axes"])) if GROUP in f else set()
    level = len(found) if level is None else int(level)
    if not 0 <= level <= len(found):
        raise ValueError(f"{path} has {len(found)} complete refinement level(s); level {level} is not among them")
    maps = LevelMaps(res.data["regime"], k)
    for _, F, reg in found[:level]:
        maps.add(F, reg)
    K = k**level
    fixed = dict(fixed or {})
    axes, ranges = {}, []
    for name, values in res.axes.items():
        if name in fixed:
            i = int(fixed[name])
            axes[name], idx = values[i : i + 1].astype(np.float64), np.array([i * K])
        else:
            axes[name] = fine_axis(values, K, name in log)
            idx = np.arange(len(axes[name]))
        ranges.append(idx)
    F = np.stack([r.ravel() for r in np.meshgrid(*ranges, indexing="ij")], axis=1)
    return maps.value(level, F).reshape(tuple(len(r) for r in ranges)), axes
