"""Run a resolved :class:`~rfpt_jax.config.plan.SweepPlan` into an HDF5 result file (used by the CLI and by notebooks).

Reliability (see README "Reliability"): results are written and flushed chunk by chunk, each
chunk is marked in ``chunks_done`` after its data, and ``complete`` is set last. An existing
output file is never overwritten without ``force``; an incomplete one is continued with
``resume`` (only its missing chunks are computed, with the chunk size stored in the file, so the
result is identical to an uninterrupted run), provided it was written with the same config
(``config_hash``). SIGINT and SIGTERM stop the sweep with :class:`Interrupted` within about a
quarter of a second of computation (chunks run in segments, :func:`rfpt_jax.sweep.driver.run_chunks`),
never inside a chunk write; a second signal ends the process at once.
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
from rfpt_jax.config.plan import SweepPlan
from rfpt_jax.config.schema import as_plan
from rfpt_jax.io.existing import SweepRefused, check_existing
from rfpt_jax.io.lock import output_lock
from rfpt_jax.io.parts import SHARD_ATTR, shard_chunks
from rfpt_jax.io.storage import FileStatus, ResultFile, read_flat, select_fields
from rfpt_jax.sweep.continuation import FileLayout, file_layout
from rfpt_jax.sweep.curves import compute_curves
from rfpt_jax.sweep.driver import chunk_layout, compile_ahead, compile_timer, field_specs, local_devices, run_chunks
from rfpt_jax.sweep.refine import sweep_levels
from rfpt_jax.sweep.traces import compile_trace_program, write_traces
from rfpt_jax.version import package_version

#: set to 1 to print ``rfpt-sweep: chunk I of N written`` on stderr after each chunk and
#: ``rfpt-sweep: progress X of Y point-steps`` after each segment (tests)
TRACE_ENV = "RFPT_SWEEP_TRACE_CHUNKS"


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
    chunks_total: int = 0  # of this run's share: the whole sweep, or the shard's
    already_complete: bool = False
    shard: Optional[tuple] = None
    refined_points: int = 0
    compile_seconds: float = 0.0
    curves_computed: int = 0  # requests of curves: computed by this run
    curves_total: int = 0

    def text(self) -> str:
        grid = " x ".join(f"{a}[{n}]" for a, n in zip(self.axes, self.shape)) or "a single point"
        share = f"shard {self.shard[0]}/{self.shard[1]} of " if self.shard else ""
        if self.already_complete:
            return f"{self.path} is already complete ({share}{self.points} points, {grid}); nothing to do."
        if self.curves_total and not self.points:  # curves: and no grid
            kept = self.curves_total - self.curves_computed
            return (
                f"Continued {self.curves_total} curves: requests in {self.seconds:.2f} s"
                + (f" ({kept} kept from the file)" if kept else "")
                + f". Results: {self.path}"
            )
        compiling = min(self.compile_seconds, self.seconds)  # compile threads overlap the main thread
        computing = self.seconds - compiling
        rate = (
            f"{self.points / computing:,.0f} points/s, {self.points * self.steps / computing:.3g} steps/s"
            if computing >= 0.01
            else "under 0.01 s"
        )
        counts = ", ".join(f"{k} {v}" for k, v in self.counts.items())
        refined = f" Refined {self.refined_points} points at the regime boundaries." if self.refined_points else ""
        if self.curves_total:
            kept = self.curves_total - self.curves_computed
            refined += f" Curves: {self.curves_total} requests" + (f" ({kept} kept from the file)." if kept else ".")
        resumed = (
            f" Resumed: computed the {self.chunks_computed} missing of {self.chunks_total} chunks."
            if self.chunks_computed < self.chunks_total
            else ""
        )
        if self.shard and self.chunks_total == 0:
            resumed = " This shard holds no chunk (more shards than chunks: use fewer, or a smaller run.chunk)."
        return (
            f"Swept {share}{self.points} points ({grid}) x {self.steps} steps in {self.seconds:.2f} s "
            f"(compiling {compiling:.2f} s; computing {rate}) on {self.devices} "
            f"{local_devices()[0].platform} device(s). Regimes: {counts}. Results: {self.path}{refined}{resumed}"
        )


def default_output(plan: SweepPlan) -> Path:
    """The plan's result file: ``output:``, or ``sweeps/<name>.h5``."""
    return plan.output


