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
accumulates the diagnostics of :mod:`rfpt_jax.diagnostics` (0-1 test statistic, optional
Lyapunov spectrum, convergence rate) with bounded memory. A point whose ``|x|`` exceeds
``bound`` or becomes non-finite is frozen from then on (masked), so nothing downstream sees
NaN: a NaN or Inf produced by the map is data (``frozen``, ``diverged_at``), it never raises and,
under ``vmap``, never touches other points.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import jax
import jax.numpy as jnp

from rfpt_jax import diagnostics as dg
from rfpt_jax.diagnostics import DiagState, ZeroOneTest


class Carry(NamedTuple):
    x: jax.Array  # current state, (d,)
    frozen: jax.Array  # bool: exceeded the bound or became non-finite
    diverged_at: jax.Array  # step of divergence, -1 if none
    n: jax.Array  # step counter
    v: jax.Array  # unit tangent vector, (d,)
    log_growth: jax.Array  # sum of log |J v| over the tail
    flips: jax.Array  # tail steps at which the tangent reversed direction (v_{n+1} . v_n < 0)
    diag: DiagState  # accumulators of rfpt_jax.diagnostics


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
    rate: jax.Array  # fitted contraction factor of |x_{n+1} - x_n| (see rfpt_jax.diagnostics)


class _Opts(NamedTuple):
    bound: float
    tail: int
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


def _advance(step, c: Carry, tangent: bool, o: _Opts, j=None) -> Carry:
    """One step; ``j`` is the 1-based tail step (an unbatched counter from the tail scans)."""
    bound, lin = o.bound, None
    if tangent and c.diag.Q.shape[1] > 0:  # Lyapunov spectrum: the whole linearisation
        x_new, lin = jax.linearize(lambda x: step(x, c.n), c.x)
        v_new = lin(c.v)
    elif tangent:
        x_new, v_new = jax.jvp(lambda x: step(x, c.n), (c.x,), (c.v,))
    else:
        x_new, v_new = step(c.x, c.n), c.v
    bad = ~_all_finite(x_new) | (inf_norm(x_new) > bound)
    frozen = c.frozen | bad
    log_growth, v, flips = c.log_growth, c.v, c.flips
    if tangent:
        norm = _norm(v_new)
        ok = (norm > 0) & jnp.isfinite(norm) & ~frozen
        tiny = jnp.finfo(c.x.dtype).tiny
        log_growth = jnp.where(ok, log_growth + jnp.log(jnp.maximum(norm, tiny)), log_growth)
        flips = flips + (ok & (_dot(v_new, c.v) < 0)).astype(flips.dtype)
        v = jnp.where(ok, v_new / jnp.where(ok, norm, 1.0), v)
    floor = jnp.sqrt(jnp.finfo(c.x.dtype).eps) * (1.0 + inf_norm(c.x))
    diag = dg.update_rate(c.diag, inf_norm(x_new - c.x), floor, ~frozen)
    if tangent:
        diag = dg.update_spectrum(diag, lin, ~frozen)
        diag = dg.update_zero_one(diag, o.zero_one, x_new[0], j, o.tail, ~frozen)
    return Carry(
        x=jnp.where(frozen, c.x, x_new),
        frozen=frozen,
        diverged_at=jnp.where(bad & ~c.frozen, c.n + 1, c.diverged_at),
        n=c.n + 1,
        v=v,
        log_growth=log_growth,
        flips=flips,
        diag=diag,
    )


def _roll(step, c: Carry, length: int, tangent: bool, record: bool, opts: _Opts, offset: int = 0):
    """``length`` steps; on the tail (``tangent``) step ``i`` is tail step ``offset + i + 1``."""
    if length <= 0:
        return c, None

    def body(c, j):
        c = _advance(step, c, tangent, opts, j)
        return c, (c.x if record else None)

    # The tail index comes from the scan's xs, not from c.n: it is unbatched under vmap (so the
    # 0-1 test's sample buffer is written in place) and unaffected by an early-exited transient.
    return jax.lax.scan(body, c, jnp.arange(offset + 1, offset + length + 1, dtype=jnp.int32))


