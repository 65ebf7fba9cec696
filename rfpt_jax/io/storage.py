"""HDF5 result files (part of the public interface; see README "HDF5 layout").

Root: one 1-D dataset per grid axis, named as the axis and made a dimension scale; result
datasets with the grid shape (plus trailing dimensions such as ``tail_step`` and ``r_dim``, which
have index scales of their own); ``chunks_done`` (uint8 per chunk of the flattened grid, written
after that chunk's data is flushed); root attributes ``config`` (resolved YAML), ``config_hash``,
``rfpt_jax_version``, ``jax_version``, ``dtype``, ``created``, ``wall_time_s``, ``complete``.
Every axis and result carries CF ``long_name`` and, where physical, ``units``; ``regime`` has
``flag_values``/``flag_meanings`` besides its JSON ``codes`` (:mod:`rfpt_jax.io.cf`); ``chunk`` and
``chunks_done`` are netCDF dimensions without variables, so ``xarray`` does not list them
(:func:`rfpt_jax.io.dataset.open_dataset`).

Storage: grid datasets are chunked (HDF5 chunks of about :data:`STORAGE_CHUNK` elements covering
consecutive rows of the flattened grid, :func:`storage_chunks`). Crash safety: in a full result
file every HDF5 chunk is allocated (and filled) when the file is created, so writing a
chunk only overwrites raw data and never changes the file's metadata; ``chunks_done[i]`` is set
after chunk ``i``'s data is flushed, and ``complete`` is set last. The superblock is the oldest
format (``libver=("earliest", "v114")``), which has no "open for write" flag: a file whose writer
was killed (even with SIGKILL) opens again, read-only or for ``--resume``.

Creation: a new file is built and allocated as ``OUT.creating`` and renamed to ``OUT`` only when
it is whole, so ``OUT`` is never a half-created file; an ``OUT`` being replaced (``--force``) is
removed first. Allocation writes the fill values chunk by chunk from Python, so SIGINT stops it
at once (the partial ``OUT.creating`` is removed); a creation killed outright leaves
``OUT.creating`` and no ``OUT``: readers say so in one line, and the next run (plain,
``--resume`` or ``--force``) creates the file anew. Writers hold :func:`rfpt_jax.io.lock.output_lock`.

Size: :func:`estimate_size` predicts the file's size from the grid, the fields and the HDF5
chunks (``run.store_tail`` dominates: ``tail`` values per point); refinement levels and
closed-loop traces come on top and are not counted. Before the first byte, :func:`check_space`
refuses (:class:`NoSpace`, one line: needed size and free space of the target file system) a
file that does not fit, and warns (:class:`LargeFileWarning`) above :data:`LARGE_FILE_BYTES` or
above :data:`WARN_FREE_FRACTION` of the free space.

A *part file* of a sharded sweep (``sparse=True``, :mod:`rfpt_jax.io.parts`) allocates HDF5 chunks
only when they are written, so the regions of other shards take no space; it stays resumable
(a killed writer loses at most the chunk being written, which is not marked done).

Curves: the ``curves`` group holds the continued curves, special points and cascades of a
config's ``curves:`` requests (:mod:`rfpt_jax.io.curves`). A file of a config with curves and no
grid has the root attributes and that group only (no axes, ``regime`` or ``chunks_done``).

Reading: :func:`load_result` (the reader API for scripts and ``rfpt-plot``) returns plain NumPy
arrays and warns with :class:`IncompleteResultWarning` when the file is not complete. Every
reader opens through :func:`open_result`: a missing, half-created, foreign, truncated or damaged
file is a :class:`ResultFileError` with one line saying what it is and what to do.

Results arrive as flat ranges ``[start, stop)`` of the C-ordered flattened grid and are written
as at most ``2 * ndim`` rectangular hyperslabs (:func:`flat_range_slices`).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import itertools
import json
import os
import shutil
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import h5py
import numpy as np

from rfpt_jax.analysis.classify import CODES_JSON
from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve
from rfpt_jax.io import cf
from rfpt_jax.io.curves import GROUP as CURVES
from rfpt_jax.io.curves import read_curves
from rfpt_jax.io.lock import OutputError, holder_alive, lock_holder

FILL = {"i": -1, "u": 0, "f": np.nan}
LIBVER = ("earliest", "v114")  # no superblock status flags: files survive a killed writer
STORAGE_CHUNK = 8192  #: target elements per HDF5 chunk of a grid dataset (small: little waste at shard edges)
CREATING_SUFFIX = ".creating"  #: a result file is built under this name, then renamed
LARGE_FILE_BYTES = 50 * 2**30  #: warn when a result file will be larger than this (50 GiB) ...
WARN_FREE_FRACTION = 0.5  #: ... or take more than this fraction of the free space
CHUNK_INDEX_BYTES = 64  #: HDF5 chunk index (B-tree) bytes per allocated chunk, about
FILE_OVERHEAD_BYTES = 40 * 2**10  #: superblock, attributes (config), dimension scales, object headers, about


class IncompleteResultWarning(UserWarning):
    """A result file was read whose sweep has not finished (``complete`` is false)."""


class ResultFileError(ValueError):
    """A file is not a readable result file (missing, half-created, foreign, truncated, damaged); one line."""


class NoSpace(OutputError):
    """The result file would not fit on its file system."""


class LargeFileWarning(UserWarning):
    """The result file will be large (see :data:`LARGE_FILE_BYTES`, :data:`WARN_FREE_FRACTION`)."""


def creating_path(path) -> Path:
    """``sweeps/x.h5`` -> ``sweeps/x.h5.creating``: the file while it is created and allocated."""
    path = Path(path)
    return path.with_name(path.name + CREATING_SUFFIX)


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


def _n_chunks(shape: tuple[int, ...], chunks: tuple[int, ...]) -> int:
    return int(np.prod([-(-n // c) for n, c in zip(shape, chunks)], dtype=np.int64))


def estimate_size(grid_shape: tuple[int, ...], fields: dict[str, FieldSpec], share: float = 1.0) -> int:
    """Bytes of a result file of ``grid_shape`` with ``fields`` (see the module docstring).

    Every HDF5 chunk takes its full size (edge chunks too) plus its index entry. ``share``: the
    fraction of the grid a sparse part file holds (its chunks at the share's two edges counted whole).
    """
    total = FILE_OVERHEAD_BYTES + 8 * sum(grid_shape)
    for spec in fields.values():
        shape = tuple(grid_shape) + spec.trailing
        if not shape:
            total += np.dtype(spec.dtype).itemsize
            continue
        chunks = storage_chunks(shape)
        n = _n_chunks(shape, chunks)
        held = n if share >= 1 else min(n, int(np.ceil(n * share)) + 2)
        total += held * (int(np.prod(chunks, dtype=np.int64)) * np.dtype(spec.dtype).itemsize + CHUNK_INDEX_BYTES)
    return int(total)


def format_bytes(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} PB"  # pragma: no cover


def check_space(path, needed: int, reclaimed: int = 0) -> None:
    """Refuse (:class:`NoSpace`) a file of ``needed`` bytes that does not fit in the free space of
    ``path``'s file system (plus ``reclaimed``: the size of the file it replaces); warn
    (:class:`LargeFileWarning`) for a large one."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    free = shutil.disk_usage(parent).free + reclaimed
    if needed > free:
        raise NoSpace(
            f"{path} would need {format_bytes(needed)} but its file system has {format_bytes(free)} free; "
            "use a smaller grid, run.store_tail: false, --shard I/N on several disks, or another --out"
        )
    if needed > LARGE_FILE_BYTES or needed > WARN_FREE_FRACTION * free:
        warnings.warn(
            f"{path} will take {format_bytes(needed)} of the {format_bytes(free)} free on its file system",
            LargeFileWarning,
            stacklevel=3,
        )


class ResultFile:
    """Writer for one sweep result file (creation: see the module docstring), of the fields in
    ``fields``: a lean file stores a subset of the computed results (:func:`select_fields`),
    converted to each field's dtype."""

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
        share: float = 1.0,
        virtual: Optional[dict[str, h5py.VirtualLayout]] = None,
    ):
        """``sparse``: allocate HDF5 chunks when written (part files), not all at creation;
        ``share``: the fraction of the grid's chunks a sparse file will hold (for the size check);
        ``virtual``: field name -> layout over other files (a virtual merge,
        :func:`rfpt_jax.io.parts.merge_parts`), nothing is stored here.
        Replaces an existing ``path``; raises :class:`NoSpace` before writing if it cannot fit."""
        self.path = Path(path)
        self.shape = tuple(len(v) for v in axes.values())
        self.fields = fields
        replaced = self.path.stat().st_size if self.path.is_file() else 0
        share = 0.0 if virtual is not None else share if sparse else 1.0  # a virtual file holds no data
        check_space(self.path, estimate_size(self.shape, fields, share), replaced)
        self.path.unlink(missing_ok=True)
        tmp = creating_path(self.path)
        try:  # (the open is inside: a signal may arrive while HDF5 creates the file)
            self.f = h5py.File(tmp, "w", libver=LIBVER)
            self._create(axes, n_chunks, chunk_size, attrs, sparse, virtual)
            self.f.close()
            os.replace(tmp, self.path)
        except BaseException:  # SIGINT while allocating, disk full, ...: no half-created file stays
            if getattr(self, "f", None) is not None:
                self.close()
            tmp.unlink(missing_ok=True)
            raise
        self.f = h5py.File(self.path, "r+")

    def _create(self, axes, n_chunks, chunk_size, attrs, sparse, virtual):
        f, fields = self.f, self.fields
        units = cf.units_from_config(stored_config(attrs.get("config")))
        for name, values in axes.items():
            ds = f.create_dataset(name, data=np.asarray(values, np.float64))
            ds.make_scale(name)
            cf.write_attributes(ds, cf.variable_attributes(name, units))
        extra_dims = {}
        for spec in fields.values():
            for d, n in zip(spec.trailing_dims, spec.trailing):
                extra_dims[d] = n
        for d, n in extra_dims.items():
            ds = f.create_dataset(d, data=np.arange(n, dtype=np.int32))
            ds.make_scale(d)
            cf.write_attributes(ds, cf.variable_attributes(d, units))
        # bookkeeping: netCDF dimensions without variables (xarray does not list them)
        cf.dimension_only(f.create_dataset("chunk", data=np.arange(n_chunks, dtype=np.int32)))
        done = f.create_dataset("chunks_done", shape=(n_chunks,), dtype=np.uint8, fillvalue=0, dcpl=early_allocation())
        cf.dimension_only(done)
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
                    dcpl=None if shape else early_allocation(),
                )
            for i, d in enumerate(dims + list(spec.trailing_dims)):
                ds.dims[i].attach_scale(f[d])
            cf.write_attributes(ds, cf.variable_attributes(name, units))
        f["regime"].attrs["codes"] = CODES_JSON
        for k, v in attrs.items():
            f.attrs[k] = v
        f.attrs["complete"] = False
        f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat()
        f.attrs["wall_time_s"] = np.nan  # created now so that finishing only rewrites values
        if not sparse and virtual is None:
            for name in fields:
                if f[name].chunks:
                    allocate(f[name])
        f.flush()

    @classmethod
    def reopen(cls, path, fields: dict[str, FieldSpec]) -> "ResultFile":
        """Open an existing (incomplete) result file for writing the missing chunks (or curves)."""
        self = cls.__new__(cls)
        self.path, self.fields = Path(path), fields
        self.f = h5py.File(self.path, "r+")
        self.shape = self.f["regime"].shape if "regime" in self.f else ()
        return self

    @classmethod
    def curves_only(cls, path, attrs: dict) -> "ResultFile":
        """A new file of a config with ``curves:`` and no grid: the root attributes and an empty
        ``curves`` group (:func:`rfpt_jax.io.curves.write_request` fills it), created as
        ``OUT.creating`` and renamed as every result file is."""
        self = cls.__new__(cls)
        self.path, self.fields, self.shape = Path(path), {}, ()
        self.path.unlink(missing_ok=True)
        tmp = creating_path(self.path)
        try:
            with h5py.File(tmp, "w", libver=LIBVER) as f:
                f.create_group(CURVES)
                for k, v in attrs.items():
                    f.attrs[k] = v
                f.attrs["complete"] = False
                f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat()
                f.attrs["wall_time_s"] = np.nan
            os.replace(tmp, self.path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        self.f = h5py.File(self.path, "r+")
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


def allocate(ds) -> None:
    """Allocate every HDF5 chunk of the chunked dataset ``ds``, filled with its fill value.

    Raw chunk writes from Python (faster than HDF5's early allocation, and a signal handler runs
    between two chunks, so Ctrl-C stops a long allocation at once)."""
    chunks = ds.chunks
    raw = np.full(chunks, ds.fillvalue, ds.dtype).tobytes()
    for offset in itertools.product(*(range(0, n, c) for n, c in zip(ds.shape, chunks))):
        ds.id.write_direct_chunk(offset, raw)


def stored_config(text) -> dict:
    """The config stored as YAML text in a result file, as a dict (empty if absent or unreadable)."""
    import yaml

    try:
        return (yaml.safe_load(text) or {}) if text else {}
    except yaml.YAMLError:
        return {}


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


def _missing(path: Path) -> str:
    tmp = creating_path(path)
    if not tmp.exists():
        return f"result file {str(path)!r} does not exist"
    if holder_alive(path):
        return f"{path} is still being created by {lock_holder(path)} ({tmp.name} is its partial file); wait for it"
    return (
        f"{path} does not exist: its creation was interrupted (the incomplete {tmp.name} holds no results); "
        "run the sweep again (with or without --resume or --force) to create it"
    )


def _open_error(path: Path, e: OSError) -> str:
    text = str(e)
    if "truncated file" in text:
        sizes = text.split("truncated file:", 1)[1].split(";")[0].strip().rstrip(")")
        return (
            f"{path} is truncated ({sizes}: its writer or a copy was cut short, or the disk filled up); "
            "recompute it with rfpt-sweep CONFIG --force"
        )
    if "signature not found" in text or "not an HDF5 file" in text:
        if path.suffix.lower() in (".yaml", ".yml"):
            return (
                f"{path} is a sweep config, not a result file: sweep it with rfpt-sweep {path}, then read its .h5 file"
            )
        return f"{path} is not an HDF5 file (foreign or damaged); replace it with rfpt-sweep CONFIG --force"
    if isinstance(e, PermissionError) or "ermission denied" in text:
        return f"{path} cannot be read: permission denied"
    return f"{path} cannot be opened as HDF5 (damaged?): {text.splitlines()[0] if text else type(e).__name__}"


@contextlib.contextmanager
def open_result(path):
    """Open a result file read-only, as ``h5py.File``. Every failure of the open or of a read in
    the ``with`` block (missing, half-created, foreign, truncated or damaged file, a dataset or
    attribute of the layout missing) raises :class:`ResultFileError` with one line."""
    path = Path(path)
    if not path.exists():
        raise ResultFileError(_missing(path))
    if path.is_dir():
        raise ResultFileError(f"result file {str(path)!r} is a directory")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ResultFileError(_open_error(path, e)) from None
    try:
        with f:
            yield f
    except KeyError as e:
        what = e.args[0] if e.args else "?"
        raise ResultFileError(
            f"{path} is not an rfpt-sweep result file, or a damaged one ({what!s:.80}); "
            "recompute it with rfpt-sweep CONFIG --force"
        ) from None
    except OSError as e:
        line = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ResultFileError(
            f"{path} is damaged (a read failed: {line}); recompute it with rfpt-sweep CONFIG --force"
        ) from None


def file_status(path) -> FileStatus:
    """Completion, config hash and chunk layout of a result file.

    Raises :class:`ResultFileError` (a ``ValueError``) with one line if the file is missing,
    half-created, not a result file, truncated or damaged.
    """
    with open_result(path) as f:
        gridless = is_gridless(f)
        for name in () if gridless else ("chunks_done", "regime"):
            if name not in f:
                raise ResultFileError(f"{str(path)!r} is not an rfpt-sweep result file (no {name})")
        for name in ("complete", "config_hash", "config"):
            if name not in f.attrs:
                raise ResultFileError(f"{str(path)!r} is not an rfpt-sweep result file (no attribute {name})")
        if gridless:
            chunk_size, done = 0, np.zeros(0, np.uint8)
        else:
            chunk_size, done = int(f["chunks_done"].attrs["chunk_size"]), f["chunks_done"][()]
        return FileStatus(
            bool(f.attrs["complete"]), str(f.attrs["config_hash"]), chunk_size, done, str(f.attrs.get("shard", ""))
        )


def is_gridless(f: h5py.File) -> bool:
    """Whether an open result file holds curves and no grid (a config with ``curves:`` and no ``grid:``)."""
    return "regime" not in f and CURVES in f


@dataclass(frozen=True)
class Result:
    """A result file in memory (see README "HDF5 layout").

    ``axes``: grid axis name -> values, in grid order; ``data``: result name (``regime``,
    ``lyapunov``, ``period``, ``r_final``, ``converge_error``, ``diverged_at``, ``tail``) -> array
    of the grid shape (plus trailing dimensions); ``attrs``: root attributes; ``config``: the
    resolved config as a dict; ``complete``: whether every chunk was computed (points of missing
    chunks hold the fill values: regime -1, NaN, -1); ``chunks_done``: the per-chunk mask.
    ``curves`` (:class:`~rfpt_jax.bifurcation.types.ContinuedCurve`), ``special_points`` (dicts,
    :meth:`~rfpt_jax.bifurcation.types.SpecialPoint.as_dict`: ``label``, ``period``, ``x``,
    ``multipliers``, ``coefficient``, ``smooth``, ``one_sided``, ``curve`` (its position in
    ``curves``), ``index`` and one key per parameter) and ``cascades``
    (:class:`~rfpt_jax.bifurcation.types.Cascade`): the ``curves`` group, empty lists without one;
    a file with curves and no grid has empty ``axes`` and ``data``.
    """

    axes: dict[str, np.ndarray]
    data: dict[str, np.ndarray]
    attrs: dict
    config: dict
    complete: bool
    chunks_done: np.ndarray
    codes: dict[int, str] = field(default_factory=dict)
    curves: list[ContinuedCurve] = field(default_factory=list)
    special_points: list[dict[str, Any]] = field(default_factory=list)
    cascades: list[Cascade] = field(default_factory=list)

    def __repr__(self) -> str:
        axes = ", ".join(f"{k}[{len(v)}]" for k, v in self.axes.items())
        fields = ", ".join(f"{k}{list(v.shape[len(self.axes) :]) or ''}" for k, v in self.data.items())
        done = f"{int(np.count_nonzero(self.chunks_done))}/{len(self.chunks_done)} chunks"
        name = self.config.get("name") or (self.config.get("plant") or {}).get("name", "?")
        curves = f"; curves: {len(self.curves)}, special points: {len(self.special_points)}" if self.curves else ""
        return (
            f"Result({name!r}, axes: {axes}; {'complete' if self.complete else 'incomplete'}, {done}; "
            f"fields: {fields}{curves})"
        )


def result_fields(f) -> list[str]:
    """The per-point result datasets of an open result file, in file order (not the axes, the
    chunk marks or a closed loop's ``traces`` group)."""
    return [k for k in f if k != "chunks_done" and isinstance(f[k], h5py.Dataset) and not f[k].is_scale]


def load_result(path, fields=None) -> Result:
    """Read a result file written by ``rfpt-sweep`` into NumPy arrays.

    ``fields``: names of the result datasets to read (default: all). Warns with
    :class:`IncompleteResultWarning` when the sweep did not finish (interrupted or still
    running); resume it with ``rfpt-sweep CONFIG --resume``. Raises :class:`ResultFileError`
    (one line) for a file that is not a readable result file.

    Example::

        from rfpt_jax.io.storage import load_result
        res = load_result("sweeps/affine.h5")
        res.data["regime"].shape       # (301, 19), axes res.axes["A_c"], res.axes["K_c"]
    """
    import yaml

    status = file_status(path)
    with open_result(path) as f:
        missing = missing_sources(f, path)
        if missing:
            raise ResultFileError(
                f"{path}: a virtual merge whose part {missing[0]} is missing (parts must stay where they were merged)"
            )
        gridless = is_gridless(f)
        dims = [] if gridless else [d.label or list(d.keys())[0] for d in f["regime"].dims]
        axes = {name: f[name][()] for name in dims}
        if fields is None:
            fields = result_fields(f)
        absent = [k for k in fields if k not in f]
        if absent:
            grid = " (it holds curves and no grid: its config has no grid: section)" if gridless else ""
            raise ResultFileError(f"{path} has no dataset {absent[0]!r}{grid}")
        data = {k: f[k][()] for k in fields}
        attrs = dict(f.attrs)
        codes = {} if gridless else {int(k): v for k, v in json.loads(f["regime"].attrs["codes"]).items()}
        config = yaml.safe_load(attrs["config"])
        stored = read_curves(f)
    if not status.complete:
        done = f"{status.n_done} of {len(status.chunks_done)} chunks" if len(status.chunks_done) else "no grid"
        warnings.warn(
            f"{path}: incomplete result ({done}); missing points hold fill values (regime -1), unfinished "
            "curves: requests are left out; resume with rfpt-sweep CONFIG --resume",
            IncompleteResultWarning,
            stacklevel=2,
        )
    points = [p.as_dict() for p in stored.special_points]
    return Result(
        axes, data, attrs, config, status.complete, status.chunks_done, codes, stored.curves, points, stored.cascades
    )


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