@dataclass(frozen=True)
class ChunkPlan:
    """Which chunks a run computes: ``chunk`` computed points per chunk (the file's chunks hold
    ``chunk * per_point`` file points), ``n_chunks`` in all, ``share`` this run's (all, or a
    shard's), ``todo`` those of ``share`` not yet in the file."""

    chunk: int
    n_chunks: int
    share: range
    todo: tuple[int, ...]


def sweep_to_file(
    plan: SweepPlan | str | os.PathLike,
    out: Optional[Path] = None,
    *,
    n_devices: Optional[int] = None,
    progress: Optional[Callable[[float], Callable[[float], None]]] = None,
    resume: bool = False,
    force: bool = False,
    shard: Optional[tuple[int, int]] = None,
) -> SweepSummary:
    """Sweep the plan's grid (``plan``: from :func:`rfpt_jax.load_config`, or a config path) and
    write the result file ``out`` (default ``plan.output``) chunk by chunk.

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
    plan = as_plan(plan)
    out = Path(plan.output if out is None else out)
    with output_lock(out):  # one writer per output file, before it is read or replaced
        return _sweep_holding_lock(plan, out, n_devices, progress, resume, force, shard)


def _sweep_holding_lock(plan: SweepPlan, out: Path, n_devices, progress, resume, force, shard) -> SweepSummary:
    # independent points, or continuation along run.continuation: then every computed point is a
    # whole line of ``per_point`` file points along that axis (stored last)
    layout = file_layout(plan)
    n_devices = n_devices or len(local_devices())
    status = check_existing(out, plan.config_hash, resume=resume, force=force)
    _check_request(plan, out, status, shard, layout.per_point)
    summary = SweepSummary(
        path=out,
        points=layout.grid.size * layout.per_point,
        shard=shard,
        shape=tuple(len(v) for v in layout.file_axes.values()),
        axes=tuple(layout.file_axes),
        seconds=0.0,
        steps=plan.steps,
        devices=n_devices,
    )
    if status is not None and status.complete:
        summary.already_complete = True
        return summary
    if plan.curves and not plan.axes:  # curves: and no grid: the curves alone
        return _curves_only(plan, out, status, summary)
    for msg in plan.warnings:
        warnings.warn(msg, Float32RangeWarning, stacklevel=2)
    try:  # a lean output stores only the fields the config names
        specs = select_fields(field_specs(plan.problem, layout.grid.base, plan.dtype), plan.fields)
    except ValueError as e:
        raise SweepRefused(str(e)) from None
    chunks = _chunk_plan(plan, layout, status, shard, out)
    if status is None:
        out.parent.mkdir(parents=True, exist_ok=True)
        rf = _new_result_file(out, plan, layout, specs, chunks, shard, n_devices)
    else:
        rf = ResultFile.reopen(out, specs)
    per, size = layout.per_point, layout.grid.size
    summary.points = per * sum(min((i + 1) * chunks.chunk, size) - i * chunks.chunk for i in chunks.share)
    counts = np.zeros(len(REGIME_NAMES), np.int64)
    try:
        with compile_timer() as compiling:
            summary.refined_points, summary.seconds, ahead, summary.curves_computed = _compute(
                rf, plan, layout, chunks, shard, n_devices, counts, progress
            )
        summary.curves_total = len(plan.curves) if shard is None else 0
        summary.compile_seconds = ahead + compiling[0]
    except Interrupted as e:
        done = int(np.count_nonzero(rf.f["chunks_done"][()])) if rf.f.id.valid else 0
        rf.close()
        raise Interrupted(e.signum, out, done, chunks.n_chunks) from None
    finally:
        if rf.f.id.valid:  # chunks written by an earlier run, read one chunk at a time
            for i in sorted(set(chunks.share) - set(chunks.todo)):
                start, stop = i * chunks.chunk * per, min((i + 1) * chunks.chunk, size) * per
                _count(counts, read_flat(rf.f["regime"], start, stop, summary.shape))
        rf.close()
    summary.counts = {REGIME_NAMES[i]: int(c) for i, c in enumerate(counts[: len(REGIME_NAMES)])}
    summary.chunks_computed, summary.chunks_total = len(chunks.todo), len(chunks.share)
    return summary


def _check_request(plan: SweepPlan, out: Path, status: Optional[FileStatus], shard, per_point: int) -> None:
    """Refuse what the plan cannot do: resume another share, refine a shard or a continuation."""
    shard_text = f"{shard[0]}/{shard[1]}" if shard else ""
    if status is not None and status.shard != shard_text:
        raise SweepRefused(f"cannot resume {out}: it holds {_share(status.shard)}, not {_share(shard_text)}")
    if shard and plan.refine is not None:
        raise SweepRefused("refine: not with --shard (refinement needs the whole coarse map); sweep without it")
    if per_point > 1 and plan.refine is not None:
        raise SweepRefused("refine: not with run.continuation; sweep without one of them")
    if shard and plan.curves:
        raise SweepRefused("curves: not with --shard (sweep the curves in one run, without --shard)")


def _chunk_plan(plan: SweepPlan, layout: FileLayout, status: Optional[FileStatus], shard, out: Path) -> ChunkPlan:
    """A new file's chunk layout (from ``run.chunk``), or that of the file being resumed (the
    same chunk boundaries whatever the device count now)."""
    size, per = layout.grid.size, layout.per_point
    if status is None:
        chunk, n_chunks = chunk_layout(size, max(1, plan.chunk // per))
    else:
        chunk, n_chunks = status.chunk_size // per, len(status.chunks_done)
        if chunk_layout(size, chunk) != (chunk, n_chunks):
            raise SweepRefused(f"cannot resume {out}: its chunk layout does not match the grid")
    share = shard_chunks(n_chunks, shard) if shard else range(n_chunks)
    todo = share if status is None else [i for i in share if not status.chunks_done[i]]
    return ChunkPlan(chunk, n_chunks, share, tuple(todo))


def _new_result_file(out: Path, plan: SweepPlan, layout: FileLayout, specs, chunks: ChunkPlan, shard, n_devices):
    """Create the result file, its datasets and the attributes that describe the run."""
    return ResultFile(
        out,
        layout.file_axes,
        specs,
        n_chunks=chunks.n_chunks,
        chunk_size=chunks.chunk * layout.per_point,
        sparse=bool(shard),
        share=len(chunks.share) / chunks.n_chunks,
        attrs=_file_attrs(plan, shard, n_devices),
    )


def _file_attrs(plan: SweepPlan, shard, n_devices: int) -> dict:
    """The root attributes that describe the run."""
    return {
        "config": plan.config_yaml,
        "config_hash": plan.config_hash,
        "rfpt_jax_version": package_version(),
        "jax_version": jax.__version__,
        "dtype": plan.dtype.name,
        "device_kind": local_devices()[0].device_kind,
        "device_count": n_devices,
        **({SHARD_ATTR: f"{shard[0]}/{shard[1]}"} if shard else {}),
    }


def _count(counts: np.ndarray, regime: np.ndarray) -> None:
    counts[:] += np.bincount(regime[regime >= 0].astype(np.int64).ravel(), minlength=len(counts))[: len(counts)]


def _compute(
    rf, plan: SweepPlan, layout: FileLayout, chunks: ChunkPlan, shard, n_devices, counts, progress
) -> tuple[int, float, float, int]:
    """Compute the chunks to do, the refinement levels, the traces and the curves into ``rf``,
    then mark it complete; SIGINT/SIGTERM wait for the write in progress. Returns the refined
    point count, the seconds taken, those spent compiling the sweep's programs ahead
    (:func:`compile_ahead`) and the number of curve requests computed."""
    t0 = time.perf_counter()
    trace = os.environ.get(TRACE_ENV) == "1"
    stop = _Signals()
    per, refined = layout.per_point, 0
    with stop.installed():
        point_steps = per * plan.steps  # of one computed point
        todo_points = sum(min((i + 1) * chunks.chunk, layout.grid.size) - i * chunks.chunk for i in chunks.todo)
        total = float(todo_points * point_steps)
        tick = progress(total) if progress else None
        tick = _traced(tick, total) if trace else tick

        def on_chunk(i, start, stop_, res):
            if per > 1:
                res = {k: v.reshape(-1, *v.shape[2:]) for k, v in res.items()}
            with stop.deferred():  # a chunk is written and marked completely, or not at all
                rf.write(start * per, stop_ * per, res, i)
            _count(counts, res["regime"])
            if trace:
                print(f"rfpt-sweep: chunk {i} of {chunks.n_chunks} written", file=sys.stderr, flush=True)

        traced = plan.traces and (shard is None or shard[0] == 0)  # closed loop: time series of a few points
        compiling = 0.0
        if chunks.todo:
            names = [*layout.grid.params(0, 1, np.float64)]
            compiling = compile_ahead(
                layout.problem,
                layout.grid,
                chunk=chunks.chunk,
                dtype=plan.dtype,
                n_devices=n_devices,
                extra=[lambda: compile_trace_program(plan.problem, names, plan.dtype)] if traced else [],
            )
        run_chunks(
            layout.problem,
            layout.grid,
            chunk=chunks.chunk,
            dtype=plan.dtype,
            n_devices=n_devices,
            on_chunk=on_chunk,
            todo=chunks.todo,
            progress=tick,
            point_steps=point_steps,
        )
        if plan.refine is not None:  # regime boundaries at factor x the resolution (rfpt_jax.sweep.refine)
            refined = sweep_levels(
                rf.f,
                plan.problem,
                plan.grid,
                factor=plan.refine.factor,
                levels=plan.refine.levels,
                log=dict(plan.log_axes),
                chunk=plan.chunk,
                dtype=plan.dtype,
                n_devices=n_devices,
                deferred=stop.deferred,
                specs=rf.fields,
            )
        if traced:
            with stop.deferred():
                write_traces(rf.f, plan.problem, plan.grid, plan.traces, plan.dtype)
        computed = _compute_curves(rf, plan, stop) if shard is None else 0
        seconds = time.perf_counter() - t0
        with stop.deferred():
            rf.finish(wall_time_s=seconds)
    return refined, seconds, compiling, computed


def _compute_curves(rf, plan: SweepPlan, stop: "_Signals") -> int:
    """The plan's ``curves:`` requests missing from ``rf``, each stored when done (so
    ``--resume`` keeps the finished ones); returns how many were computed."""
    if not plan.curves:
        return 0
    from rfpt_jax.io.curves import finished_requests, write_request

    def store(result):
        with stop.deferred():
            write_request(rf.f, result.request, result.stored, kind=plan.curves[result.request].type)

    return len(compute_curves(plan, skip=sorted(finished_requests(rf.f)), on_result=store))


def _curves_only(plan: SweepPlan, out: Path, status: Optional[FileStatus], summary: SweepSummary) -> SweepSummary:
    """A config with ``curves:`` and no grid: a file of the curves alone (no grid datasets)."""
    if status is None:
        out.parent.mkdir(parents=True, exist_ok=True)
        rf = ResultFile.curves_only(out, _file_attrs(plan, None, summary.devices))
    else:
        rf = ResultFile.reopen(out, {})
    t0, stop = time.perf_counter(), _Signals()
    try:
        with stop.installed():
            summary.curves_computed = _compute_curves(rf, plan, stop)
            summary.seconds = time.perf_counter() - t0
            with stop.deferred():
                rf.finish(wall_time_s=summary.seconds)
    except Interrupted as e:
        rf.close()
        raise Interrupted(e.signum, out, 0, 0) from None
    finally:
        rf.close()
    summary.points, summary.shape, summary.axes, summary.curves_total = 0, (), (), len(plan.curves)
    return summary


def _traced(tick, total: float):
    """``tick`` that also prints the progress on stderr (:data:`TRACE_ENV`)."""
    done = [0.0]

    def traced(n: float):
        done[0] += n
        print(f"rfpt-sweep: progress {done[0]:.0f} of {total:.0f} point-steps", file=sys.stderr, flush=True)
        if tick is not None:
            tick(n)

    return traced


def _share(shard_text: str) -> str:
    return (
        f"shard {shard_text} of a sharded sweep (--shard {shard_text})" if shard_text else "a whole sweep (no --shard)"
    )


class _Signals:
    """SIGINT/SIGTERM -> :class:`Interrupted`; postponed while inside :meth:`deferred`. After the
    first signal the default handlers are back, so a second Ctrl-C ends the process at once."""

    def __init__(self):
        self.deferring, self.pending = False, None

    def _handler(self, signum, frame):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_DFL)
        if sys.stderr.isatty():  # someone at a terminal: say what the next Ctrl-C does
            name = signal.Signals(signum).name
            print(f"rfpt-sweep: {name}: stopping (again to quit at once)", file=sys.stderr, flush=True)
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
