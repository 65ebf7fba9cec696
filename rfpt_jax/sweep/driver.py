"""Sweep driver: flattened grid -> fixed-size chunks -> sharded ``jit(vmap(...))`` programs -> HDF5.

The grid is the cartesian product of the axes (C order, first axis slowest). For each chunk the
host builds the parameter arrays of ``chunk`` consecutive flat indices (the batch is padded to a
multiple of the device count, and the last chunk by repeating the last point; padded results are
discarded) and puts them on the devices sharded along a 1-D mesh. A problem with stages
(:mod:`rfpt_jax.engine.stages`) runs as three programs, ``begin``, ``advance`` (every phase, in
host-driven segments of about :data:`SEGMENT_SECONDS`: interrupts and progress within a chunk)
and ``finish``; any other problem's ``point`` runs as one program per chunk. Chunk ``i + 1``
starts before chunk ``i`` is read back and written, so the devices do not wait for the file.
Every chunk has the same shape, so one compilation serves the whole sweep and any later sweep of
the same structure (new parameter *values* never recompile); :func:`compile_ahead` compiles a
sweep's programs side by side before the first chunk.

The chunk layout (``chunk_layout``) depends only on the grid size and ``run.chunk``, never on the
device count, so a sweep can be resumed on a machine with another device count. Results never
depend on the chunk size or on the segments (each point is computed independently, in
micro-batches of whole vector groups, see :func:`batch_layout` and :func:`_batched`, and
per-point random streams are keyed by the point's flat grid index ``_index``, see
:meth:`Grid.params`); a closed loop on another device count agrees to rounding only (XLA fuses
the partitioned program differently). A closed loop's stages are called once per micro-batch
(one per device in each call; a chunk of at least ``SPLIT * MIN_SPLIT`` points per device has
at least ``SPLIT``): the driver makes no call whose points have all diverged, moves diverged
points together and runs the baseline once per set of points that read the same parameters
(:class:`_Layout`, :func:`_shared_runs`; bit-identical).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import functools
import math
import os
import threading
import time
from typing import Any, Callable, Iterable, NamedTuple, Optional

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from rfpt_jax.config.grid import INDEX, Grid
from rfpt_jax.engine.stages import Stages
from rfpt_jax.io.storage import FieldSpec

__all__ = [
    "CACHE_ENV",
    "INDEX",
    "Grid",
    "batch_layout",
    "chunk_layout",
    "compile_ahead",
    "compile_timer",
    "compiled_programs",
    "compiler_options",
    "compilation_cache_dir",
    "configure_cpu_devices",
    "enable_compilation_cache",
    "field_specs",
    "local_devices",
    "micro_batch",
    "run_chunks",
    "sweep_to_arrays",
]


def configure_cpu_devices(n: Optional[int] = None) -> None:
    """Ask for ``n`` JAX CPU devices (default: one per core). Must run before JAX is used."""
    n = n or os.cpu_count() or 1
    try:
        jax.config.update("jax_num_cpu_devices", int(n))
    except Exception:  # backend already initialised: keep what we have
        pass


#: environment variable naming the persistent compilation cache directory ("off": none)
CACHE_ENV = "RFPT_JAX_CACHE"


def compilation_cache_dir() -> Optional[str]:
    """Directory of the persistent XLA compilation cache: ``$RFPT_JAX_CACHE`` ("off" / "0" /
    empty: none), by default ``$XDG_CACHE_HOME/rfpt-jax/xla`` (``~/.cache/rfpt-jax/xla``)."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in ("", "0", "off", "no", "false") else os.path.expanduser(value)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "rfpt-jax", "xla")


def enable_compilation_cache(max_mb: float = 512) -> Optional[str]:
    """Keep compiled sweep programs on disk (:func:`compilation_cache_dir`), so a later run of
    the same config structure skips most of the compilation (``configs/tora.yaml``: the first
    sweep of a new process 3.9 s -> 2.3 s). Programs that compile in under 0.2 s are not
    stored. Above ``max_mb`` the oldest entries are deleted here (JAX's own size cap needs
    the ``filelock`` package). Returns the directory, or None (switched off, or not
    creatable: then nothing is cached)."""
    path = compilation_cache_dir()
    if path is None:
        return None
    try:
        os.makedirs(path, exist_ok=True)
        _trim_cache(path, max_mb * 2**20)
    except OSError:
        return None
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.2)
    return path


