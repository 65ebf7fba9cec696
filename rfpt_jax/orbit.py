"""Generic orbit rollout of a map ``x -> step(x)`` with fused diagnostics.

Used for every open-loop iteration (the RFPT maps on a response function) and usable for any
other map (tests use the logistic map). One call is three ``lax.scan`` phases: the transient
(no outputs, no tangent), the tail without recording, and the recorded part of the tail (the
last ``window`` iterates, or the whole tail when ``store_tail``). Over the tail a tangent vector
is propagated with ``jax.jvp`` and renormalised every step: the largest Lyapunov exponent is the
mean of ``log |J v|`` (natural log per iteration). A point whose ``|x|`` exceeds ``bound`` or
becomes non-finite is frozen from then on (masked), so nothing downstream sees NaN: a NaN or
Inf produced by the map is data (``frozen``, ``diverged_at``), it never raises and, under
``vmap``, never touches other points.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import jax
import jax.numpy as jnp


class Carry(NamedTuple):
    x: jax.Array  # current state, (d,)
    d_prev: jax.Array  # last difference x_n - x_{n-1}, (d,)
    alt: jax.Array  # alternation score (see rfpt_jax.classify)
    frozen: jax.Array  # bool: exceeded the bound or became non-finite
    diverged_at: jax.Array  # step of divergence, -1 if none
    n: jax.Array  # step counter
    v: jax.Array  # unit tangent vector, (d,)
    log_growth: jax.Array  # sum of log |J v| over the tail


class Orbit(NamedTuple):
    """Result of :func:`rollout`."""

    final: Carry
    window: jax.Array  # last ``window`` iterates, (window, d)
    recorded: Optional[jax.Array]  # whole tail when store_tail, (tail, d)
    lyapunov: jax.Array  # largest exponent over the tail; NaN if diverged
    period: jax.Array  # smallest p <= max_period with |x_n - x_{n-p}| <= tol*scale; 1 = fixed point; 0 none
    step_error: jax.Array  # max_n |x_n - x_{n-1}|_inf over the window


def _advance(step, c: Carry, tangent: bool, bound: float) -> Carry:
    if tangent:
        x_new, v_new = jax.jvp(lambda x: step(x, c.n), (c.x,), (c.v,))
    else:
        x_new, v_new = step(c.x, c.n), c.v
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
    return Carry(
        x=jnp.where(frozen, c.x, x_new),
        d_prev=jnp.where(frozen, c.d_prev, d),
        alt=alt,
        frozen=frozen,
        diverged_at=diverged_at,
        n=c.n + 1,
        v=v,
        log_growth=log_growth,
    )


def _roll(step, c: Carry, length: int, tangent: bool, record: bool, bound: float):
    if length <= 0:
        return c, None

    def body(c, _):
        c = _advance(step, c, tangent, bound)
        return c, (c.x if record else None)

    return jax.lax.scan(body, c, None, length=length)


def initial_carry(x0) -> Carry:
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
    )


def period_errors(window, max_period: int):
    """``err[p-1] = max_n |x_n - x_{n-p}|_inf`` over the last ``len(window) - max_p`` iterates."""
    w = window.shape[0]
    max_p = max(1, min(max_period, w // 2))
    ref = window[max_p:]
    return jnp.stack([jnp.max(jnp.abs(ref - window[max_p - p : w - p])) for p in range(1, max_p + 1)])


def rollout(step: Callable, x0, *, steps: int, tail: int, max_period: int = 64, tol: float = 1e-9,
            bound: float = 1e12, store_tail: bool = False, indexed: bool = False) -> Orbit:
    """Iterate ``step`` ``steps`` times from ``x0`` (shape ``(d,)``) and diagnose the tail.

    ``indexed``: call ``step(x, n)`` with the step number ``n`` (int32, 0 for the first step),
    e.g. to draw per-step noise; otherwise ``step(x)``.
    """
    if not indexed:
        step = (lambda f: lambda x, n: f(x))(step)
    window = min(tail, 2 * max_period)
    recorded = tail if store_tail else window
    c = initial_carry(x0)
    c, _ = _roll(step, c, steps - tail, False, False, bound)
    c, _ = _roll(step, c, tail - recorded, True, False, bound)
    c, xs = _roll(step, c, recorded, True, True, bound)
    win = xs[-window:]
    errs = period_errors(win, max_period)
    hits = errs <= tol * (1.0 + jnp.max(jnp.abs(win)))
    period = jnp.where(jnp.any(hits) & ~c.frozen, jnp.argmax(hits) + 1, 0).astype(jnp.int32)
    lyapunov = jnp.where(c.frozen, jnp.nan, c.log_growth / tail)
    return Orbit(c, win, xs if store_tail else None, lyapunov, period, errs[0])
