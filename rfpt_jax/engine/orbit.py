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
runs during the transient besides the step sizes of the convergence rate. The same pass
accumulates the diagnostics of :mod:`rfpt_jax.analysis.diagnostics` (0-1 test statistic, optional
Lyapunov spectrum, convergence rate) with bounded memory. A point whose ``|x|`` exceeds
``bound`` or becomes non-finite is frozen from then on (masked), so nothing downstream sees
NaN: a NaN or Inf produced by the map is data (``frozen``, ``diverged_at``), it never raises and,
under ``vmap``, never touches other points.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import jax
import jax.numpy as jnp

from rfpt_jax.analysis import diagnostics as dg
from rfpt_jax.analysis.diagnostics import (
    RateState,
    SpectrumState,
    ZeroOneState,
    ZeroOneTest,
)
from rfpt_jax.engine.tangent import freeze, renormalise


class Tangent(NamedTuple):
    """Tail-only part of the carry (absent during the transient, so the transient loop carries
    nothing it does not update)."""

    v: jax.Array  # unit tangent vector, (d,)
    log_growth: jax.Array  # sum of log |J v| over the tail
    flips: jax.Array  # tail steps at which the tangent reversed direction (v_{n+1} . v_n < 0)
    spectrum: Optional[SpectrumState]  # tangent frame of the Lyapunov spectrum, if requested
    zero_one: Optional[ZeroOneState]  # 0-1 test accumulators, if requested


class Carry(NamedTuple):
    x: jax.Array  # current state, (d,)
    diverged_at: jax.Array  # step of divergence (exceeded the bound or became non-finite), -1 if none
    n: jax.Array  # step counter
    rate: RateState  # convergence-rate accumulator (whole run)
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
    rate: jax.Array  # fitted contraction factor of |x_{n+1} - x_n| (see rfpt_jax.analysis.diagnostics)


class _Opts(NamedTuple):
    bound: float
    zero_one: Optional[ZeroOneTest]
    rate: bool = True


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


def _advance(step, c: Carry, o: _Opts, phase=None) -> Carry:
    """One step; on the tail (``c.tan`` present) also the tangent and the tail diagnostics
    (``phase``: this tail step's row of the 0-1 test's phase table)."""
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
    floor = jnp.sqrt(jnp.finfo(c.x.dtype).eps) * (1.0 + inf_norm(c.x))
    if t is not None:
        v, log_growth, ok = renormalise(v_new, _norm(v_new), t.v, t.log_growth, ~frozen)
        t = Tangent(
            v=v,
            log_growth=log_growth,
            flips=t.flips + (ok & (_dot(v_new, t.v) < 0)).astype(t.flips.dtype),
            spectrum=None if t.spectrum is None else dg.update_spectrum(t.spectrum, lin, ~frozen),
            zero_one=None if t.zero_one is None else dg.update_zero_one(t.zero_one, phase, x_new[0], ~frozen),
        )
    return Carry(
        x=x_next,
        diverged_at=diverged_at,
        n=c.n + 1,
        rate=dg.update_rate(c.rate, inf_norm(x_new - c.x), floor, ~frozen) if o.rate else c.rate,
        tan=t,
    )


def _roll(step, c: Carry, length: int, record: bool, opts: _Opts, phases=None):
    """``length`` steps; returns the carry and, if ``record``, the iterates ``(length, d)``.
    ``phases``: the 0-1 test's phase table rows of these steps (tail only)."""
    if length <= 0:
        return c, (jnp.zeros((0, c.x.shape[0]), c.x.dtype) if record else None)

    def body(c, phase):
        c = _advance(step, c, opts, phase)
        return c, (c.x if record else None)

    return jax.lax.scan(body, c, phases, length=length)


