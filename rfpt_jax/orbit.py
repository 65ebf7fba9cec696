"""Generic orbit rollout of a map ``x -> step(x)`` with fused diagnostics.

Used for every open-loop iteration (the RFPT maps on a response function) and usable for any
other map (tests use the logistic map). One call is three ``lax.scan`` phases: the transient
(no outputs, no tangent), the tail without recording, and the recorded part of the tail (the
last ``window`` iterates, or the whole tail when ``store_tail``). Over the tail a tangent vector
is propagated with ``jax.jvp`` and renormalised every step: the largest Lyapunov exponent is the
mean of ``log |J v|`` (natural log per iteration). A point whose ``|x|`` exceeds ``bound`` or
becomes non-finite is frozen from then on (masked), so nothing downstream sees NaN. The same pass
accumulates the diagnostics of :mod:`rfpt_jax.diagnostics` (0-1 test statistic, optional
Lyapunov spectrum, convergence rate) with bounded memory.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import jax
import jax.numpy as jnp

from rfpt_jax import diagnostics as dg
from rfpt_jax.diagnostics import DiagState, ZeroOneTest


class Carry(NamedTuple):
    x: jax.Array  # current state, (d,)
    d_prev: jax.Array  # last difference x_n - x_{n-1}, (d,)
    alt: jax.Array  # alternation score (see rfpt_jax.classify)
    frozen: jax.Array  # bool: exceeded the bound or became non-finite
    diverged_at: jax.Array  # step of divergence, -1 if none
    n: jax.Array  # step counter
    v: jax.Array  # unit tangent vector, (d,)
    log_growth: jax.Array  # sum of log |J v| over the tail
    diag: DiagState  # accumulators of rfpt_jax.diagnostics


class Orbit(NamedTuple):
    """Result of :func:`rollout`."""

    final: Carry
    window: jax.Array  # last ``window`` iterates, (window, d)
    recorded: Optional[jax.Array]  # whole tail when store_tail, (tail, d)
    lyapunov: jax.Array  # largest exponent over the tail; NaN if diverged
    period: jax.Array  # smallest p <= max_period with |x_n - x_{n-p}| <= tol*scale; 1 = fixed point; 0 none
    step_error: jax.Array  # max_n |x_n - x_{n-1}|_inf over the window
    zero_one: jax.Array  # 0-1 test statistic K over the tail (NaN if diverged or disabled)
    spectrum: jax.Array  # Lyapunov spectrum, descending, (k,) with k = d if requested else 0
    rate: jax.Array  # fitted contraction factor of |x_{n+1} - x_n| (see rfpt_jax.diagnostics)


class _Opts(NamedTuple):
    bound: float
    tail: int
    tail_start: int  # step count at which the tail begins
    zero_one: Optional[ZeroOneTest]


def _advance(step, c: Carry, tangent: bool, o: _Opts) -> Carry:
    bound, lin = o.bound, None
    if tangent and c.diag.Q.shape[1] > 0:
        x_new, lin = jax.linearize(step, c.x)
        v_new = lin(c.v)
    elif tangent:
        x_new, v_new = jax.jvp(step, (c.x,), (c.v,))
    else:
        x_new, v_new = step(c.x), c.v
    bad = ~jnp.all(jnp.isfinite(x_new)) | (jnp.max(jnp.abs(x_new)) > bound)
    frozen = c.frozen | bad
    diverged_at = jnp.where(bad & ~c.frozen, c.n + 1, c.diverged_at)
    d = x_new - c.x
    floor = jnp.sqrt(jnp.finfo(c.x.dtype).eps) * (1.0 + jnp.max(jnp.abs(c.x)))
    significant = (jnp.max(jnp.abs(d)) > floor) & (jnp.max(jnp.abs(c.d_prev)) > floor) & ~frozen
    alt = jnp.where(significant, 0.5 * c.alt + jnp.sign(jnp.vdot(d, c.d_prev)), c.alt)
    log_growth, v = c.log_growth, c.v
    if tangent:
        norm = jnp.linalg.norm(v_new)
        ok = (norm > 0) & jnp.isfinite(norm) & ~frozen
        tiny = jnp.finfo(c.x.dtype).tiny
        log_growth = jnp.where(ok, log_growth + jnp.log(jnp.maximum(norm, tiny)), log_growth)
        v = jnp.where(ok, v_new / jnp.where(ok, norm, 1.0), v)
    diag = dg.update_rate(c.diag, d, c.d_prev, significant)
    if tangent:
        diag = dg.update_spectrum(diag, lin, ~frozen)
        diag = dg.update_zero_one(diag, o.zero_one, x_new[0], c.n + 1 - o.tail_start, o.tail, ~frozen)
    return Carry(
        x=jnp.where(frozen, c.x, x_new),
        d_prev=jnp.where(frozen, c.d_prev, d),
        alt=alt,
        frozen=frozen,
        diverged_at=diverged_at,
        n=c.n + 1,
        v=v,
        log_growth=log_growth,
        diag=diag,
    )


def _roll(step, c: Carry, length: int, tangent: bool, record: bool, opts: _Opts):
    if length <= 0:
        return c, None

    def body(c, _):
        c = _advance(step, c, tangent, opts)
        return c, (c.x if record else None)

    return jax.lax.scan(body, c, None, length=length)


def initial_carry(x0, spectrum: bool = False, zero_one: Optional[ZeroOneTest] = None) -> Carry:
    dim = x0.shape[0]
    finite = jnp.all(jnp.isfinite(x0))
    return Carry(
        x=x0,
        d_prev=jnp.zeros_like(x0),
        alt=jnp.zeros((), x0.dtype),
        frozen=~finite,
        diverged_at=jnp.where(finite, -1, 0).astype(jnp.int32),
        n=jnp.zeros((), jnp.int32),
        v=jnp.full((dim,), 1.0 / jnp.sqrt(dim), x0.dtype),
        log_growth=jnp.zeros((), x0.dtype),
        diag=dg.init_state(x0, spectrum, zero_one),
    )


def period_errors(window, max_period: int):
    """``err[p-1] = max_n |x_n - x_{n-p}|_inf`` over the last ``len(window) - max_p`` iterates."""
    w = window.shape[0]
    max_p = max(1, min(max_period, w // 2))
    ref = window[max_p:]
    return jnp.stack([jnp.max(jnp.abs(ref - window[max_p - p : w - p])) for p in range(1, max_p + 1)])


def rollout(step: Callable, x0, *, steps: int, tail: int, max_period: int = 64, tol: float = 1e-9,
            bound: float = 1e12, store_tail: bool = False, spectrum: bool = False,
            zero_one: Optional[ZeroOneTest] = ZeroOneTest()) -> Orbit:
    """Iterate ``step`` ``steps`` times from ``x0`` (shape ``(d,)``) and diagnose the tail.

    ``spectrum`` (static) adds the full Lyapunov spectrum (a ``d x d`` tangent frame);
    ``zero_one`` (static, ``None`` to switch off) sets up the 0-1 test.
    """
    window = min(tail, 2 * max_period)
    recorded = tail if store_tail else window
    opts = _Opts(bound, tail, steps - tail, zero_one)
    c = initial_carry(x0, spectrum, zero_one)
    c, _ = _roll(step, c, steps - tail, False, False, opts)
    c, _ = _roll(step, c, tail - recorded, True, False, opts)
    c, xs = _roll(step, c, recorded, True, True, opts)
    win = xs[-window:]
    errs = period_errors(win, max_period)
    hits = errs <= tol * (1.0 + jnp.max(jnp.abs(win)))
    period = jnp.where(jnp.any(hits) & ~c.frozen, jnp.argmax(hits) + 1, 0).astype(jnp.int32)
    lyapunov = jnp.where(c.frozen, jnp.nan, c.log_growth / tail)
    zero_one_k = jnp.where(c.frozen, jnp.nan, dg.zero_one_statistic(c.diag, zero_one, tail))
    spec = jnp.where(c.frozen, jnp.nan, dg.spectrum(c.diag, tail))
    return Orbit(c, win, xs if store_tail else None, lyapunov, period, errs[0], zero_one_k, spec,
                 dg.convergence_rate(c.diag))
