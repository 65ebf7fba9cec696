"""HDF5 result files (part of the public interface; see README "HDF5 layout").

Root: one 1-D dataset per grid axis, named as the axis and made a dimension scale; result
datasets with the grid shape (plus trailing dimensions such as ``tail_step`` and ``r_dim``, which
have index scales of their own); ``chunks_done`` (uint8 per chunk of the flattened grid, written
after that chunk's data is flushed); root attributes ``config`` (resolved YAML), ``config_hash``,
``rfpt_jax_version``, ``jax_version``, ``dtype``, ``created``, ``wall_time_s``, ``complete``.

Storage: grid datasets are chunked (HDF5 chunks of about :data:`STORAGE_CHUNK` elements covering
consecutive rows of the flattened grid, :func:`storage_chunks`). Crash safety: in a full result
file every dataset is allocated (and filled) when the file is created, so writing a
chunk only overwrites raw data and never changes the file's metadata; ``chunks_done[i]`` is set
after chunk ``i``'s data is flushed, and ``complete`` is set last. The superblock is the oldest
format (``libver=("earliest", "v114")``), which has no "open for write" flag: a file whose writer
was killed (even with SIGKILL) opens again, read-only or for ``--resume``.

A *part file* of a sharded sweep (``sparse=True``, :mod:`rfpt_jax.io.parts`) allocates HDF5 chunks
only when they are written, so the regions of other shards take no space; it stays resumable
(a killed writer loses at most the chunk being written, which is not marked done).

Reading: :func:`load_result` (the reader API for scripts and ``rfpt-plot``) returns plain NumPy
arrays and warns with :class:`IncompleteResultWarning` when the file is not complete.

Results arrive as flat ranges ``[start, stop)`` of the C-ordered flattened grid and are written
as at most ``2 * ndim`` rectangular hyperslabs (:func:`flat_range_slices`).
"""

from __future__ import annotations

import datetime as _dt
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import h5py
import numpy as np

from rfpt_jax.analysis.classify import CODES_JSON

FILL = {"i": -1, "u": 0, "f": np.nan}
LIBVER = ("earliest", "v114")  # no superblock status flags: files survive a killed writer
STORAGE_CHUNK = 8192  #: target elements per HDF5 chunk of a grid dataset (small: little waste at shard edges)


class IncompleteResultWarning(UserWarning):
    """A result file was read whose sweep has not finished (``complete`` is false)."""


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


