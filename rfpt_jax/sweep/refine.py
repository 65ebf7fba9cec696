"""Adaptive refinement of regime boundaries (config ``refine: {factor: k, levels: L}``): the driver
that sweeps each level's cells into the result file. The algorithm (fine grids, level maps, cells)
and its file layout are described in :mod:`rfpt_jax.analysis.refinement`."""

from __future__ import annotations

import contextlib
import json
from typing import Callable, Optional

import numpy as np

from rfpt_jax.analysis.refinement import LevelMaps, fine_axis, fine_shape
from rfpt_jax.io.levels import GROUP
from rfpt_jax.io.storage import FILL, early_allocation
from rfpt_jax.sweep.driver import INDEX, chunk_layout, field_specs, run_chunks


class PointSet:
    """A list of grid points with :class:`rfpt_jax.sweep.driver.Grid`'s ``size`` / ``params`` interface."""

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
        g.create_dataset(
            k, shape=(points.size, *s.trailing), dtype=dt, fillvalue=FILL[dt.kind], dcpl=early_allocation()
        )
    chunk, n_chunks = chunk_layout(points.size, chunk)
    done = g.create_dataset("chunks_done", shape=(n_chunks,), dtype=np.uint8, fillvalue=0, dcpl=early_allocation())
    done.attrs["chunk_size"] = chunk
    return g


def sweep_levels(
    h5,
    problem,
    grid,
    *,
    factor: int,
    levels: int,
    log: dict[str, bool],
    chunk: int,
    dtype,
    n_devices: int,
    deferred: Callable = contextlib.nullcontext,
    specs: Optional[dict] = None,
) -> int:
    """Compute (or finish) refinement levels ``1 .. levels`` of an open result file whose coarse
    ``regime`` is complete; ``deferred()``: a context in which writes are not interrupted;
    ``specs``: the stored fields (those of the coarse file; default every field).
    Returns the number of refined points stored."""
    with deferred():
        if GROUP in h5 and "fine_index" in h5[GROUP]:  # the one-level layout: start over
            del h5[GROUP]
        root = h5.require_group(GROUP)
        root.attrs.update(
            {"factor": factor, "levels": levels, "log_axes": json.dumps(sorted(k for k, v in log.items() if v))}
        )
    maps = LevelMaps(h5["regime"][()], factor)
    specs = specs or field_specs(problem, grid.base, dtype)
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
                    for k in specs:
                        g[k][start:stop] = res[k]
                    h5.flush()
                    done[i] = 1
                    h5.flush()

            todo = np.flatnonzero(done[()] == 0).tolist()
            if todo:
                run_chunks(problem, points, chunk=size, dtype=dtype, n_devices=n_devices, on_chunk=write, todo=todo)  # type: ignore[arg-type]
            with deferred():
                g.attrs["complete"] = True
                h5.flush()
        maps.add(g["fine_index"][()], g["regime"][()])
        total += len(g["regime"])
    return total
