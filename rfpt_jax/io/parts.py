"""Sharded sweeps: static shares of the chunk index space, part files, and merging them.

``rfpt-sweep CONFIG --shard i/n`` computes the contiguous block :func:`shard_chunks` of the
sweep's chunks (the chunk layout depends only on the grid and ``run.chunk``) into the part file
:func:`part_path` (``sweeps/name.part-i-of-n.h5``): the standard layout with the whole grid,
its own chunks marked in ``chunks_done``, root attribute ``shard = "i/n"``, and HDF5 chunks
allocated only where written (a part of an ``n``-way sweep takes about ``1/n`` of the space).
A part file is resumable like any result file and is ``complete`` once its share is done.

``rfpt-sweep merge PARTS... -o FILE`` (:func:`merge_parts`) copies the parts, chunk by chunk, into
one standard result file, bit-identical to a single-process run, after checking that they come
from the same config (``config_hash``) and chunk layout, are complete, and cover every chunk
exactly once. Memory stays bounded by one chunk. The merge holds the lock of its output
(:mod:`rfpt_jax.io.lock`): a second merge into the same file is refused and leaves it untouched.

``rfpt-sweep merge --virtual PARTS... -o FILE`` writes instead a small file of HDF5 *virtual
datasets* that map each chunk range of the grid to the part holding it: nothing is copied (the
file holds the axes, ``chunks_done`` and the attributes, root attribute ``virtual``), and every
reader (:func:`rfpt_jax.io.storage.load_result`, ``rfpt-plot``) sees the same datasets and
bit-identical values. Constraint: the parts must stay where they are (their names are stored
relative to the merged file's directory, so the directory may move as a whole);
:func:`rfpt_jax.io.storage.load_result` refuses a virtual file whose parts are missing (HDF5
itself would read fill values).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Sequence

import h5py
import numpy as np

from rfpt_jax.io.lock import locks_output
from rfpt_jax.io.storage import (
    FieldSpec,
    ResultFile,
    ResultFileError,
    file_status,
    flat_range_slices,
    open_result,
    read_flat,
)

SHARD_ATTR = "shard"
_SHARD_RE = re.compile(r"^\s*(\d+)\s*/\s*(\d+)\s*$")


class MergeRefused(Exception):
    """The parts cannot be merged as given (one line)."""


def parse_shard(text: str) -> tuple[int, int]:
    """``"i/n"`` -> ``(i, n)`` with ``0 <= i < n``; ``ValueError`` with a one-line message."""
    m = _SHARD_RE.match(text or "")
    if not m or not int(m.group(2)) or int(m.group(1)) >= int(m.group(2)):
        raise ValueError(f"--shard: expected i/n with 0 <= i < n (shards are numbered from 0), got {text!r}")
    return int(m.group(1)), int(m.group(2))


def shard_chunks(n_chunks: int, shard: tuple[int, int]) -> range:
    """Chunk indices of shard ``i`` of ``n``: a contiguous block, sizes differing by at most one."""
    i, n = shard
    return range(i * n_chunks // n, (i + 1) * n_chunks // n)


def part_path(out: Path, shard: tuple[int, int]) -> Path:
    """``sweeps/name.h5`` -> ``sweeps/name.part-i-of-n.h5``."""
    out = Path(out)
    return out.with_name(f"{out.stem}.part-{shard[0]}-of-{shard[1]}{out.suffix or '.h5'}")


def _fields(f: h5py.File) -> dict[str, FieldSpec]:
    grid_ndim = f["regime"].ndim
    out = {}
    for name, ds in f.items():
        if not isinstance(ds, h5py.Dataset) or ds.is_scale or name == "chunks_done":
            continue
        dims = tuple(d.label or next(iter(d.keys()), "") for d in ds.dims)[grid_ndim:]
        out[name] = FieldSpec(str(ds.dtype), tuple(ds.shape[grid_ndim:]), dims)
    return out


def _ranges(idx: np.ndarray) -> str:
    idx = list(map(int, idx))  # type: ignore[assignment]
    spans, first = [], 0
    for k in range(1, len(idx) + 1):
        if k == len(idx) or idx[k] != idx[k - 1] + 1:
            a, b = idx[first], idx[k - 1]
            spans.append(str(a) if a == b else f"{a}-{b}")
            first = k
    return ", ".join(spans[:5]) + (", ..." if len(spans) > 5 else "")


def check_parts(parts: Sequence[Path]):
    """Statuses of ``parts``, checked to merge into one complete sweep; :class:`MergeRefused` else."""
    if not parts:
        raise MergeRefused("no part files given")
    statuses = []
    for p in parts:
        try:
            statuses.append(file_status(p))
        except (OSError, ValueError) as e:
            raise MergeRefused(f"{p} is not a readable result file ({e})") from None
    first = statuses[0]
    for p, s in zip(parts, statuses):
        if s.config_hash != first.config_hash:
            raise MergeRefused(
                f"{p} was written with another config than {parts[0]} (config_hash "
                f"{s.config_hash[:12]} != {first.config_hash[:12]})"
            )
        if s.chunk_size != first.chunk_size or len(s.chunks_done) != len(first.chunks_done):
            raise MergeRefused(f"{p} has another chunk layout than {parts[0]}")
        if not s.complete:
            raise MergeRefused(
                f"{p} is incomplete ({s.n_done} chunks done); finish it with rfpt-sweep CONFIG --shard I/N --resume"
            )
    cover = np.sum([s.chunks_done.astype(np.int64) for s in statuses], axis=0)
    if np.any(cover > 1):
        dup = np.flatnonzero(cover > 1)
        who = [str(p) for p, s in zip(parts, statuses) if s.chunks_done[dup[0]]]
        raise MergeRefused(f"chunks {_ranges(dup)} are in more than one part ({', '.join(who)})")
    if np.any(cover == 0):
        raise MergeRefused(
            f"chunks {_ranges(np.flatnonzero(cover == 0))} of {len(cover)} are in no part (a shard is missing)"
        )
    return statuses


def virtual_layouts(parts: Sequence[Path], statuses, out: Path, fields: dict[str, FieldSpec], shape, chunk: int):
    """Per field, an HDF5 virtual layout that maps every chunk of the grid to the part holding
    it (runs of consecutive chunks as at most ``2 * ndim`` hyperslabs each); sources are named
    relative to ``out``'s directory."""
    size = int(np.prod(shape, dtype=np.int64))
    spans = []  # (source name, flat start, flat stop)
    for p, s in zip(parts, statuses):
        name = os.path.relpath(Path(p).resolve(), Path(out).resolve().parent)
        done = np.flatnonzero(s.chunks_done)
        breaks = np.flatnonzero(np.diff(done) != 1) + 1
        for run in np.split(done, breaks):
            if len(run):
                spans.append((name, int(run[0]) * chunk, min((int(run[-1]) + 1) * chunk, size)))
    layouts = {}
    for field, spec in fields.items():
        full = tuple(shape) + spec.trailing
        layout = h5py.VirtualLayout(shape=full, dtype=np.dtype(spec.dtype))
        for name, start, stop in spans:
            source = h5py.VirtualSource(name, field, shape=full)
            for idx, _, _ in flat_range_slices(start, stop, tuple(shape)):
                layout[idx] = source[idx]
        layouts[field] = layout
    return layouts