def _trim_cache(path: str, max_bytes: float) -> None:
    """Delete the least recently modified files of ``path`` until the rest fit in ``max_bytes``."""
    files = [e for e in os.scandir(path) if e.is_file()]
    files.sort(key=lambda e: e.stat().st_mtime)
    total = sum(e.stat().st_size for e in files)
    for e in files:
        if total <= max_bytes:
            break
        total -= e.stat().st_size
        os.remove(e.path)


def local_devices() -> list:
    """This process's devices (all devices unless ``jax.distributed`` runs several processes).

    A sweep runs on every local device by default, on any backend (CPU devices from
    :func:`configure_cpu_devices`, or every GPU of a CUDA machine); each process of a
    multi-process job computes its own shard on its own devices (:mod:`rfpt_jax.io.parts`).
    """
    return jax.local_devices()


def micro_batch(problem, platform: str) -> Optional[int]:
    """Points per device per pass through the step loop (``None``: the whole local batch).

    On CPU every fused operation of a loop body streams its arrays over the whole batch once per
    step; a closed-loop body has dozens of them, so a batch larger than the caches makes every
    step memory-bound, while tiny batches pay the per-kernel overhead. Rolling micro-batches one
    after another (``lax.map``) keeps them in cache (closed loops 1024 points: 1.08x over 256 and
    1.03x over 5000 for TORA, 1.12x over 256 for the springs; the affine map 4096 points:
    1.6-2x over the whole batch). Results do not change (see :func:`batch_layout`). Accelerators
    want the whole batch.
    """
    return getattr(problem, "micro_batch", None) if platform == "cpu" else None


#: a micro-batch holds a multiple of this many points: XLA vectorises the loops over a
#: micro-batch in groups of points and computes the points past the last whole group (and tiny
#: batches) with other instructions, which round differently; with whole groups only, a point's
#: bits do not depend on the chunk size (tested)
GROUP = 16
#: a problem whose phases skip done points runs each device's points in at least SPLIT
#: micro-batches where it has SPLIT * MIN_SPLIT points or more: a micro-batch whose points have
#: all diverged (or share another point's run) is then not computed (``configs/tora.yaml``,
#: 1,056 points: computing 1.6 s -> 0.9-1.3 s)
SPLIT = 2
MIN_SPLIT = 128


def _skips(stages: Optional[Stages]) -> bool:
    """Whether the driver may skip done points of some phase of ``stages`` (see :class:`_Layout`)."""
    return stages is not None and any(ph.skips_done and ph.batch_advance for ph in stages.phases)