def storage_chunks(shape: tuple[int, ...], target: int = STORAGE_CHUNK) -> tuple[int, ...]:
    """HDF5 chunk shape for ``shape``: whole trailing axes, then a block of the next axis.

    The chunk is a C-order-contiguous block of about ``target`` elements (at least one element
    of the leading axes), so a flat range of the grid touches few chunks and the chunks that a
    part file never writes are never allocated.
    """
    chunks, size = [], 1
    for n in reversed(shape):
        limit = max(1, target // size)
        take = -(-n // -(-n // limit))  # n split into equal blocks of at most ``limit``
        chunks.append(take)
        size *= take
        target = size if take < n else target  # once an axis is cut, the leading ones get 1
    return tuple(reversed(chunks)) if shape else ()


def read_flat(ds, start: int, stop: int, grid_shape: tuple[int, ...]) -> np.ndarray:
    """Flat grid range ``[start, stop)`` of dataset ``ds`` (grid shape + trailing), flattened to points."""
    trailing = ds.shape[len(grid_shape) :]
    out = np.empty((stop - start, *trailing), ds.dtype)
    for idx, off, blk in flat_range_slices(start, stop, grid_shape):
        n = int(np.prod(blk, dtype=np.int64))
        out[off : off + n] = ds[idx].reshape((n, *trailing))
    return out


@dataclass(frozen=True)
class FieldSpec:
    """A per-point result: dtype and trailing shape with its dimension names."""

    dtype: str
    trailing: tuple[int, ...] = ()
    trailing_dims: tuple[str, ...] = ()


def select_fields(specs: dict[str, FieldSpec], stored) -> dict[str, FieldSpec]:
    """The fields of a lean result file: ``stored`` maps field name -> storage dtype (``None``: as
    computed; ``float32`` or ``float64`` for float fields), ``None`` keeps every field. Raises
    ``ValueError`` (one line) for an unknown name or a dtype on a non-float field."""
    if stored is None:
        return dict(specs)
    out = {}
    for name, dtype in stored.items():
        if name not in specs:
            raise ValueError(f"output.fields: unknown field {name!r}; this sweep computes {', '.join(specs)}")
        spec = specs[name]
        if dtype is not None and np.dtype(spec.dtype).kind != "f":
            raise ValueError(f"output.fields: {name} is stored as {spec.dtype}; a dtype applies to float fields only")
        out[name] = spec if dtype is None else FieldSpec(dtype, spec.trailing, spec.trailing_dims)
    return out


class ResultFile:
    """Writer for one sweep result file (of the fields in ``fields``: a lean file stores a subset
    of the computed results, :func:`select_fields`, converted to each field's dtype)."""

    def __init__(
        self,
        path,
        axes: dict[str, np.ndarray],
        fields: dict[str, FieldSpec],
        *,
        n_chunks: int,
        chunk_size: int,
        attrs: dict,
        sparse: bool = False,
        virtual: Optional[dict[str, h5py.VirtualLayout]] = None,
    ):
        """``sparse``: allocate HDF5 chunks when written (part files), not all at creation;
        ``virtual``: field name -> layout over other files (a virtual merge,
        :func:`rfpt_jax.io.parts.merge_parts`), nothing is stored here."""
        self.path = Path(path)
        self.shape = tuple(len(v) for v in axes.values())
        self.fields = fields
        self.f = h5py.File(self.path, "w", libver=LIBVER)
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
        done = f.create_dataset("chunks_done", shape=(n_chunks,), dtype="u1", fillvalue=0, dcpl=early_allocation())
        done.dims[0].attach_scale(f["chunk"])
        done.attrs["chunk_size"] = chunk_size
        dims = list(axes)
        for name, spec in fields.items():
            dt = np.dtype(spec.dtype)
            shape = self.shape + spec.trailing
            if virtual is not None:
                ds = f.create_virtual_dataset(name, virtual[name], fillvalue=FILL[dt.kind])
            else:
                ds = f.create_dataset(
                    name,
                    shape=shape,
                    dtype=dt,
                    fillvalue=FILL[dt.kind],
                    chunks=storage_chunks(shape) if shape else None,
                    dcpl=None if sparse and shape else early_allocation(),
                )
            for i, d in enumerate(dims + list(spec.trailing_dims)):
                ds.dims[i].attach_scale(f[d])
        f["regime"].attrs["codes"] = CODES_JSON
        for k, v in attrs.items():
            f.attrs[k] = v
        f.attrs["complete"] = False
        f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat()
        f.attrs["wall_time_s"] = np.nan  # created now so that finishing only rewrites values
        f.flush()

    @classmethod
    def reopen(cls, path, fields: dict[str, FieldSpec]) -> "ResultFile":
        """Open an existing (incomplete) result file for writing the missing chunks."""
        self = cls.__new__(cls)
        self.path, self.fields = Path(path), fields
        self.f = h5py.File(self.path, "r+")
        self.shape = self.f["regime"].shape
        return self

    def write(self, start: int, stop: int, results: dict[str, np.ndarray], chunk_index: int):
        """Write the flat range ``[start, stop)`` of every stored field, flush, then mark the chunk done."""
        for name, values in results.items():
            if name not in self.fields:  # not stored in a lean file
                continue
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


def early_allocation():
    """Dataset creation property list with early allocation (see the module docstring)."""
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    return dcpl


@dataclass(frozen=True)
class FileStatus:
    """What :func:`file_status` finds in an existing result file (no data is read)."""

    complete: bool
    config_hash: str
    chunk_size: int
    chunks_done: np.ndarray  # uint8 per chunk
    shard: str = ""  # "i/n" for the part file of a sharded sweep (rfpt_jax.io.parts)

    @property
    def n_done(self) -> int:
        return int(np.count_nonzero(self.chunks_done))


def file_status(path) -> FileStatus:
    """Completion, config hash and chunk layout of a result file.

    Raises ``OSError`` if the file cannot be opened and ``ValueError`` if it is not a result file.
    """
    with h5py.File(path, "r") as f:
        try:
            done = f["chunks_done"]
            return FileStatus(
                bool(f.attrs["complete"]),
                str(f.attrs["config_hash"]),
                int(done.attrs["chunk_size"]),
                done[()],
                str(f.attrs.get("shard", "")),
            )
        except KeyError as e:
            raise ValueError(f"{str(path)!r} is not an rfpt-sweep result file (no {e.args[0]})") from None


@dataclass(frozen=True)
class Result:
    """A result file in memory (see README "HDF5 layout").

    ``axes``: grid axis name -> values, in grid order; ``data``: result name (``regime``,
    ``lyapunov``, ``period``, ``r_final``, ``converge_error``, ``diverged_at``, ``tail``) -> array
    of the grid shape (plus trailing dimensions); ``attrs``: root attributes; ``config``: the
    resolved config as a dict; ``complete``: whether every chunk was computed (points of missing
    chunks hold the fill values: regime -1, NaN, -1); ``chunks_done``: the per-chunk mask.
    """

    axes: dict[str, np.ndarray]
    data: dict[str, np.ndarray]
    attrs: dict
    config: dict
    complete: bool
    chunks_done: np.ndarray
    codes: dict[int, str] = field(default_factory=dict)


def load_result(path, fields=None) -> Result:
    """Read a result file written by ``rfpt-sweep`` into NumPy arrays.

    ``fields``: names of the result datasets to read (default: all). Warns with
    :class:`IncompleteResultWarning` when the sweep did not finish (interrupted or still
    running); resume it with ``rfpt-sweep CONFIG --resume``.

    Example::

        from rfpt_jax.io.storage import load_result
        res = load_result("sweeps/affine.h5")
        res.data["regime"].shape       # (301, 19), axes res.axes["A_c"], res.axes["K_c"]
    """
    import yaml

    with h5py.File(path, "r") as f:
        status = file_status(path)
        missing = missing_sources(f, path)
        if missing:
            raise OSError(
                f"{path}: a virtual merge whose part {missing[0]} is missing (parts must stay where they were merged)"
            )
        dims = [d.label or list(d.keys())[0] for d in f["regime"].dims]
        axes = {name: f[name][()] for name in dims}
        if fields is None:
            # datasets only: a closed-loop result also holds the ``traces`` group
            fields = [k for k in f if k != "chunks_done" and isinstance(f[k], h5py.Dataset) and not f[k].is_scale]
        data = {k: f[k][()] for k in fields}
        attrs = dict(f.attrs)
        codes = {int(k): v for k, v in json.loads(f["regime"].attrs["codes"]).items()}
    if not status.complete:
        warnings.warn(
            f"{path}: incomplete result ({status.n_done} of {len(status.chunks_done)} chunks); "
            "missing points hold fill values (regime -1); resume with rfpt-sweep CONFIG --resume",
            IncompleteResultWarning,
            stacklevel=2,
        )
    return Result(axes, data, attrs, yaml.safe_load(attrs["config"]), status.complete, status.chunks_done, codes)


def missing_sources(f: h5py.File, path) -> list[str]:
    """Source files of the virtual datasets of an open result file that do not exist (relative
    names are resolved against the file's directory, as HDF5 does); ``[]`` for a plain file."""
    ds = f.get("regime")
    if ds is None or not ds.is_virtual:
        return []
    here = Path(path).parent
    names = {v.file_name for v in ds.virtual_sources() if v.file_name != "."}
    return sorted(n for n in names if not (here / n).exists())


def read_summary(path) -> dict:
    """Counts per regime and the root attributes of a result file (for scripts and tests)."""
    res = load_result(path, fields=["regime"])
    reg = res.data["regime"]
    counts = {name: int(np.sum(reg == k)) for k, name in res.codes.items()}
    return {"counts": counts, "attrs": res.attrs}
