"""Generic orbit rollout of a map ``x -> step(x)`` with fused diagnostics.

Used for every open-loop iteration (the RFPT maps on a response function) and usable for any
other map (tests use the logistic map). One call is three ``lax.scan`` phases: the transient
(no outputs, no tangent), the tail without recording, and the recorded part of the tail (the
last ``window`` iterates, or the whole tail when ``store_tail``). Over the tail a tangent vector
is propagated with ``jax.jvp`` and renormalised every step: the largest Lyapunov exponent is the
mean of ``log |J v|`` (natural log per iteration), and the fraction of steps at which the
tangent reverses direction (``v_{n+1} . v_n < 0``) tells whether the motion alternates: at a
stable fixed point this is the sign of the dominant eigenvalue of the Jacobian (``G'(r*) < 0`` in
1-D), i.e. whether the final approach oscillates. Nothing but the map and the divergence check
runs during the transient. The tail also computes the optional Lyapunov spectrum and records
the observable of the 0-1 test; the 0-1 statistic (bounded aperiodic orbits) and the convergence
rate (converged orbits, by replaying their run) of :mod:`rfpt_jax.analysis.diagnostics` run
afterwards in compacted passes over only the points that need them (:func:`_where_needed`),
with bounded memory. A point whose ``|x|`` exceeds
``bound`` or becomes non-finite is frozen from then on (masked), so nothing downstream sees
NaN: a NaN or Inf produced by the map is data (``frozen``, ``diverged_at``), it never raises and,
under ``vmap``, never touches other points.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, NamedTuple, Optional

from rfpt_jax.analysis import diagnostics as dg
from rfpt_jax.analysis.diagnostics import RateState, SpectrumState, ZeroOneTest
from rfpt_jax.engine.stages import repeat
from rfpt_jax.engine.tangent import freeze, renormalise
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


class Tangent(NamedTuple):
    """Tail-only part of the carry (absent during the transient, so the transient loop carries
    nothing it does not update)."""

    v: jax.Array  # unit tangent vector, (d,)
    log_growth: jax.Array  # sum of log |J v| over the tail
    flips: jax.Array  # tail steps at which the tangent reversed direction (v_{n+1} . v_n < 0)
    spectrum: Optional[SpectrumState]  # tangent frame of the Lyapunov spectrum, if requested


class Carry(NamedTuple):
    x: jax.Array  # current state, (d,)
    diverged_at: jax.Array  # step of divergence (exceeded the bound or became non-finite), -1 if none
    n: jax.Array  # step counter
    rate: Optional[RateState] = None  # convergence-rate accumulator (the replay of converged points only)
    tan: Optional[Tangent] = None  # tail accumulators (None during the transient)

    @property
    def frozen(self):
        """The point diverged and is frozen (one array less to carry than a separate flag)."""
        return self.diverged_at >= 0


class Orbit(NamedTuple):
    """Result of :func:`rollout`."""

    final: Carry
    window: jax.Array  # last ``window`` iterates, (window, d)
    recorded: Optional[jax.Array]  # whole tail when store_tail, (tail, d)
    lyapunov: jax.Array  # largest exponent over the tail; NaN if diverged
    period: jax.Array  # smallest p <= max_period with |x_n - x_{n-p}| <= tol*scale; 1 = fixed point; 0 none
    step_error: jax.Array  # max_n |x_n - x_{n-1}|_inf over the window
    alternating: jax.Array  # bool: the tangent reversed direction on more than half of the tail steps
    zero_one: jax.Array  # 0-1 test statistic K over the tail (NaN if diverged or disabled)
    spectrum: jax.Array  # Lyapunov spectrum, descending, (k,) with k = d if requested else 0
    rate: (
        jax.Array
    )  # fitted contraction factor of |x_{n+1} - x_n| if period == 1, else NaN (rfpt_jax.analysis.diagnostics)


class _Opts(NamedTuple):
    bound: float
    zero_one: Optional[ZeroOneTest]


# Reductions over a length-1 axis break XLA's loop fusion on CPU (2x slower scan bodies for
# scalar r), so the 1-D case uses elementwise forms.
def inf_norm(a):
    """``max |a|`` over the last axis."""
    return jnp.abs(a[..., 0]) if a.shape[-1] == 1 else jnp.max(jnp.abs(a), axis=-1)


def _all_finite(a):
    return jnp.isfinite(a[0]) if a.shape[-1] == 1 else jnp.all(jnp.isfinite(a))


def _norm(a):
    return jnp.abs(a[0]) if a.shape[-1] == 1 else jnp.linalg.norm(a)


def _dot(a, b):
    return a[0] * b[0] if a.shape[-1] == 1 else jnp.vdot(a, b)


def _advance(step, c: Carry, o: _Opts) -> Carry:
    """One step; on the tail (``c.tan`` present) also the tangent and its diagnostics."""
    t, lin = c.tan, None
    if t is not None and t.spectrum is not None:  # Lyapunov spectrum: the whole linearisation
        x_new, lin = jax.linearize(lambda x: step(x, c.n), c.x)
        v_new = lin(t.v)
    elif t is not None:
        x_new, v_new = jax.jvp(lambda x: step(x, c.n), (c.x,), (t.v,))
    else:
        x_new = step(c.x, c.n)
    bad = ~_all_finite(x_new) | (inf_norm(x_new) > o.bound)
    frozen, diverged_at, x_next = freeze(c.frozen, bad, c.n + 1, c.diverged_at, c.x, x_new)
    if t is not None:
        v, log_growth, ok = renormalise(v_new, _norm(v_new), t.v, t.log_growth, ~frozen)
        t = Tangent(
            v=v,
            log_growth=log_growth,
            flips=t.flips + (ok & (_dot(v_new, t.v) < 0)).astype(t.flips.dtype),
            spectrum=None if t.spectrum is None else dg.update_spectrum(t.spectrum, lin, ~frozen),
        )
    return Carry(
        x=x_next,
        diverged_at=diverged_at,
        n=c.n + 1,
        rate=None if c.rate is None else dg.update_rate(c.rate, inf_norm(x_new - c.x), _rate_floor(c.x), ~frozen),
        tan=t,
    )


def _rate_floor(x):
    """Rounding floor of the step sizes of the convergence rate: ``sqrt(eps) (1 + |x|)``."""
    return jnp.sqrt(jnp.finfo(x.dtype).eps) * (1.0 + inf_norm(x))


def _roll(step, c: Carry, length: int, opts: _Opts, emit: Optional[Callable[[jax.Array], jax.Array]] = None):
    """``length`` steps; returns the carry and, if ``emit``, ``emit(x)`` of each new iterate
    (stacked along a new first axis)."""
    if length <= 0:
        return c, (None if emit is None else jnp.zeros((0, *jax.eval_shape(emit, c.x).shape), c.x.dtype))

    def body(c, _):
        c = _advance(step, c, opts)
        return c, (None if emit is None else emit(c.x))

    return jax.lax.scan(body, c, None, length=length)


def _tail(step, c: Carry, tail: int, recorded: int, opts: _Opts):
    """Roll the tail; returns (carry, the observable ``x[0]`` of every tail step if the 0-1 test
    is on (else None), the last ``recorded`` iterates ``(recorded, d)``)."""
    quiet = tail - recorded  # tail steps before the first recorded iterate
    c, head = _roll(step, c, quiet, opts, (lambda x: x[0]) if opts.zero_one else None)
    c, xs = _roll(step, c, recorded, opts, lambda x: x)
    return c, (jnp.concatenate([head, xs[:, 0]]) if opts.zero_one else None), xs


#: steps per segment block of a transient without early exit
PLAIN_BLOCK = 64


class Transient(NamedTuple):
    """How :func:`transient` splits ``length`` steps: ``head`` plain steps, then ``blocks``
    blocks of ``block`` steps, each preceded by the settled check if ``check``."""

    head: int
    block: int
    blocks: int
    check: bool


def transient_layout(length: int, early_exit: int) -> Transient:
    """Blocks of ``early_exit`` steps with the settled check, or (``early_exit`` 0, or fewer
    steps than one block) blocks of :data:`PLAIN_BLOCK` steps without it."""
    check = early_exit > 0 and length >= early_exit
    block = early_exit if check else PLAIN_BLOCK
    return Transient(length % block, block, length // block, check)


def settled(step, c: Carry):
    """The point is frozen or sits exactly (bitwise) on a floating-point fixed point or 2-cycle of
    ``step`` (then an even number of further steps leaves the state bit-identical)."""
    x2 = step(step(c.x, c.n), c.n + 1)
    return c.frozen | jnp.all(x2 == c.x)


def transient_blocks(step, c: Carry, count, layout: Transient, opts: _Opts):
    """Up to ``count`` (traced) blocks of the transient; returns ``(carry, settled)``. With the
    check, a point stops at the first block boundary at which it is :func:`settled`: skipping
    an even number of steps leaves the state bit-identical, so early exit never changes a
    result. Under ``vmap`` the loop runs until every point of the batch is settled, so chunks of
    converged or divergent points stop early while chunks with chaotic points run to the end."""
    return repeat(
        lambda _, c: _roll(step, c, layout.block, opts)[0],
        c,
        count,
        settled=(lambda c: settled(step, c)) if layout.check else None,
    )


def _transient(step, c: Carry, length: int, opts: _Opts, block: int):
    """Roll ``length`` steps without tangent, in blocks of ``block`` (even) steps with early exit
    (:func:`transient_blocks`; ``block`` 0: none)."""
    layout = transient_layout(length, block)
    c, _ = _roll(step, c, layout.head, opts)
    return transient_blocks(step, c, layout.blocks, layout, opts)[0]


def initial_carry(x0, rate: bool = False) -> Carry:
    finite = jnp.all(jnp.isfinite(x0))
    return Carry(
        x=x0,
        diverged_at=jnp.where(finite, -1, 0).astype(jnp.int32),
        n=jnp.zeros((), jnp.int32),
        rate=dg.init_rate(x0.dtype) if rate else None,
    )


def initial_tangent(x0, spectrum: bool = False) -> Tangent:
    dim = x0.shape[0]
    return Tangent(
        v=jnp.full((dim,), 1.0 / jnp.sqrt(dim), x0.dtype),
        log_growth=jnp.zeros((), x0.dtype),
        flips=jnp.zeros((), jnp.int32),
        spectrum=dg.init_spectrum(x0) if spectrum else None,
    )


def detect_period(window, max_period: int, tol: float, samples: int = 8):
    """Smallest period ``p <= max_period`` of the recorded window (0 if none) and the step error.

    ``p`` is a period when ``|x_{N-q} - x_{N-q-p}|_inf <= tol * (1 + max |x|)`` for the last
    ``samples`` iterates ``q = 0 .. samples-1`` (so a period-1 hit means the last ``samples``
    steps did not move). Eight consecutive matches at ``tol = 1e-9`` do not happen by chance on a
    chaotic orbit. Static slices only (no per-point gathers), ``O(samples * max_period)`` per
    point. The step error is ``max_n |x_n - x_{n-1}|_inf`` over the window.
    """
    w = window.shape[0]
    max_p = max(1, min(max_period, w - samples))
    samples = min(samples, w - max_p)
    limit = tol * (1.0 + jnp.max(jnp.abs(window)))
    err = jnp.zeros((max_p,), window.dtype)
    for q in range(samples):
        last = w - 1 - q
        lagged = window[last - max_p : last][::-1]  # x_{N-q-1}, ..., x_{N-q-max_p}
        err = jnp.maximum(err, inf_norm(lagged - window[last]))
    hits = err <= limit
    period = jnp.where(jnp.any(hits), jnp.argmax(hits) + 1, 0).astype(jnp.int32)
    step_error = jnp.max(inf_norm(jnp.diff(window, axis=0)))
    return period, step_error


#: points per group of the compacted second pass (:func:`_where_needed`)
COMPACT_GROUP = 128


def _where_needed(need, compute: Callable, operands: tuple, otherwise, order=None, group: int = COMPACT_GROUP):
    """Per point ``compute(*operands)`` where ``need``, else ``otherwise``.

    Under ``vmap`` this is a compacted second pass: the indices of the points that need it are
    packed to the front (sorted by ``order`` if given, so that points of similar cost share a
    group) and ``compute`` runs (vmapped) on groups of ``group`` of them, gathered from the
    batch and scattered back, so its cost scales with the number of points that need it (a
    plain ``where`` would evaluate it for every point), and the working set of a group stays in
    cache. ``compute`` is elementwise over points, so a point's result does not depend on the
    other points of its group (the padding of the last group repeats a needed point and is
    dropped)."""
    order = jnp.zeros((), jnp.float32) if order is None else order

    @jax.custom_batching.custom_vmap
    def single(need, operands, otherwise, order):
        return jax.lax.cond(need, lambda: compute(*operands), lambda: otherwise)

    @single.def_vmap
    def batched(size, in_batched, need, operands, otherwise, order):
        def full(a, is_batched):
            return a if is_batched else jnp.broadcast_to(a, (size, *jnp.shape(a)))

        need, operands, otherwise, order = jax.tree_util.tree_map(
            full, (need, operands, otherwise, order), tuple(in_batched)
        )
        width = min(group, size)
        count = jnp.sum(need.astype(jnp.int32))
        if in_batched[3]:  # needed points by increasing ``order``, then the others
            packed = jnp.argsort(jnp.where(need, order, jnp.inf), stable=True).astype(jnp.int32)
        else:  # needed points in batch order
            slot = jnp.where(need, jnp.cumsum(need.astype(jnp.int32)) - 1, size)
            packed = jnp.zeros(size, jnp.int32).at[slot].set(jnp.arange(size, dtype=jnp.int32), mode="drop")
        queue = jnp.concatenate([packed, jnp.zeros(width, jnp.int32)])  # room for the last group's slice

        def body(state):
            i, out = state
            members = jax.lax.dynamic_slice_in_dim(queue, i * width, width)
            valid = i * width + jnp.arange(width) < count
            members = jnp.where(valid, members, queue[0])
            result = jax.vmap(compute)(*jax.tree_util.tree_map(lambda a: a[members], operands))
            dest = jnp.where(valid, members, size)
            return i + 1, jax.tree_util.tree_map(lambda o, r: o.at[dest].set(r, mode="drop"), out, result)

        groups = (count + width - 1) // width
        _, out = jax.lax.while_loop(lambda s: s[0] < groups, body, (jnp.zeros((), jnp.int32), otherwise))
        return out, jax.tree_util.tree_map(lambda _: True, out)

    return single(need, operands, otherwise, order)


class OrbitConfig(NamedTuple):
    """Static options of a rollout (see :func:`rollout`)."""

    steps: int
    tail: int
    max_period: int = 64
    tol: float = 1e-9
    bound: float = 1e12
    store_tail: bool = False
    early_exit: int = 64
    spectrum: bool = False
    zero_one: Optional[ZeroOneTest] = ZeroOneTest()
    rate: bool = True

    @property
    def opts(self) -> _Opts:
        return _Opts(self.bound, self.zero_one)

    @property
    def transient(self) -> Transient:
        """How the ``steps - tail`` transient steps split into blocks (:func:`transient_layout`)."""
        return transient_layout(self.steps - self.tail, self.early_exit)


def begin(step, x0, cfg: OrbitConfig) -> Carry:
    """The carry after the transient's first ``head`` steps (the stages' ``begin``)."""
    if cfg.early_exit % 2:
        raise ValueError(f"early_exit must be even (a block length) or 0, got {cfg.early_exit}")
    return _roll(step, initial_carry(x0), cfg.transient.head, cfg.opts)[0]


def advance(step, c: Carry, start, count, cfg: OrbitConfig):
    """Up to ``count`` blocks of the transient from its block ``start`` (the stages' phase);
    ``(carry, settled)``. Without early exit every point is at the same step, so the step index
    is derived from ``start`` (one value for a whole batch, not a per-point array to update)."""
    layout = cfg.transient
    if not layout.check:
        c = c._replace(n=(layout.head + start * layout.block).astype(jnp.int32))
    return transient_blocks(step, c, count, layout, cfg.opts)


def finish(step, c: Carry, x0, cfg: OrbitConfig) -> Orbit:
    """The tail with its tangent, and the diagnostics (the stages' ``finish``)."""
    tail, opts = cfg.tail, cfg.opts
    window = min(tail, cfg.max_period + 8)
    recorded = tail if cfg.store_tail else window
    if not cfg.transient.check:  # every point is at the end of the transient (see advance)
        c = c._replace(n=jnp.asarray(cfg.steps - tail, jnp.int32))
    c = c._replace(tan=initial_tangent(x0, cfg.spectrum))
    c, series, xs = _tail(step, c, tail, recorded, opts)
    tan = c.tan
    assert tan is not None
    win = xs[-window:]
    period, step_error = detect_period(win, cfg.max_period, cfg.tol)
    period = jnp.where(c.frozen, 0, period)
    lyapunov = jnp.where(c.frozen, jnp.nan, tan.log_growth / tail)
    alternating = 2 * tan.flips > tail
    nan = jnp.full((), jnp.nan, x0.dtype)
    zero_one = cfg.zero_one
    zero_one_k = (
        nan
        if zero_one is None
        else _where_needed(
            ~c.frozen & (period == 0),
            lambda series: dg.zero_one_from_series(series, zero_one, x0.dtype),
            (series,),
            jnp.where(c.frozen, jnp.nan, 0.0).astype(x0.dtype),
        )
    )  # a cycle is regular: K = 0
    spec = jnp.where(c.frozen, jnp.nan, dg.spectrum(tan.spectrum, tail, x0.dtype))
    block = cfg.early_exit or REPLAY_BLOCK
    return Orbit(
        c,
        win,
        xs if cfg.store_tail else None,
        lyapunov,
        period,
        step_error,
        alternating,
        zero_one_k,
        spec,
        _replayed_rate(step, x0, cfg.steps, cfg.bound, block, c.frozen, period, lyapunov, win) if cfg.rate else nan,
    )


def rollout(step: Callable, x0, *, indexed: bool = False, **options) -> Orbit:
    """Iterate ``step`` ``steps`` times from ``x0`` (shape ``(d,)``) and diagnose the tail:
    :func:`begin`, all blocks of :func:`advance`, :func:`finish`.

    ``options``: the fields of :class:`OrbitConfig`. ``early_exit``: block length (even) of the
    settled-orbit check in the transient, 0 = off; results are identical either way (see
    :func:`transient_blocks`). ``indexed``: call ``step(x, n)`` with the step number ``n``
    (int32, 0 for the first step), e.g. to draw per-step noise; otherwise ``step(x)``.
    ``spectrum`` (static) adds the full Lyapunov spectrum (a ``d x d`` tangent frame);
    ``zero_one`` (static, ``None`` to switch off) sets up the 0-1 test; ``rate`` (static) the
    convergence-rate accumulator (off: ``rate`` is NaN).
    """
    cfg = OrbitConfig(**options)
    if not indexed:
        step = (lambda f: lambda x, n: f(x))(step)
    c = begin(step, x0, cfg)
    c, _ = advance(step, c, jnp.zeros((), jnp.int32), cfg.transient.blocks, cfg)
    return finish(step, c, x0, cfg)


#: block length of the settled-orbit check of the convergence-rate replay when ``early_exit`` is off
REPLAY_BLOCK = 64


def _replayed_rate(step, x0, steps: int, bound: float, block: int, frozen, period, lyapunov, window):
    """Convergence rate of the converged points (``period == 1``), NaN elsewhere: their whole run
    replayed from ``x0`` without tangent but with the rate accumulator, in a compacted pass
    (:func:`_where_needed`) that stops once its points sit on a floating-point fixed point or
    2-cycle (:func:`_transient`; exact). Points are grouped by how soon they settle: by exponent
    (``log |G'(r*)|``), those that had not settled bitwise by the end of the run last. The step's
    closed-over values (the point's parameters) become explicit operands of that pass."""
    settled = jnp.all(window[-1] == window[-3]) if window.shape[0] >= 3 else jnp.zeros((), bool)
    soon = jnp.where(settled, lyapunov, jnp.finfo(lyapunov.dtype).max)
    # every closed-over value (floats, integers, random keys) becomes an operand of the pass
    traced = jax.make_jaxpr(step)(x0, jnp.zeros((), jnp.int32))

    def replay(x0, *consts):
        orbit_step = lambda x, n: jax.core.eval_jaxpr(traced.jaxpr, consts, x, n)[0]  # noqa: E731
        c = _transient(orbit_step, initial_carry(x0, rate=True), steps, _Opts(bound, None), block)
        return dg.convergence_rate(c.rate)

    nan = jnp.full((), jnp.nan, x0.dtype)
    return _where_needed(~frozen & (period == 1), replay, (x0, *traced.consts), nan, order=soon)