def _roll_blocks(step, c: Carry, phases, record: bool, opts: _Opts):
    """Blocks of tail steps (``phases``: ``(blocks, block, 2, n_c)``); emits the 0-1 test's
    ``p_c, q_c`` after each block (as scan outputs, written once per block) and, if ``record``,
    the iterates."""
    d = c.x.shape[0]
    if phases.shape[0] == 0:
        return c, c.tan.zero_one.pq[None][:0], (jnp.zeros((0, d), c.x.dtype) if record else None)  # type: ignore[union-attr]

    def body(c, block_phases):
        c, xs = _roll(step, c, block_phases.shape[0], record, opts, block_phases)
        return c, (c.tan.zero_one.pq, xs)

    c, (pq, xs) = jax.lax.scan(body, c, phases)
    return c, pq, (xs.reshape(-1, d) if record else None)


def _tail(step, c: Carry, tail: int, recorded: int, opts: _Opts):
    """Roll the tail, recording its last ``recorded`` iterates; returns (carry, 0-1 samples, iterates).

    With the 0-1 test, steps ``1 .. n_full * stride`` run as blocks of ``stride`` steps (``p_c,
    q_c`` are sampled at each block's end), the remaining steps as a plain scan; each part is
    split where the recorded range begins, so only the last ``recorded`` iterates are written.
    """
    first_recorded = tail - recorded  # 0-based tail step of the first recorded iterate
    if not opts.zero_one:
        c, _ = _roll(step, c, first_recorded, False, opts)
        c, xs = _roll(step, c, recorded, True, opts)
        return c, None, xs
    stride, n_full = dg.zero_one_samples(opts.zero_one, tail)
    phases = dg.zero_one_phases(opts.zero_one, tail, c.x.dtype)
    blocks = phases[: n_full * stride].reshape(n_full, stride, *phases.shape[1:])
    quiet_blocks = min(n_full, first_recorded // stride)
    c, pq_a, _ = _roll_blocks(step, c, blocks[:quiet_blocks], False, opts)
    c, pq_b, xs_b = _roll_blocks(step, c, blocks[quiet_blocks:], True, opts)
    rest = phases[n_full * stride :]
    quiet_rest = max(0, first_recorded - n_full * stride)
    c, _ = _roll(step, c, quiet_rest, False, opts, rest[:quiet_rest])
    c, xs_c = _roll(step, c, rest.shape[0] - quiet_rest, True, opts, rest[quiet_rest:])
    return c, jnp.concatenate([pq_a, pq_b]), jnp.concatenate([xs_b, xs_c])[-recorded:]


def _transient(step, c: Carry, length: int, opts: _Opts, block: int):
    """Roll ``length`` steps without tangent; stop early once the orbit can no longer change.

    After every ``block`` steps (``block`` even) the point is *settled* when it is frozen or sits
    exactly (bitwise) on a floating-point fixed point or 2-cycle of ``step``. Skipping an even
    number of steps then leaves the state bit-identical, so early exit never changes a result.
    Under ``vmap`` the loop runs until every point of the batch is settled, so chunks of
    converged or divergent points stop early while chunks with chaotic points run to the end.
    """
    if block <= 0 or length < block:
        return _roll(step, c, length, False, opts)[0]
    c, _ = _roll(step, c, length % block, False, opts)

    def settled(c):
        x2 = step(step(c.x, c.n), c.n + 1)
        return c.frozen | jnp.all(x2 == c.x)

    def body(state):
        i, c, _ = state
        c, _ = _roll(step, c, block, False, opts)
        return i + 1, c, settled(c)

    def cond(state):
        i, _, done = state
        return (i < length // block) & ~done

    _, c, _ = jax.lax.while_loop(cond, body, (jnp.zeros((), jnp.int32), c, settled(c)))
    return c


def initial_carry(x0) -> Carry:
    finite = jnp.all(jnp.isfinite(x0))
    return Carry(
        x=x0,
        diverged_at=jnp.where(finite, -1, 0).astype(jnp.int32),
        n=jnp.zeros((), jnp.int32),
        rate=dg.init_rate(x0.dtype),
    )


def initial_tangent(x0, spectrum: bool = False, zero_one: Optional[ZeroOneTest] = None) -> Tangent:
    dim = x0.shape[0]
    return Tangent(
        v=jnp.full((dim,), 1.0 / jnp.sqrt(dim), x0.dtype),
        log_growth=jnp.zeros((), x0.dtype),
        flips=jnp.zeros((), jnp.int32),
        spectrum=dg.init_spectrum(x0) if spectrum else None,
        zero_one=dg.init_zero_one(zero_one, x0.dtype) if zero_one else None,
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


def _where_needed(need, compute, operands, otherwise):
    """``compute(*operands)`` where ``need``, else ``otherwise``. Under ``vmap`` a one-pass
    ``while_loop`` runs ``compute`` only when some point of the batch needs it, so batches of
    converged, periodic or divergent points skip it (a plain ``where`` would evaluate it always).
    The operands go through an optimisation barrier together with the loop state, so that XLA
    can neither hoist ``compute`` out of the loop nor has to carry them through it."""

    def body(state):
        flag, _ = state
        ops, flag = jax.lax.optimization_barrier((operands, flag))
        return jnp.zeros_like(flag), compute(*ops)

    return jax.lax.while_loop(lambda s: s[0], body, (need, otherwise))[1]


def rollout(
    step: Callable,
    x0,
    *,
    steps: int,
    tail: int,
    max_period: int = 64,
    tol: float = 1e-9,
    bound: float = 1e12,
    store_tail: bool = False,
    early_exit: int = 64,
    indexed: bool = False,
    spectrum: bool = False,
    zero_one: Optional[ZeroOneTest] = ZeroOneTest(),
    rate: bool = True,
) -> Orbit:
    """Iterate ``step`` ``steps`` times from ``x0`` (shape ``(d,)``) and diagnose the tail.

    ``early_exit``: block length (even) of the settled-orbit check in the transient, 0 = off;
    results are identical either way (see :func:`_transient`). ``indexed``: call
    ``step(x, n)`` with the step number ``n`` (int32, 0 for the first step), e.g. to draw
    per-step noise; otherwise ``step(x)``. ``spectrum`` (static) adds the full Lyapunov
    spectrum (a ``d x d`` tangent frame); ``zero_one`` (static, ``None`` to switch off) sets up
    the 0-1 test; ``rate`` (static) the convergence-rate accumulator (off: ``rate`` is NaN).
    """
    if early_exit % 2:
        raise ValueError(f"early_exit must be even (a block length) or 0, got {early_exit}")
    if not indexed:
        step = (lambda f: lambda x, n: f(x))(step)
    window = min(tail, max_period + 8)
    recorded = tail if store_tail else window
    opts = _Opts(bound, zero_one, rate)
    c = _transient(step, initial_carry(x0), steps - tail, opts, early_exit)
    c = c._replace(tan=initial_tangent(x0, spectrum, zero_one))
    c, samples, xs = _tail(step, c, tail, recorded, opts)
    win = xs[-window:]
    period, step_error = detect_period(win, max_period, tol)
    period = jnp.where(c.frozen, 0, period)
    lyapunov = jnp.where(c.frozen, jnp.nan, c.tan.log_growth / tail)
    alternating = 2 * c.tan.flips > tail
    nan = jnp.full((), jnp.nan, x0.dtype)
    zero_one_k = (
        nan
        if zero_one is None
        else _where_needed(
            ~c.frozen & (period == 0),
            lambda state, samples: dg.zero_one_statistic(state, samples, zero_one, tail, x0.dtype),
            (c.tan.zero_one, samples),
            jnp.where(c.frozen, jnp.nan, 0.0).astype(x0.dtype),
        )
    )  # a cycle is regular: K = 0
    spec = jnp.where(c.frozen, jnp.nan, dg.spectrum(c.tan.spectrum, tail, x0.dtype))
    return Orbit(
        c,
        win,
        xs if store_tail else None,
        lyapunov,
        period,
        step_error,
        alternating,
        zero_one_k,
        spec,
        dg.convergence_rate(c.rate) if rate else nan,
    )