@locks_output("out")
def merge_parts(parts: Sequence[Path], out: Path, *, force: bool = False, virtual: bool = False) -> Path:
    """Stitch complete part files into the standard result file ``out``: a copy, or with
    ``virtual`` a file of HDF5 virtual datasets over the parts (no data copied; the same
    reader API and values, but the parts must stay where they are, see the module docstring), holding the lock of ``out``
    (:mod:`rfpt_jax.io.lock`); a part that cannot be read is :class:`MergeRefused`."""
    parts, out = [Path(p) for p in parts], Path(out)
    if any(out.resolve() == p.resolve() for p in parts if p.exists()):
        raise MergeRefused(f"the output {out} is one of the parts")
    statuses = check_parts(parts)
    if out.exists() and not force:
        raise MergeRefused(f"{out} exists; use --force to overwrite it")
    chunk, n_chunks = statuses[0].chunk_size, len(statuses[0].chunks_done)
    with open_result(parts[0]) as f0:
        shape = f0["regime"].shape
        axes = {name: f0[name][()] for name in (d.label or next(iter(d.keys())) for d in f0["regime"].dims)}
        fields = _fields(f0)
        attrs = {k: v for k, v in f0.attrs.items() if k not in (SHARD_ATTR, "complete", "created", "wall_time_s")}
    size = int(np.prod(shape, dtype=np.int64))
    out.parent.mkdir(parents=True, exist_ok=True)
    layouts = virtual_layouts(parts, statuses, out, fields, shape, chunk) if virtual else None
    rf = ResultFile(out, axes, fields, n_chunks=n_chunks, chunk_size=chunk, attrs=attrs, virtual=layouts)
    try:
        wall = 0.0
        for p, s in zip(parts, statuses):
            with open_result(p) as f:
                for i in [] if virtual else np.flatnonzero(s.chunks_done):
                    start, stop = int(i) * chunk, min((int(i) + 1) * chunk, size)
                    rf.write(start, stop, {k: read_flat(f[k], start, stop, shape) for k in fields}, int(i))
                if "traces" in f and "traces" not in rf.f:
                    f.copy(f["traces"], rf.f, "traces")
                wall += float(f.attrs.get("wall_time_s", np.nan))
        if virtual:
            rf.f["chunks_done"][:] = 1
            rf.f.attrs["virtual"] = True
        rf.f.attrs["merged_from"] = json.dumps([p.name for p in parts])
        rf.finish(wall_time_s=wall)
    except ResultFileError as e:  # a part was damaged after it was checked
        rf.close()
        out.unlink(missing_ok=True)
        raise MergeRefused(str(e)) from None
    except BaseException:
        rf.close()
        out.unlink(missing_ok=True)
        raise
    rf.close()
    return out