def batch_layout(problem, chunk: int, n_devices: int) -> tuple[int, int]:
    """Padded batch size and micro-batch size for a chunk of ``chunk`` points.

    Each device gets ``k`` micro-batches of equal size, at most :func:`micro_batch` (one for the
    whole local batch where that is None) rounded up to a multiple of :data:`GROUP`, and at
    least :data:`SPLIT` of them where the problem skips done points and a device has at least
    ``SPLIT * MIN_SPLIT`` points; the padding is less than ``k * GROUP`` points per device.
    """
    per_device = -(-chunk // n_devices)
    micro = micro_batch(problem, local_devices()[0].platform)
    k = 1 if not micro or per_device <= micro else -(-per_device // micro)
    if micro and _skips(getattr(problem, "stages", None)) and per_device >= SPLIT * MIN_SPLIT:
        k = max(k, SPLIT)  # whole micro-batches of diverged points to skip
    size = -(-per_device // k)
    size = -(-size // GROUP) * GROUP
    return n_devices * k * size, size


@functools.lru_cache(maxsize=None)
def compiler_options(platform: str) -> dict:
    """XLA options of the sweep programs. On CPU, YNNPACK reduction fusions are switched off:
    they materialise every reduction's input, while XLA's own reduction fusion computes it on the
    fly (the 0-1 statistic of the affine sweep: 30% less time for the whole sweep). Where this
    jaxlib does not know the option, nothing is set."""
    if platform != "cpu":
        return {}
    options = {"xla_cpu_experimental_ynn_fusion_type": ""}
    try:
        jax.jit(lambda x: x + 1, compiler_options=options).lower(np.float32(1)).compile()
    except Exception:  # noqa: BLE001 - an unknown option: fall back to the defaults
        return {}
    return options


def _batched(
    fn: Callable, n_devices: int, micro: Optional[int], per_point: bool = True, replicated: int = 0
) -> Callable:
    """``fn`` over a batch: each device rolls its points in micro-batches of ``micro`` points one
    after another (``lax.map``; one micro-batch of all its points when ``micro`` is None). ``fn``
    works on one point (``vmap``-ped here) or, with ``per_point=False``, on a batch (a leading
    axis); its last ``replicated`` arguments are the same for the whole batch.

    Step ``j`` of the loop computes the ``j``-th micro-batch of every device as one batch of
    ``devices * micro`` points, the same program as a chunk of one micro-batch: ``vmap`` over
    the devices around the loop made XLA fuse it differently, and other fusions round
    differently (an FMA here, two roundings there), which chaotic and marginal points grew into
    other results for large chunks. With whole groups of points (:func:`batch_layout`) the chunk
    size changes no bit of a result (tested)."""

    def split(x, m):  # (batch, ...) -> (micro-batches, devices * m, ...): step j holds each device's j-th
        x = jax.numpy.moveaxis(x.reshape(n_devices, x.shape[0] // (n_devices * m), m, *x.shape[1:]), 1, 0)
        return x.reshape(x.shape[0], n_devices * m, *x.shape[3:])

    def merge(x, m):  # the inverse of split; explicit sizes: a state may hold empty arrays
        x = jax.numpy.moveaxis(x.reshape(x.shape[0], n_devices, m, *x.shape[2:]), 0, 1)
        return x.reshape(x.shape[0] * x.shape[1] * x.shape[2], *x.shape[3:])

    def batched(*args):
        batch, rest = args[: len(args) - replicated], args[len(args) - replicated :]
        size = jax.tree_util.tree_leaves(batch)[0].shape[0]
        m = micro or size // n_devices  # None: one micro-batch per device
        run = jax.vmap(fn, in_axes=(0,) * len(batch) + (None,) * replicated) if per_point else fn
        if size == n_devices * m:  # one micro-batch: no loop
            return run(*batch, *rest)
        out = jax.lax.map(lambda b: run(*b, *rest), jax.tree_util.tree_map(lambda x: split(x, m), batch))
        return jax.tree_util.tree_map(lambda x: merge(x, m), out)

    return batched


#: JAX's monitoring events whose durations make up the time spent compiling
COMPILE_EVENTS = (
    "/jax/core/compile/jaxpr_trace_duration",
    "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "/jax/core/compile/backend_compile_duration",
)


#: name prefix of the threads of :func:`compile_ahead`
COMPILE_THREADS = "rfpt-compile"


@contextlib.contextmanager
def compile_timer():
    """Sum the seconds JAX spends tracing, lowering and compiling inside the block (also
    programs read from the persistent cache); yields a one-element list holding the sum. The
    threads of :func:`compile_ahead` are not counted: it adds its wall time itself."""
    total = [0.0]

    def listener(event: str, duration: float, **_):
        if event in COMPILE_EVENTS and not threading.current_thread().name.startswith(COMPILE_THREADS):
            total[0] += duration

    jax.monitoring.register_event_duration_secs_listener(listener)
    try:
        yield total
    finally:
        jax.monitoring.unregister_event_duration_listener(listener)


class Programs(NamedTuple):
    """The jitted programs of a problem: the whole point in one (``point``), or its stages
    (:mod:`rfpt_jax.engine.stages`): ``begin``, ``advance(state, params, phase, start, count)`` (every
    phase in one program) and ``finish``."""

    sharding: Any
    point: Any = None  # jitted programs (jax.jit wrappers), None where absent
    begin: Any = None
    advance: Any = None
    finish: Any = None
    stages: Optional[Stages] = None
    micro: Optional[int] = None
    skips: bool = False  # the stages are called per micro-batch, skipping done ones (_Layout)


@functools.lru_cache(maxsize=32)
def compiled_programs(problem, n_devices: int, micro: Optional[int] = None) -> Programs:
    """The batch programs of ``problem`` (``jit`` of :func:`_batched`), inputs and outputs sharded
    over the first local devices: its stages if it has them, else ``problem.point``."""
    devices = np.array(local_devices()[:n_devices])
    mesh = Mesh(devices, ("batch",))
    sharding = NamedSharding(mesh, PartitionSpec("batch"))
    replicated = NamedSharding(mesh, PartitionSpec())
    options = compiler_options(devices[0].platform)

    def program(run, shardings, name: str):
        run.__name__ = name  # the program's name (in profiles and the persistent cache: jit_<name>)
        return jax.jit(run, in_shardings=shardings, out_shardings=sharding, compiler_options=options)

    def batch_program(fn, n_args: int, name: str):
        return program(_batched(fn, n_devices, micro), (sharding,) * n_args, name)

    def advance_program(phases):  # phase, start and count: one value for the whole batch
        batched = all(ph.batch_advance for ph in phases)
        branches = [ph.batch_advance if batched else ph.advance for ph in phases]

        def step(s, p, phase, start, count):
            return jax.lax.switch(phase, branches, s, p, start, count)

        def run(state, params, phase, start, count):
            return _batched(step, n_devices, micro, per_point=not batched, replicated=3)(
                state, params, phase, start, count
            )

        return program(run, (sharding, sharding, replicated, replicated, replicated), "advance")

    stages: Optional[Stages] = getattr(problem, "stages", None)  # resolved once per problem
    if stages is None:
        return Programs(sharding, point=batch_program(problem.point, 1, "point"))
    return Programs(
        sharding,
        begin=batch_program(stages.begin, 1, "begin"),
        advance=advance_program(stages.phases),
        finish=batch_program(stages.finish, 2, "finish"),
        stages=stages,
        micro=micro,
        skips=_skips(stages),
    )


def field_specs(problem, names: Iterable[str], dtype) -> dict[str, FieldSpec]:
    """Shapes and dtypes of ``problem.point``'s outputs, found by abstract evaluation (of
    ``begin`` and ``finish`` only where the problem has stages: the phases keep the state's
    structure, and tracing their loops would take as long again as tracing the programs)."""
    params = {k: jax.ShapeDtypeStruct((), dtype) for k in names if k != INDEX}
    params[INDEX] = jax.ShapeDtypeStruct((), np.int64)
    stages: Optional[Stages] = getattr(problem, "stages", None)
    if stages is None:
        out = jax.eval_shape(problem.point, params)
    else:
        out = jax.eval_shape(stages.finish, jax.eval_shape(stages.begin, params), params)
    dims = {"tail": ("tail_step", "r_dim"), "r_final": ("r_dim",), "lyapunov_spectrum": ("r_dim",)}
    dims.update(getattr(problem, "field_dims", {}))
    return {
        k: FieldSpec(str(v.dtype), tuple(v.shape), dims.get(k, tuple(f"{k}_dim{i}" for i in range(v.ndim)))[: v.ndim])
        for k, v in out.items()
    }


def chunk_layout(size: int, chunk: int) -> tuple[int, int]:
    """Chunk size (no larger than the grid) and chunk count; independent of the device count."""
    chunk = max(1, min(int(chunk), size))
    return chunk, int(math.ceil(size / chunk))


def _chunk_programs(problem, grid: Grid, chunk: int, n_devices: int) -> tuple[int, int, int, Programs]:
    """Chunk size and count, the padded batch (it shards and micro-batches evenly) and the programs."""
    chunk, n_chunks = chunk_layout(grid.size, chunk)
    batch, micro = batch_layout(problem, chunk, n_devices)
    return chunk, n_chunks, batch, compiled_programs(problem, n_devices, micro)


def compile_ahead(problem, grid: Grid, *, chunk: int, dtype, n_devices: int, extra: Iterable[Callable] = ()) -> float:
    """Compile the programs :func:`run_chunks` will run (and the ``extra`` compile tasks) at once,
    one thread per core: XLA compiles a program on one core, and a closed loop's phase program,
    its ``finish`` and its trace program can compile side by side. Returns the wall time."""
    t0 = time.perf_counter()
    chunk, _, batch, programs = _chunk_programs(problem, grid, chunk, n_devices)
    tasks = []
    if programs.point is not None:
        params = jax.device_put(grid.params(0, batch, dtype), programs.sharding)
        tasks.append(lambda: programs.point.lower(params).compile())
    else:
        calls = _Layout.calls_of(programs, batch, n_devices)
        params = jax.device_put(grid.params(0, batch // calls, dtype), programs.sharding)
        state = jax.eval_shape(programs.begin, params)
        i32 = np.int32(0)
        tasks.append(lambda: programs.advance.lower(state, params, i32, i32, i32).compile())
        tasks.append(lambda: programs.finish.lower(state, params).compile())
        tasks.append(lambda: programs.begin.lower(params).compile())
        if calls > 1 and programs.stages is not None:  # what shared runs read (a cached trace)
            structs = {k: jax.ShapeDtypeStruct((), v.dtype) for k, v in params.items()}
            tasks += [functools.partial(ph.duplicates.reads, structs) for ph in programs.stages.phases if ph.duplicates]
    tasks[1:1] = list(extra)  # the largest first
    workers = max(1, min(len(tasks), os.cpu_count() or 1))
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=workers, thread_name_prefix=COMPILE_THREADS)
    try:
        for future in [pool.submit(task) for task in tasks]:
            future.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)  # an interrupt does not wait for the rest
    return time.perf_counter() - t0


#: wall time a segment of a phase aims at (the interrupt and progress granularity)
SEGMENT_SECONDS = 0.25
#: point-steps of a phase's first segment (later segments are sized from the measured rate)
FIRST_SEGMENT = 2**20


def run_chunks(
    problem,
    grid: Grid,
    *,
    chunk: int,
    dtype,
    n_devices: int,
    on_chunk: Callable[[int, int, int, dict], None],
    todo: Optional[Iterable[int]] = None,
    progress: Optional[Callable[[float], None]] = None,
    point_steps: int = 1,
    segment_seconds: float = SEGMENT_SECONDS,
) -> int:
    """Compute every chunk in ``todo`` (default: all) and hand each result to ``on_chunk``.

    ``on_chunk(i, start, stop, results)`` receives NumPy arrays trimmed to the real points.
    A problem with stages (:mod:`rfpt_jax.engine.stages`) runs each phase in segments of about
    ``segment_seconds``, so an interrupt (a Python signal handler) takes effect and
    ``progress(point_steps)`` is called within about that time; otherwise the chunk is one program
    and ``progress`` is called per chunk with its points times ``point_steps``. Results do not
    depend on the segments. The next chunk starts before the last one is written. Returns the
    (possibly adjusted) chunk size.
    """
    chunk, n_chunks, batch, programs = _chunk_programs(problem, grid, chunk, n_devices)
    todo = list(range(n_chunks)) if todo is None else list(todo)
    tick = progress or (lambda n: None)

    def launch(i, tick):
        host = grid.params(i * chunk, batch, dtype)
        if programs.point is not None:
            return programs.point(jax.device_put(host, programs.sharding)), None
        real = min((i + 1) * chunk, grid.size) - i * chunk
        layout = _Layout(batch, _Layout.calls_of(programs, batch, n_devices), programs.sharding)
        params = layout.split(host)
        states = [programs.begin(p) for p in params]
        for index, phase in enumerate(programs.stages.phases):
            if phase.blocks > 0:
                skips = programs.skips and phase.skips_done and layout.calls > 1
                shares = _shared_runs(phase, host) if skips and phase.duplicates is not None else None
                if shares is not None:  # the points that share another's run are done for this phase
                    mask = layout.here(shares != np.arange(batch))
                    states = layout.on_host(states, lambda s: phase.duplicates.skip(s, mask))
                states, params = _segments(
                    programs.advance, index, states, params, phase, real, tick, segment_seconds, layout, skips
                )
                if shares is not None:  # each takes the run of the point it shares
                    source = layout.positions()[layout.here(shares)]
                    states = layout.on_host(states, lambda s: phase.duplicates.copy(s, source))
        return [programs.finish(s, p) for s, p in zip(states, params)], layout

    def deliver(pending):
        i, (out, layout), counted = pending
        start, stop = i * chunk, min((i + 1) * chunk, grid.size)
        if layout is not None:
            out = {k: layout.restore(v) for k, v in layout.join(out).items()}
        results = {k: np.asarray(v)[: stop - start] for k, v in out.items()}
        on_chunk(i, start, stop, results)
        tick((stop - start) * point_steps - counted.total)  # the rest of the chunk's point-steps

    pending = None
    for i in todo:
        counted = _Counter(tick)
        future = (i, launch(i, counted), counted)
        if pending is not None:
            deliver(pending)
        pending = future
    if pending is not None:
        deliver(pending)
    return chunk


class _Counter:
    """A progress callback that also sums what it passed on."""

    def __init__(self, tick):
        self.tick, self.total = tick, 0.0

    def __call__(self, n):
        self.total += n
        self.tick(n)


def _shared_runs(phase, params: dict) -> Optional[np.ndarray]:
    """For each point of a chunk (``params``: its host arrays), the point whose run of ``phase``
    it shares: the first point with the same bits of every parameter the phase reads
    (:class:`rfpt_jax.engine.stages.Duplicates`); None where every point runs its own."""
    names = sorted(phase.duplicates.reads({k: jax.ShapeDtypeStruct((), v.dtype) for k, v in params.items()}))
    size = len(next(iter(params.values())))
    bits = [np.ascontiguousarray(params[k]).view(f"u{params[k].dtype.itemsize}") for k in names]
    key = np.stack(bits, axis=1) if bits else np.zeros((size, 1), np.uint8)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    shares = first[inverse.reshape(-1)].astype(np.int64)
    return None if np.array_equal(shares, np.arange(size)) else shares


class _Layout:
    """Where each point of a chunk sits in the batch (``order[position]``: the point's position
    in the chunk as built) and the program calls that compute its stages: ``calls`` consecutive
    slices of the batch, each one micro-batch per device (one call of the whole batch where the
    problem does not skip done points: its programs loop over the micro-batches themselves).
    A phase that skips done points makes no call whose points are all done, and the driver
    moves done points together (the live points first, in NumPy on the host) where that leaves
    more calls to skip. A point's bits do not depend on its position in the batch (see
    :func:`batch_layout`), so moving points changes no result; ``restore`` puts the results
    back in chunk order."""

    def __init__(self, batch: int, calls: int, sharding):
        self.order, self.calls, self.size, self.sharding = np.arange(batch), calls, batch // calls, sharding

    @staticmethod
    def calls_of(programs: "Programs", batch: int, n_devices: int) -> int:
        """Calls per chunk: one per micro-batch of a device where the problem skips done points."""
        return batch // (n_devices * programs.micro) if programs.skips and programs.micro else 1

    def split(self, tree) -> list:
        """A tree of host arrays in the batch's present order as one device tree per call."""
        n, parts = self.size, [tree]
        if self.calls > 1:
            parts = [jax.tree_util.tree_map(lambda a: a[j * n : (j + 1) * n], tree) for j in range(self.calls)]
        return [jax.device_put(part, self.sharding) for part in parts]

    def join(self, trees: list):
        """The inverse of :meth:`split`, as host arrays."""
        host = jax.device_get(trees)
        return host[0] if len(host) == 1 else jax.tree_util.tree_map(lambda *a: np.concatenate(a), *host)

    def on_host(self, trees: list, fn: Callable) -> list:
        """``fn`` applied to the whole batch's host arrays of the calls' ``trees``."""
        return self.split(fn(self.join(trees)))

    def here(self, by_point: np.ndarray) -> np.ndarray:
        """Values given per point of the chunk as built, in the batch's present order."""
        return by_point[self.order]

    def positions(self) -> np.ndarray:
        """Where each point of the chunk as built sits in the batch now."""
        out = np.empty(len(self.order), np.int32)
        out[self.order] = np.arange(len(self.order))
        return out

    def gather(self, states: list, params: list, done, order: np.ndarray) -> tuple[list, list, list]:
        """Move the points marked ``done`` (a mask of the batch as it was in layout ``order``)
        together where that leaves more calls to skip than now; returns ``(states, params,
        live)``, ``live``: the calls that hold points not done."""
        by_point = np.empty(len(order), bool)
        by_point[order] = done
        done = self.here(by_point)
        skipped = int(np.all(done.reshape(self.calls, self.size), axis=1).sum())
        if self.calls - -(-int(np.count_nonzero(~done)) // self.size) > skipped:
            positions = np.concatenate([np.flatnonzero(~done), np.flatnonzero(done)])
            self.order, done = self.order[positions], done[positions]
            move = functools.partial(jax.tree_util.tree_map, lambda a: a[positions])
            states, params = self.on_host(states, move), self.on_host(params, move)
        return states, params, [j for j, d in enumerate(done.reshape(self.calls, self.size)) if not d.all()]

    def restore(self, values) -> np.ndarray:
        """Values given in the batch's present order, per point of the chunk as built."""
        out = np.empty_like(values := np.asarray(values))
        out[self.order] = values
        return out


def _segments(
    advance: Callable,
    index: int,
    states: list,
    params: list,
    phase,
    points: int,
    tick,
    seconds: float,
    layout: _Layout,
    skips: bool = False,
):
    """Roll the ``phase.blocks`` blocks of phase ``index`` in segments of about ``seconds``, each
    segment one ``advance`` call per call of the ``layout`` (``states``, ``params``: one each);
    one segment is queued behind the one computing, so the devices do not wait for the host,
    and the last one is not waited for. Stops early when every point reports its phase done.
    With ``skips``, calls whose points are all done are not made, and done points are moved
    together at the start and after each segment. Returns ``(states, params)``."""
    remaining, queued, live = phase.blocks, [], list(range(layout.calls))
    per_block = points * phase.unit * phase.weight  # progress point-steps of one block
    size = max(1, min(remaining, FIRST_SEGMENT // max(1, points * phase.unit)))
    at = np.int32(index)
    if skips:  # which points are done already (no cycle: count 0)
        zero = np.int32(0)
        done = np.concatenate([np.asarray(advance(s, p, at, zero, zero)[1]) for s, p in zip(states, params)])
        states, params, live = layout.gather(states, params, done, layout.order)
    last = time.perf_counter()
    while remaining > 0:
        count = min(size, remaining)
        start = np.int32(phase.blocks - remaining)
        dones = []
        for j in live:
            states[j], done = advance(states[j], params[j], at, start, np.int32(count))
            dones.append((j, done))
        remaining -= count
        queued.append((dones, count, layout.order))
        if len(queued) < 2:
            continue
        dones, count, order = queued.pop(0)
        done = np.ones((layout.calls, layout.size), bool)  # calls not made: all done
        for j, d in dones:
            done[j] = np.asarray(d)  # waits for that segment; signals are handled here
        now = time.perf_counter()
        tick(count * per_block)
        rate = count / max(now - last, 1e-6)  # blocks per second
        size = int(min(4 * size, max(1, rate * seconds)))
        last = now
        if done.all():
            tick((remaining + queued[0][1]) * per_block)
            return states, params
        if skips and remaining > 0:
            states, params, live = layout.gather(states, params, done.reshape(-1), order)
    for _, count, _ in queued:  # still computing: counted now, not waited for
        tick(count * per_block)
    return states, params


def sweep_to_arrays(
    problem, grid: Grid, *, chunk: int = 65536, dtype=np.float64, n_devices: Optional[int] = None
) -> dict[str, np.ndarray]:
    """Run a sweep in memory and return grid-shaped arrays (for notebooks and tests)."""
    n_devices = n_devices or len(local_devices())
    specs = field_specs(problem, grid.base, dtype)
    out = {k: np.empty((grid.size, *s.trailing), s.dtype) for k, s in specs.items()}

    def store(i, start, stop, res):
        for k, v in res.items():
            out[k][start:stop] = v

    run_chunks(problem, grid, chunk=chunk, dtype=dtype, n_devices=n_devices, on_chunk=store)
    return {k: v.reshape(grid.shape + specs[k].trailing) for k, v in out.items()}