def _transient(step, c: Carry, length: int, opts: _Opts, block: int):
    """Roll ``length`` steps without tangent; stop early once the orbit can no longer change.

    After every ``block`` steps (``block`` even) the point is *settled* when it is frozen or sits
    exactly (bitwise) on a floating-point fixed point or 2-cycle of ``step``. Skipping an even
    number of steps then leaves the state bit-identical, so early exit never changes a result.
    Under ``vmap`` the loop runs until every point of the batch is settled, so chunks of
    converged or divergent points stop early while chunks with chaotic points run to the end.
    """
    if block <= 0 or length < block:
        return _roll(step, c, length, False, False, opts)[0]
    c, _ = _roll(step, c, length % block, False, False, opts)

    def settled(c):
        x2 = step(step(c.x, c.n), c.n + 1)
        return c.frozen | jnp.all(x2 == c.x)

    def body(state):
        i, c, _ = state
        c, _ = _roll(step, c, block, False, False, opts)
        return i + 1, c, settled(c)

    def cond(state):
        i, _, done = state
        return (i < length // block) & ~done

    _, c, _ = jax.lax.while_loop(cond, body, (jnp.zeros((), jnp.int32), c, settled(c)))
    return c


def initial_carry(x0, spectrum: bool = False, zero_one: Optional[ZeroOneTest] = None) -> Carry:
    dim = x0.shape[0]
    finite = jnp.all(jnp.isfinite(x0))
    return Carry(
        x=x0,
        frozen=~finite,
        diverged_at=jnp.where(finite, -1, 0).astype(jnp.int32),
        n=jnp.zeros((), jnp.int32),
        v=jnp.full((dim,), 1.0 / jnp.sqrt(dim), x0.dtype),
        log_growth=jnp.zeros((), x0.dtype),
        flips=jnp.zeros((), jnp.int32),
        diag=dg.init_state(x0, spectrum, zero_one),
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


def rollout(step: Callable, x0, *, steps: int, tail: int, max_period: int = 64, tol: float = 1e-9,
            bound: float = 1e12, store_tail: bool = False, early_exit: int = 64,
            indexed: bool = False, spectrum: bool = False,
            zero_one: Optional[ZeroOneTest] = ZeroOneTest()) -> Orbit:
    """Iterate ``step`` ``steps`` times from ``x0`` (shape ``(d,)``) and diagnose the tail.

    ``early_exit``: block length (even) of the settled-orbit check in the transient, 0 = off;
    results are identical either way (see :func:`_transient`). ``indexed``: call
    ``step(x, n)`` with the step number ``n`` (int32, 0 for the first step), e.g. to draw
    per-step noise; otherwise ``step(x)``. ``spectrum`` (static) adds the full Lyapunov
    spectrum (a ``d x d`` tangent frame); ``zero_one`` (static, ``None`` to switch off) sets up
    the 0-1 test.
    """
    if early_exit % 2:
        raise ValueError(f"early_exit must be even (a block length) or 0, got {early_exit}")
    if not indexed:
        step = (lambda f: lambda x, n: f(x))(step)
    window = min(tail, max_period + 8)
    recorded = tail if store_tail else window
    opts = _Opts(bound, tail, zero_one)
    c = initial_carry(x0, spectrum, zero_one)
    c = _transient(step, c, steps - tail, opts, early_exit)
    c, _ = _roll(step, c, tail - recorded, True, False, opts)
    c, xs = _roll(step, c, recorded, True, True, opts, offset=tail - recorded)
    win = xs[-window:]
    period, step_error = detect_period(win, max_period, tol)
    period = jnp.where(c.frozen, 0, period)
    lyapunov = jnp.where(c.frozen, jnp.nan, c.log_growth / tail)
    alternating = 2 * c.flips > tail
    zero_one_k = jnp.where(c.frozen, jnp.nan, dg.zero_one_statistic(c.diag, zero_one, tail))
    spec = jnp.where(c.frozen, jnp.nan, dg.spectrum(c.diag, tail))
    return Orbit(c, win, xs if store_tail else None, lyapunov, period, step_error, alternating,
                 zero_one_k, spec, dg.convergence_rate(c.diag))
