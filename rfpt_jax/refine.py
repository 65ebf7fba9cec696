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

import contextlib
import json
from typing import Callable, Optional

import numpy as np

from rfpt_jax.storage import FILL, _early
from rfpt_jax.sweep import INDEX, chunk_layout, field_specs, run_chunks

GROUP = "refined"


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


class PointSet:
    """A list of grid points with :class:`rfpt_jax.sweep.Grid`'s ``size`` / ``params`` interface."""

    def __init__(self, coords: dict[str, np.ndarray], base: dict[str, float], index: np.ndarray):
        self.coords, self.base, self.index = coords, dict(base), np.asarray(index, np.int64)
        self.size = len(self.index)

    def params(self, start: int, n: int, dtype) -> dict[str, np.ndarray]:
        sel = np.minimum(np.arange(start, start + n), self.size - 1)
        out = {k: np.full(n, v, dtype) for k, v in self.base.items()}
        for k, v in self.coords.items():
            out[k] = v[sel].astype(dtype)
        out[INDEX] = self.index[sel]
        return out


def level_points(axes: dict[str, np.ndarray], log: dict[str, bool], base, F: np.ndarray, factor: int) -> PointSet:
    """The :class:`PointSet` of indices ``F`` of the grid refined ``factor`` times (``k^l``)."""
    shape = tuple(len(v) for v in axes.values())
    fine = {k: fine_axis(v, factor, log.get(k, False)) for k, v in axes.items()}
    coords = {k: fine[k][F[:, d]] for d, k in enumerate(axes)}
    flat = np.ravel_multi_index(F.T, fine_shape(shape, factor)) if len(F) else np.zeros(0, np.int64)
    return PointSet(coords, base, flat)


def _level_group(root, name: str, points: PointSet, F: np.ndarray, specs, chunk: int, factor: int, shape):
    g = root.create_group(name)
    g.attrs["factor"] = factor
    g.attrs["fine_shape"] = json.dumps(list(fine_shape(shape, factor)))
    g.attrs["complete"] = False
    g.create_dataset("fine_index", data=F.astype(np.int64))
    for k, v in points.coords.items():
        g.create_dataset(k, data=v)
    for k, s in specs.items():
        dt = np.dtype(s.dtype)
        g.create_dataset(k, shape=(points.size, *s.trailing), dtype=dt, fillvalue=FILL[dt.kind], dcpl=_early())
    chunk, n_chunks = chunk_layout(points.size, chunk)
    done = g.create_dataset("chunks_done", shape=(n_chunks,), dtype="u1", fillvalue=0, dcpl=_early())
    done.attrs["chunk_size"] = chunk
    return g


def sweep_levels(h5, problem, grid, *, factor: int, levels: int, log: dict[str, bool], chunk: int, dtype,
                 n_devices: int, deferred: Callable = contextlib.nullcontext) -> int:
    """Compute (or finish) refinement levels ``1 .. levels`` of an open result file whose coarse
    ``regime`` is complete; ``deferred()``: a context in which writes are not interrupted.
    Returns the number of refined points stored."""
    with deferred():
        if GROUP in h5 and "fine_index" in h5[GROUP]:  # the one-level layout: start over
            del h5[GROUP]
        root = h5.require_group(GROUP)
        root.attrs.update({"factor": factor, "levels": levels,
                           "log_axes": json.dumps(sorted(k for k, v in log.items() if v))})
    maps = LevelMaps(h5["regime"][()], factor)
    specs = field_specs(problem, grid.base, dtype)
    total = 0
    for level in range(1, levels + 1):
        name, K = f"level{level}", factor**level
        g = root.get(name)
        if g is None or not g.attrs["complete"]:
            F = maps.next_indices()
            if g is not None and not np.array_equal(g["fine_index"][()], F):
                with deferred():
                    del root[name]
                g = None
            points = level_points(grid.axes, log, grid.base, F, K)
            if g is None:
                with deferred():
                    g = _level_group(root, name, points, F, specs, chunk, K, grid.shape)
            done = g["chunks_done"]
            size = int(done.attrs["chunk_size"])

            def write(i, start, stop, res, g=g, done=done):
                with deferred():
                    for k, v in res.items():
                        g[k][start:stop] = v
                    h5.flush()
                    done[i] = 1
                    h5.flush()

            todo = np.flatnonzero(done[()] == 0).tolist()
            if todo:
                run_chunks(problem, points, chunk=size, dtype=dtype, n_devices=n_devices, on_chunk=write, todo=todo)
            with deferred():
                g.attrs["complete"] = True
                h5.flush()
        maps.add(g["fine_index"][()], g["regime"][()])
        total += len(g["regime"])
    return total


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


def regime_map(path, level: Optional[int] = None, fixed: Optional[dict[str, int]] = None):
    """Rasterise the regime map of a refinement level (default: the finest complete one).

    Returns ``(regime, axes)``: every point of the level grid takes the regime computed there,
    else that of its owner on the next coarser map (:class:`LevelMaps`). ``fixed``: axis name ->
    *coarse* index for axes to hold at one coarse value (the result keeps them with length 1),
    so a 2-D slice of a many-axis grid costs only its own points. Without a ``refined`` group:
    the coarse map (``level`` must then be 0 or None).
    """
    import h5py

    from rfpt_jax.storage import load_result

    res = load_result(path, fields=["regime"])
    with h5py.File(path, "r") as f:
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
