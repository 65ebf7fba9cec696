"""Adaptive refinement of regime boundaries (config ``refine: {factor: k, levels: L}``).

After the coarse sweep, every grid point whose regime differs from one of its axis neighbours is
a *boundary point*; its cell is re-swept at ``k`` times the resolution (level 1). Level ``l``
repeats this on the level-``(l - 1)`` map: its boundary points (points of that map whose axis
neighbours differ) get their cells swept at ``k^l`` times the coarse resolution.

**Fine grids.** Level ``l`` has ``(n - 1) K + 1`` values per axis of ``n`` values, ``K = k^l``
(axes of length 1 stay): fine index ``F`` lies between coarse values ``F // K`` and
``F // K + 1``, interpolated linearly, or geometrically for ``logspace`` axes; fine index
``i K`` is coarse value ``i`` exactly, and level-``l`` index ``j k`` is level-``(l - 1)`` index
``j`` with bit-identical coordinates. The cell of a level-``(l - 1)`` point ``P`` holds the
level-``l`` indices nearest to it, ``(F + k // 2) // k == P``, so cells tile the grid.

**Level maps.** The map of level ``l`` gives every level-``l`` index the regime computed there,
else the regime of its owner ``(F + k // 2) // k`` on the map of level ``l - 1`` (the coarse map
at level 0). Two axis neighbours that are both painted from level ``l - 1`` have owners that are
equal or neighbours; owners of different regimes are boundary points, whose cells are
computed. So the boundary points of a level map lie among its computed points and their axis
neighbours, and each level costs in proportion to the boundary, not to the fine grid
(:class:`LevelMaps`).

Refined points are computed with their level-``l`` flat index as ``_index`` (noise streams), so
they equal a direct sweep of the level-``l`` grid bit for bit. A level-``l`` point that
coincides with a point of a coarser level is computed again (its ``_index`` differs).

File layout: group ``refined`` (attributes ``factor`` = ``k``, ``levels`` = ``L``, ``log_axes``)
with one group ``level1 .. levelL`` per level (attributes ``factor`` = ``k^l``, ``fine_shape``,
``complete``): ``fine_index`` (points, ndim) int64 in C order of the level grid, one flat
dataset per axis (the points' coordinates) and per result field (points + trailing
dimensions), and ``chunks_done`` (uint8 per chunk, attribute ``chunk_size``) written after each
chunk's data: an interrupted refinement resumes with the chunks it is missing, level by level.
Files of the one-level layout (``fine_index`` directly in ``refined``) are read as level 1.
"""

from __future__ import annotations

import numpy as np


