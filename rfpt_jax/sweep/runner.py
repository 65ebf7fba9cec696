"""Run a resolved config into an HDF5 result file (used by the CLI and by notebooks).

Reliability (see README "Reliability"): results are written and flushed chunk by chunk, each
chunk is marked in ``chunks_done`` after its data, and ``complete`` is set last. An existing
output file is never overwritten without ``force``; an incomplete one is continued with
``resume`` (only its missing chunks are computed, with the chunk size stored in the file, so the
result is identical to an uninterrupted run), provided it was written with the same config
(``config_hash``). SIGINT and SIGTERM stop the sweep between chunk writes with
:class:`Interrupted`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import jax
import numpy as np

from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.analysis.precision import float32_warnings
from rfpt_jax.config.schema import ResolvedConfig
from rfpt_jax.io.lock import locks_output
from rfpt_jax.io.parts import SHARD_ATTR, shard_chunks
from rfpt_jax.io.storage import FileStatus, ResultFile, file_status, read_flat, select_fields
from rfpt_jax.sweep.driver import chunk_layout, field_specs, local_devices, run_chunks
from rfpt_jax.version import package_version

#: set to 1 to print ``rfpt-sweep: chunk I of N written`` on stderr after each chunk (tests)
TRACE_ENV = "RFPT_SWEEP_TRACE_CHUNKS"


class SweepRefused(Exception):
    """The output file cannot be used as asked (exists, incomplete, other config); one line."""


class Float32RangeWarning(UserWarning):
    """A float32 sweep has parameters outside the range where float32 agrees with float64."""


class Interrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM stopped a sweep; the chunks written so far are kept in ``path``."""

    def __init__(self, signum: int, path: Optional[Path] = None, done: int = 0, total: int = 0):
        super().__init__(signum)
        self.signum, self.path, self.done, self.total = signum, path, done, total


@dataclass
class SweepSummary:
    path: Path
    points: int
    shape: tuple
    axes: tuple
    seconds: float
    steps: int
    devices: int
    counts: dict = field(default_factory=dict)
    chunks_computed: int = 0
    chunks_total: int = 0
    already_complete: bool = False
    shard: Optional[tuple] = None
    refined_points: int = 0

    def text(self) -> str:
        grid = " x ".join(f"{a}[{n}]" for a, n in zip(self.axes, self.shape)) or "a single point"
        share = f"shard {self.shard[0]}/{self.shard[1]} of " if self.shard else ""
        if self.already_complete:
            return f"{self.path} is already complete ({share}{self.points} points, {grid}); nothing to do."
        rate = self.points / self.seconds if self.seconds > 0 else float("inf")
        counts = ", ".join(f"{k} {v}" for k, v in self.counts.items())
        refined = f" Refined {self.refined_points} points at the regime boundaries." if self.refined_points else ""
        resumed = (
            f" Resumed: computed the {self.chunks_computed} missing of {self.chunks_total} chunks."
            if self.chunks_computed < self.chunks_total
            else ""
        )
        return (
            f"Swept {share}{self.points} points ({grid}) x {self.steps} steps in {self.seconds:.2f} s "
            f"({rate:,.0f} points/s, {rate * self.steps:.3g} steps/s) on {self.devices} "
            f"{local_devices()[0].platform} device(s). Regimes: {counts}. Results: {self.path}{refined}{resumed}"
        )


def default_output(resolved: ResolvedConfig) -> Path:
    cfg = resolved.cfg
    return Path(cfg.output_path() or Path("sweeps") / f"{cfg.name}.h5")


def check_existing(out: Path, config_hash: str, *, resume: bool, force: bool) -> Optional[FileStatus]:
    """Decide what to do with an existing output file.

    Returns ``None`` to write a new file, or the status of the file to continue (``resume``; a
    complete status means nothing is left to do). Raises :class:`SweepRefused` otherwise.
    """
    out = Path(out)
    if out.is_dir():
        raise SweepRefused(f"output {str(out)!r} is a directory")
    if force or not out.exists():
        return None
    try:
        status = file_status(out)
    except (OSError, ValueError) as e:
        raise SweepRefused(
            f"{out} exists and is not a readable result file ({e}); use --force to overwrite it"
        ) from None
    if resume and status.config_hash != config_hash:
        raise SweepRefused(
            f"cannot resume {out}: it was written with a different config (config_hash "
            f"{status.config_hash[:12]} != {config_hash[:12]}); use the same config and --set "
            "options, another --out, or --force to start over"
        )
    if resume:
        return status
    if status.complete:
        raise SweepRefused(
            f"{out} already holds a complete sweep; use --force to overwrite it or --out for another file"
        )
    raise SweepRefused(
        f"{out} holds an incomplete sweep ({status.n_done} of {len(status.chunks_done)} chunks); "
        "continue it with --resume or start over with --force"
    )


