"""Adaptive refinement of regime boundaries (config ``refine: {factor: k, levels: 1}``).

After the coarse sweep, every grid point whose regime differs from one of its axis neighbours is
a *boundary point*; its cell is re-swept at ``k`` times the resolution. The *fine grid* has
``(n - 1) k + 1`` values per axis of ``n`` values (axes of length 1 stay): fine index ``F``
lies between coarse values ``F // k`` and ``F // k + 1``, interpolated linearly, or
geometrically for ``logspace`` axes; fine index ``i k`` is coarse value ``i`` exactly. The cell
of coarse point ``i`` holds the fine indices nearest to it, ``(F + k // 2) // k == i``, so cells
tile the fine grid and :func:`regime_map` can paint the coarse regimes and overwrite the refined
cells. Refined points are computed with their *fine-grid* flat index as ``_index`` (noise
streams), so they equal a direct sweep of the fine grid bit for bit.

File layout: group ``refined`` with attributes ``factor``, ``fine_shape``; ``fine_index``
(points, ndim) int64; one flat dataset per axis (the points' coordinates) and per result field
(points + trailing dimensions).
"""

from __future__ import annotations

import json

import numpy as np

from rfpt_jax.sweep import INDEX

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


def refined_indices(regime: np.ndarray, factor: int) -> np.ndarray:
    """Fine-grid indices ``(points, ndim)`` of the cells of every boundary point (C order)."""
    shape = regime.shape
    fshape = fine_shape(shape, factor)
    offsets = [np.arange(-(factor // 2), factor - factor // 2) if n > 1 else np.zeros(1, int) for n in shape]
    cell = np.stack([o.ravel() for o in np.meshgrid(*offsets, indexing="ij")], axis=1)  # (cell, ndim)
    pts = np.argwhere(boundary(regime))  # (b, ndim)
    scale = np.array([factor if n > 1 else 0 for n in shape])
    F = (pts * scale)[:, None, :] + cell[None, :, :]
    F = F.reshape(-1, len(shape))
    F = F[np.all((F >= 0) & (F < np.array(fshape)), axis=1)]
    flat = np.unique(np.ravel_multi_index(F.T, fshape))
    return np.stack(np.unravel_index(flat, fshape), axis=1) if len(flat) else np.zeros((0, len(shape)), np.int64)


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


def refine_points(axes: dict[str, np.ndarray], log: dict[str, bool], base, regime, factor: int):
    """The :class:`PointSet` of the refined cells and their fine indices (``regime``: coarse map)."""
    shape = tuple(len(v) for v in axes.values())
    F = refined_indices(regime.reshape(shape), factor)
    fine = {k: fine_axis(v, factor, log.get(k, False)) for k, v in axes.items()}
    coords = {k: fine[k][F[:, d]] for d, k in enumerate(axes)}
    flat = np.ravel_multi_index(F.T, fine_shape(shape, factor)) if len(F) else np.zeros(0, np.int64)
    return PointSet(coords, base, flat), F


def write_refined(h5, points: PointSet, F: np.ndarray, results: dict[str, np.ndarray], factor: int, shape,
                  log: dict[str, bool]) -> None:
    if GROUP in h5:
        del h5[GROUP]
    g = h5.create_group(GROUP)
    g.attrs["factor"] = factor
    g.attrs["fine_shape"] = json.dumps(list(fine_shape(shape, factor)))
    g.attrs["log_axes"] = json.dumps(sorted(k for k, v in log.items() if v))
    g.create_dataset("fine_index", data=F.astype(np.int64))
    for k, v in points.coords.items():
        g.create_dataset(k, data=v)
    for k, v in results.items():
        g.create_dataset(k, data=v)


def regime_map(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Rasterise coarse + refined regimes of a result file into the fine grid.

    Returns ``(regime, fine_axes)``: every fine point takes the regime of its coarse cell, and
    the refined cells their own computed regimes. Without a ``refined`` group: the coarse map.
    """
    import h5py

    from rfpt_jax.storage import load_result

    res = load_result(path, fields=["regime"])
    coarse = res.data["regime"]
    with h5py.File(path, "r") as f:
        if GROUP not in f:
            return coarse, res.axes
        g = f[GROUP]
        k = int(g.attrs["factor"])
        F, reg = g["fine_index"][()], g["regime"][()]
        log = set(json.loads(g.attrs["log_axes"]))
    fine_axes = {name: fine_axis(v, k, name in log) for name, v in res.axes.items()}
    owner = np.ix_(*[np.minimum((np.arange(len(fv)) + k // 2) // k, len(cv) - 1) if len(cv) > 1 else np.zeros(1, int)
                     for fv, cv in zip(fine_axes.values(), res.axes.values())])
    out = coarse[owner]
    if len(F):
        out[tuple(F.T)] = reg
    return out, fine_axes
