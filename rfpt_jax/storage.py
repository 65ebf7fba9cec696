"""HDF5 result files (part of the public interface; see README "HDF5 layout").

Root: one 1-D dataset per grid axis, named as the axis and made a dimension scale; result
datasets with the grid shape (plus trailing dimensions such as ``tail_step`` and ``r_dim``, which
have index scales of their own); ``chunks_done`` (uint8 per chunk of the flattened grid, written
after that chunk's data is flushed); root attributes ``config`` (resolved YAML), ``config_hash``,
``rfpt_jax_version``, ``jax_version``, ``dtype``, ``created``, ``complete``.

Results arrive as flat ranges ``[start, stop)`` of the C-ordered flattened grid and are written
as at most ``2 * ndim`` rectangular hyperslabs (:func:`flat_range_slices`).
"""

from __future__ import annotations

import datetime as _dt
import json
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import h5py
import numpy as np

from rfpt_jax.classify import CODES_JSON

FILL = {"i": -1, "u": 0, "f": np.nan}


def flat_range_slices(start: int, stop: int, shape: tuple[int, ...]):
    """Split the flat C-order range ``[start, stop)`` of ``shape`` into rectangular blocks.

    Yields ``(index, offset, block_shape)``: ``index`` is a tuple of slices into an array of
    ``shape``, ``offset`` the flat position of the block's first element relative to ``start``.
    """
    if start >= stop:
        return
    if len(shape) == 0:
        yield (), 0, ()
        return
    inner = int(np.prod(shape[1:], dtype=np.int64))
    first, last = start // inner, (stop - 1) // inner
    if inner == 1:
        yield (slice(start, stop), *(slice(None),) * (len(shape) - 1)), 0, (stop - start, *shape[1:])
        return
    if first == last:
        for idx, off, blk in flat_range_slices(start - first * inner, stop - first * inner, shape[1:]):
            yield (slice(first, first + 1), *idx), off, (1, *blk)
        return
    pos = start
    if start % inner:  # head: partial first row
        end = (first + 1) * inner
        for idx, off, blk in flat_range_slices(start - first * inner, inner, shape[1:]):
            yield (slice(first, first + 1), *idx), off, (1, *blk)
        pos, first = end, first + 1
    full_end = (stop // inner) * inner
    if full_end > pos:  # body: whole rows
        n = (full_end - pos) // inner
        yield (slice(first, first + n), *(slice(None),) * (len(shape) - 1)), pos - start, (n, *shape[1:])
        pos = full_end
    if stop > pos:  # tail: partial last row
        row = pos // inner
        for idx, off, blk in flat_range_slices(0, stop - pos, shape[1:]):
            yield (slice(row, row + 1), *idx), pos - start + off, (1, *blk)


@dataclass(frozen=True)
class FieldSpec:
    """A per-point result: dtype and trailing shape with its dimension names."""

    dtype: str
    trailing: tuple[int, ...] = ()
    trailing_dims: tuple[str, ...] = ()


def package_version() -> str:
    try:
        return metadata.version("rfpt-jax")
    except metadata.PackageNotFoundError:
        return "unknown"


class ResultFile:
    """Writer for one sweep result file."""

    def __init__(self, path, axes: dict[str, np.ndarray], fields: dict[str, FieldSpec], *,
                 n_chunks: int, chunk_size: int, attrs: dict):
        self.path = Path(path)
        self.shape = tuple(len(v) for v in axes.values())
        self.fields = fields
        self.f = h5py.File(self.path, "w", libver=("v110", "v114"))
        f = self.f
        for name, values in axes.items():
            ds = f.create_dataset(name, data=np.asarray(values, np.float64))
            ds.make_scale(name)
        extra_dims = {}
        for spec in fields.values():
            for d, n in zip(spec.trailing_dims, spec.trailing):
                extra_dims[d] = n
        for d, n in extra_dims.items():
            f.create_dataset(d, data=np.arange(n, dtype=np.int32)).make_scale(d)
        f.create_dataset("chunk", data=np.arange(n_chunks, dtype=np.int32)).make_scale("chunk")
        done = f.create_dataset("chunks_done", shape=(n_chunks,), dtype="u1", fillvalue=0)
        done.dims[0].attach_scale(f["chunk"])
        done.attrs["chunk_size"] = chunk_size
        dims = list(axes)
        for name, spec in fields.items():
            dt = np.dtype(spec.dtype)
            ds = f.create_dataset(name, shape=self.shape + spec.trailing, dtype=dt, fillvalue=FILL[dt.kind])
            for i, d in enumerate(dims + list(spec.trailing_dims)):
                ds.dims[i].attach_scale(f[d])
        f["regime"].attrs["codes"] = CODES_JSON
        for k, v in attrs.items():
            f.attrs[k] = v
        f.attrs["complete"] = False
        f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat()
        f.flush()

    def write(self, start: int, stop: int, results: dict[str, np.ndarray], chunk_index: int):
        """Write the flat range ``[start, stop)`` of every field, flush, then mark the chunk done."""
        for name, values in results.items():
            ds = self.f[name]
            tr = self.fields[name].trailing
            for idx, off, blk in flat_range_slices(start, stop, self.shape):
                n = int(np.prod(blk, dtype=np.int64))
                ds[idx] = values[off : off + n].reshape(blk + tr)
        self.f.flush()
        self.f["chunks_done"][chunk_index] = 1
        self.f.flush()

    def finish(self, **attrs):
        for k, v in attrs.items():
            self.f.attrs[k] = v
        self.f.attrs["complete"] = True
        self.f.flush()

    def close(self):
        if self.f.id.valid:
            self.f.close()


def read_summary(path) -> dict:
    """Counts per regime and the root attributes of a result file (for scripts and tests)."""
    with h5py.File(path, "r") as f:
        codes = json.loads(f["regime"].attrs["codes"])
        reg = f["regime"][()]
        counts = {name: int(np.sum(reg == int(k))) for k, name in codes.items()}
        return {"counts": counts, "attrs": dict(f.attrs)}