def fine_axis(values: np.ndarray, factor: int, log: bool) -> np.ndarray:
    """The ``(n - 1) k + 1`` values of one fine axis (coarse values exactly at ``i k``)."""
    values = np.asarray(values, np.float64)
    n = len(values)
    if n == 1:
        return values.copy()
    F = np.arange((n - 1) * factor + 1)
    i0 = np.minimum(F // factor, n - 2)
    t = (F - i0 * factor) / factor
    v0, v1 = values[i0], values[i0 + 1]
    if log:
        mid = np.exp(np.log(v0) + t * (np.log(v1) - np.log(v0)))
    else:
        mid = v0 + t * (v1 - v0)
    return np.where(t == 0, v0, np.where(t == 1, v1, mid))


def fine_shape(shape: tuple[int, ...], factor: int) -> tuple[int, ...]:
    return tuple((n - 1) * factor + 1 for n in shape)


def boundary(regime: np.ndarray) -> np.ndarray:
    """Points whose regime differs from an axis neighbour (both sides are marked)."""
    b = np.zeros(regime.shape, bool)
    for ax in range(regime.ndim):
        d = np.diff(regime, axis=ax) != 0
        lo = [slice(None)] * regime.ndim
        hi = [slice(None)] * regime.ndim
        lo[ax], hi[ax] = slice(0, -1), slice(1, None)
        b[tuple(lo)] |= d
        b[tuple(hi)] |= d
    return b


def _unique_rows(F: np.ndarray, shape) -> np.ndarray:
    """Distinct in-bounds indices ``(points, ndim)`` of a grid of ``shape``, in C order."""
    F = F[np.all((F >= 0) & (F < np.array(shape)), axis=1)]
    if not len(F):
        return np.zeros((0, len(shape)), np.int64)
    flat = np.unique(np.ravel_multi_index(F.T, shape))
    return np.stack(np.unravel_index(flat, shape), axis=1).astype(np.int64)


def cells(points: np.ndarray, shape: tuple[int, ...], factor: int) -> np.ndarray:
    """Indices ``(points, ndim)`` (C order) of the cells of ``points`` (indices of a grid of
    ``shape``) on the grid refined ``factor`` times."""
    offsets = [np.arange(-(factor // 2), factor - factor // 2) if n > 1 else np.zeros(1, int) for n in shape]
    cell = np.stack([o.ravel() for o in np.meshgrid(*offsets, indexing="ij")], axis=1)  # (cell, ndim)
    scale = np.array([factor if n > 1 else 0 for n in shape])
    F = (np.asarray(points, np.int64) * scale)[:, None, :] + cell[None, :, :]
    return _unique_rows(F.reshape(-1, len(shape)), fine_shape(shape, factor))


def refined_indices(regime: np.ndarray, factor: int) -> np.ndarray:
    """Fine-grid indices ``(points, ndim)`` of the cells of every boundary point (C order)."""
    return cells(np.argwhere(boundary(regime)), regime.shape, factor)


class LevelMaps:
    """The coarse regime map and the computed points of levels ``1 .. len(levels)``.

    :meth:`value` evaluates the map of any level at any of its indices without forming the
    dense fine grid; :meth:`next_indices` gives the points the next level computes.
    """

    def __init__(self, coarse: np.ndarray, factor: int):
        self.coarse, self.k = np.asarray(coarse), int(factor)
        self.levels: list[tuple[np.ndarray, np.ndarray]] = []  # (sorted flat indices, regimes)

    def shape(self, level: int) -> tuple[int, ...]:
        return fine_shape(self.coarse.shape, self.k**level)

    def add(self, F: np.ndarray, regime: np.ndarray) -> None:
        """Computed points ``F`` ``(points, ndim)`` of the next level and their regimes."""
        shape = self.shape(len(self.levels) + 1)
        flat = np.ravel_multi_index(np.asarray(F).T, shape) if len(F) else np.zeros(0, np.int64)
        order = np.argsort(flat)
        self.levels.append((flat[order], np.asarray(regime)[order]))

    def owner(self, F: np.ndarray, level: int) -> np.ndarray:
        """The level-``(level - 1)`` point whose cell holds level-``level`` index ``F``."""
        prev = np.array(self.shape(level - 1))
        return np.minimum((F + self.k // 2) // self.k, prev - 1)

    def value(self, level: int, F: np.ndarray) -> np.ndarray:
        """Regimes of the level-``level`` map at indices ``F`` ``(points, ndim)``."""
        F = np.asarray(F, np.int64).reshape(-1, self.coarse.ndim)
        if level == 0:
            return self.coarse[tuple(F.T)]
        flat_l, reg_l = self.levels[level - 1]
        out = np.empty(len(F), self.coarse.dtype)
        hit = np.zeros(len(F), bool)
        if len(flat_l):
            flat = np.ravel_multi_index(F.T, self.shape(level))
            pos = np.minimum(np.searchsorted(flat_l, flat), len(flat_l) - 1)
            hit = flat_l[pos] == flat
            out[hit] = reg_l[pos[hit]]
        if not hit.all():
            out[~hit] = self.value(level - 1, self.owner(F[~hit], level))
        return out

    def boundary_points(self, level: int) -> np.ndarray:
        """Indices ``(points, ndim)`` of the level map's points whose axis neighbours differ."""
        if level == 0:
            return np.argwhere(boundary(self.coarse))
        shape = self.shape(level)
        flat_l, _ = self.levels[level - 1]
        I = np.stack(np.unravel_index(flat_l, shape), axis=1) if len(flat_l) else np.zeros((0, len(shape)), np.int64)
        steps = [np.eye(len(shape), dtype=np.int64)[ax] for ax in range(len(shape)) if shape[ax] > 1]
        cand = _unique_rows(np.concatenate([I] + [I + s for s in steps] + [I - s for s in steps]), shape)
        v = self.value(level, cand)
        mark = np.zeros(len(cand), bool)
        for s in steps:
            for nb in (cand + s, cand - s):
                inside = np.all((nb >= 0) & (nb < np.array(shape)), axis=1)
                mark[inside] |= self.value(level, nb[inside]) != v[inside]
        return cand[mark]

    def next_indices(self) -> np.ndarray:
        """Level-``(len(levels) + 1)`` indices to compute: the cells of the last map's boundary points."""
        level = len(self.levels)
        return cells(self.boundary_points(level), self.shape(level), self.k)