@locks_output("out")  # one writer per output file (rfpt_jax.io.lock), before it is read or replaced
def sweep_to_file(
    resolved: ResolvedConfig,
    out: Path,
    *,
    n_devices: Optional[int] = None,
    progress: Optional[Callable[[int, int], Callable[[int], None]]] = None,
    resume: bool = False,
    force: bool = False,
    shard: Optional[tuple[int, int]] = None,
) -> SweepSummary:
    """Sweep the config's grid and write the result file chunk by chunk.

    ``resume``: continue an incomplete file written with the same config (only its missing
    chunks are computed); ``force``: overwrite an existing file. Without either, an existing
    file raises :class:`SweepRefused`. Warns with :class:`Float32RangeWarning` for float32 runs
    outside the safe range (:mod:`rfpt_jax.analysis.precision`). SIGINT/SIGTERM raise
    :class:`Interrupted` after closing the file cleanly (when called from the main thread).
    Holds the output's lock throughout (:class:`rfpt_jax.io.lock.OutputLocked` if another process
    writes it); a new file that cannot fit on its disk raises :class:`rfpt_jax.io.storage.NoSpace`.

    ``shard = (i, n)``: compute only the ``i``-th of ``n`` contiguous blocks of chunks
    (:func:`rfpt_jax.io.parts.shard_chunks`) into ``out``, a part file (HDF5 chunks allocated when
    written; attribute ``shard``) that :func:`rfpt_jax.io.parts.merge_parts` stitches with the others.
    Memory does not depend on the grid size: one chunk in flight, regimes counted per chunk.
    """
    out = Path(out)
    cfg = resolved.cfg
    dtype = np.dtype(cfg.run.dtype)
    from rfpt_jax.sweep.continuation import plan

    # independent points, or continuation along run.continuation: then every computed point is a
    # whole line of ``per`` file points along that axis (stored last)
    sp = plan(resolved)
    problem, grid, per = sp.problem, sp.grid, sp.per_point
    n_devices = n_devices or len(local_devices())
    status = check_existing(out, cfg.hash(), resume=resume, force=force)
    shard_text = f"{shard[0]}/{shard[1]}" if shard else ""
    if status is not None and status.shard != shard_text:
        raise SweepRefused(f"cannot resume {out}: it holds {_share(status.shard)}, not {_share(shard_text)}")
    if shard and cfg.refine is not None:
        raise SweepRefused("refine: not with --shard (refinement needs the whole coarse map); sweep without it")
    if per > 1 and cfg.refine is not None:
        raise SweepRefused("refine: not with run.continuation; sweep without one of them")
    file_shape = tuple(len(v) for v in sp.file_axes.values())
    summary = SweepSummary(
        path=out,
        points=grid.size * per,
        shard=shard,
        shape=file_shape,
        axes=tuple(sp.file_axes),
        seconds=0.0,
        steps=getattr(problem, "steps", cfg.run.steps),
        devices=n_devices,
    )
    if status is not None and status.complete:
        summary.already_complete = True
        return summary
    for msg in float32_warnings(resolved):
        warnings.warn(msg, Float32RangeWarning, stacklevel=2)
    try:  # a lean output stores only the fields the config names
        specs = select_fields(field_specs(resolved.problem(), grid.base, dtype), cfg.output_fields())
    except ValueError as e:
        raise SweepRefused(str(e)) from None
    # chunks count computed points; the file's chunk_size counts file points (chunk * per)
    if status is None:
        chunk, n_chunks = chunk_layout(grid.size, max(1, cfg.run.chunk // per))
        share = shard_chunks(n_chunks, shard) if shard else range(n_chunks)
        todo = list(share)
        out.parent.mkdir(parents=True, exist_ok=True)
        rf = ResultFile(
            out,
            sp.file_axes,
            specs,
            n_chunks=n_chunks,
            chunk_size=chunk * per,
            sparse=bool(shard),
            share=len(share) / n_chunks,
            attrs={
                "config": cfg.to_yaml(),
                "config_hash": cfg.hash(),
                "rfpt_jax_version": package_version(),
                "jax_version": jax.__version__,
                "dtype": cfg.run.dtype,
                "device_kind": local_devices()[0].device_kind,
                "device_count": n_devices,
                **({SHARD_ATTR: shard_text} if shard else {}),
            },
        )
    else:  # the file's own layout: the same chunk boundaries whatever the device count now
        chunk, n_chunks = status.chunk_size // per, len(status.chunks_done)
        if chunk_layout(grid.size, chunk) != (chunk, n_chunks):
            raise SweepRefused(f"cannot resume {out}: its chunk layout does not match the grid")
        share = shard_chunks(n_chunks, shard) if shard else range(n_chunks)
        todo = [i for i in share if not status.chunks_done[i]]
        rf = ResultFile.reopen(out, specs)
    trace = os.environ.get(TRACE_ENV) == "1"
    stop = _Signals()
    counts = np.zeros(len(REGIME_NAMES), np.int64)
    summary.points = per * sum(min((i + 1) * chunk, grid.size) - i * chunk for i in share)

    def count(regime):
        counts[:] += np.bincount(regime[regime >= 0].astype(np.int64).ravel(), minlength=len(counts))[: len(counts)]

    t0 = time.perf_counter()
    try:
        with stop.installed():
            tick = progress(grid.size, n_chunks) if progress else None

            def on_chunk(i, start, stop_, res):
                if per > 1:
                    res = {k: v.reshape(-1, *v.shape[2:]) for k, v in res.items()}
                with stop.deferred():  # a chunk is written and marked completely, or not at all
                    rf.write(start * per, stop_ * per, res, i)
                count(res["regime"])
                if trace:
                    print(f"rfpt-sweep: chunk {i} of {n_chunks} written", file=sys.stderr, flush=True)

            run_chunks(
                problem,
                grid,
                chunk=chunk,
                dtype=dtype,
                n_devices=n_devices,
                on_chunk=on_chunk,
                todo=todo,
                progress=tick,
            )
            if cfg.refine is not None:  # regime boundaries at factor x the resolution (rfpt_jax.sweep.refine)
                summary.refined_points = _refine(rf.f, problem, grid, cfg, dtype, n_devices, stop, specs)
            if cfg.traces and (
                shard is None or shard[0] == 0
            ):  # closed loop: full time series of a few grid points (rfpt_jax.sweep.traces)
                from rfpt_jax.sweep.traces import write_traces

                with stop.deferred():
                    write_traces(rf.f, problem, grid, cfg.traces, dtype)
            summary.seconds = time.perf_counter() - t0
            with stop.deferred():
                rf.finish(wall_time_s=summary.seconds)
    except Interrupted as e:
        done = int(np.count_nonzero(rf.f["chunks_done"][()])) if rf.f.id.valid else 0
        rf.close()
        raise Interrupted(e.signum, out, done, n_chunks) from None
    finally:
        if rf.f.id.valid:  # chunks written by an earlier run, read one chunk at a time
            for i in sorted(set(share) - set(todo)):
                count(read_flat(rf.f["regime"], i * chunk * per, min((i + 1) * chunk, grid.size) * per, file_shape))
        rf.close()
    summary.counts = {REGIME_NAMES[i]: int(c) for i, c in enumerate(counts[: len(REGIME_NAMES)])}
    summary.chunks_computed, summary.chunks_total = len(todo), n_chunks
    return summary


def _refine(h5, problem, grid, cfg, dtype, n_devices, stop, specs) -> int:
    """Sweep (or finish) the refinement levels of the boundary points (:mod:`rfpt_jax.sweep.refine`)."""
    from rfpt_jax.sweep.refine import sweep_levels

    return sweep_levels(
        h5,
        problem,
        grid,
        factor=cfg.refine.factor,
        levels=cfg.refine.levels,
        log=cfg.log_axes(),
        chunk=cfg.run.chunk,
        dtype=dtype,
        n_devices=n_devices,
        deferred=stop.deferred,
        specs=specs,
    )


def _share(shard_text: str) -> str:
    return (
        f"shard {shard_text} of a sharded sweep (--shard {shard_text})" if shard_text else "a whole sweep (no --shard)"
    )


class _Signals:
    """SIGINT/SIGTERM -> :class:`Interrupted`; postponed while inside :meth:`deferred`."""

    def __init__(self):
        self.deferring, self.pending = False, None

    def _handler(self, signum, frame):
        if self.deferring:
            self.pending = signum
        else:
            raise Interrupted(signum)

    @contextlib.contextmanager
    def installed(self):
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        old = {s: signal.signal(s, self._handler) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            for s, h in old.items():
                signal.signal(s, h)

    @contextlib.contextmanager
    def deferred(self):
        self.deferring = True
        try:
            yield
        finally:
            self.deferring = False
        if self.pending is not None:
            raise Interrupted(self.pending)
