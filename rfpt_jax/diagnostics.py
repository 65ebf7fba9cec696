"""Extra orbit diagnostics accumulated inside the fused rollout of :mod:`rfpt_jax.orbit`.

All three are running accumulations carried through ``lax.scan``; none records a trajectory, so
memory per point is bounded and independent of ``steps`` and ``tail``.

* **0-1 test for chaos** (Gottwald & Melbourne, Proc. R. Soc. A 460 (2004) 603; correlation
  method of SIAM J. Appl. Dyn. Syst. 8 (2009) 129). For the observable ``phi_j`` (first component
  of ``x``) over the tail ``j = 1..tail`` and a few fixed frequencies ``c``, the translation
  variables ``p_c(n) = sum_j phi_j cos(j c)``, ``q_c(n) = sum_j phi_j sin(j c)`` are accumulated
  every step (the rotation ``e^{i j c}`` by a recurrence, no trig in the loop). ``(p_c, q_c)`` is
  *sampled* every ``s = tail // samples`` steps into a fixed buffer of ``samples`` entries. At the
  end the mean of ``phi`` (also accumulated) is removed exactly, ``p_c - E(phi) sum_j cos(j c)``,
  which makes the oscillatory correction ``V_osc`` of the 2009 paper vanish; the mean-square
  displacement ``M_c(m) = <|P(k+m) - P(k)|^2>_k`` is formed for lags ``m = 1 .. samples // 4`` (in
  samples, i.e. ``m s`` steps) and ``K_c = corr(m, M_c(m))``. ``K`` is the median over ``c``: near 1
  for chaotic (diffusive ``p, q``), near 0 for regular motion (bounded ``p, q``). Where every
  ``M_c`` stays below ``n_cut s (sqrt(eps)(1 + |E phi|))^2`` (a fixed point, whose ``p, q`` only
  random-walk by rounding) ``K = 0``. Memory: ``2 * len(c) * samples`` floats per point (640 by
  default).
* **Lyapunov spectrum** (Benettin et al. 1980; ChaosTools ``lyapunovspectrum``): ``d`` tangent
  vectors ``J Q`` (one ``jax.linearize`` per step, applied to the columns) re-orthonormalised by
  QR every step; the exponents are the means of ``log |diag R|``. A static option, costing a
  ``d x d`` QR per step, so the iteration turns it on only for vector ``r``.
* **Convergence rate**: the contraction factor ``|r_{n+1} - r_n| / |r_n - r_{n-1}|`` (max norm)
  of the last step whose two differences both lie above the rounding floor
  ``sqrt(eps)(1 + |r|)``, over the whole run. Near a fixed point the ratio tends to the spectral
  radius of ``G'(r*)``, in 1-D ``|G'(r*)|`` (thesis (2.2), section 4.1: ``1 - 3.8 A_c`` at
  ``K_c = -6``), so it measures from the trajectory what the tangent gives as
  ``exp(lyapunov)``. The loop only keeps the two step sizes (no log, no division per step:
  this runs during the transient, where every operation counts); the ratio is formed at the end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np



@dataclass(frozen=True)
class ZeroOneTest:
    """Static settings of the 0-1 test: frequencies ``c`` in ``(pi/5, 4 pi/5)`` (away from the
    resonances at 0 and pi, as Gottwald & Melbourne 2009 recommend), each also at least 0.08 away
    from the resonances ``2 pi k / p`` of cycles of period ``p <= 8`` (a resonant ``c`` makes
    ``p_c`` of a cycle grow linearly and ``K_c`` spuriously near 1), and the sample buffer size."""

    c: tuple[float, ...] = (0.97, 1.15, 1.41, 1.68, 1.94)
    samples: int = 64

    def stride(self, tail: int) -> int:
        return max(1, tail // self.samples)


class DiagState(NamedTuple):
    step_prev: jax.Array  # (): |x_n - x_{n-1}|_inf of the previous step
    rate: jax.Array  # (2,): the last significant pair (|d_n|, |d_{n-1}|); zeros if none yet
    Q: jax.Array  # (d, k) orthonormal tangent frame, k = d with the spectrum else 0
    log_r: jax.Array  # (k,) sums of log |diag R|
    rot: jax.Array  # (2, n_c): cos(j c), sin(j c)
    pq: jax.Array  # (2, n_c): p_c(j), q_c(j)
    phi: jax.Array  # (): sum of phi over the tail
    samples: jax.Array  # (samples + 1, 2, n_c) sampled p_c, q_c; the last entry takes the overflow


def init_state(x0, spectrum: bool, zero_one: ZeroOneTest | None) -> DiagState:
    d, dt = x0.shape[0], x0.dtype
    n_c = len(zero_one.c) if zero_one else 0
    n_s = zero_one.samples + 1 if zero_one else 0
    k = d if spectrum else 0
    return DiagState(
        step_prev=jnp.zeros((), dt),
        rate=jnp.zeros(2, dt),
        Q=jnp.eye(d, dtype=dt)[:, :k],
        log_r=jnp.zeros(k, dt),
        rot=jnp.stack([jnp.ones(n_c, dt), jnp.zeros(n_c, dt)]),
        pq=jnp.zeros((2, n_c), dt),
        phi=jnp.zeros((), dt),
        samples=jnp.zeros((n_s, 2, n_c), dt),
    )


def update_rate(s: DiagState, step_size, floor, ok) -> DiagState:
    """Keep the last pair of consecutive step sizes that both exceed the rounding ``floor``."""
    significant = ok & (step_size > floor) & (s.step_prev > floor)
    rate = jnp.where(significant, jnp.stack([step_size, s.step_prev]), s.rate)
    return s._replace(rate=rate, step_prev=jnp.where(ok, step_size, s.step_prev))


def update_spectrum(s: DiagState, lin, ok) -> DiagState:
    """QR step of the tangent frame (``lin`` is the linearised map at the current point)."""
    if s.Q.shape[1] == 0:
        return s
    q, r = jnp.linalg.qr(jax.vmap(lin, in_axes=1, out_axes=1)(s.Q))
    diag = jnp.abs(jnp.diagonal(r))
    ok = ok & jnp.all(jnp.isfinite(diag)) & jnp.all(diag > 0)
    tiny = jnp.finfo(diag.dtype).tiny
    return s._replace(
        Q=jnp.where(ok, q, s.Q),
        log_r=jnp.where(ok, s.log_r + jnp.log(jnp.maximum(diag, tiny)), s.log_r),
    )


def update_zero_one(s: DiagState, zo: ZeroOneTest | None, phi, j, tail: int, ok) -> DiagState:
    """Accumulate ``p_c, q_c`` at tail step ``j`` (1-based) and sample them every ``stride``."""
    if not zo:
        return s
    c = jnp.asarray(zo.c, phi.dtype)
    cos, sin = s.rot
    rot = jnp.stack([cos * jnp.cos(c) - sin * jnp.sin(c), sin * jnp.cos(c) + cos * jnp.sin(c)])
    pq = jnp.where(ok, s.pq + phi * rot, s.pq)
    k = jnp.clip((j - 1) // zo.stride(tail), 0, zo.samples)  # unbatched under vmap: an in-place write
    return s._replace(rot=rot, pq=pq, phi=jnp.where(ok, s.phi + phi, s.phi),
                      samples=jax.lax.dynamic_update_index_in_dim(s.samples, pq, k, 0))


def _ordered_sum(x):
    """Sum over axis 0 in a fixed sequential order. ``jnp.sum`` inside ``vmap`` may be vectorised
    differently for different batch sizes, which changes the last bits; results must not depend
    on the chunk size (rfpt_jax.sweep), so the 0-1 statistic sums this way."""
    return jax.lax.fori_loop(1, x.shape[0], lambda i, acc: acc + x[i], x[0])


def _ordered_mean(x):
    return _ordered_sum(x) / x.shape[0]


def zero_one_statistic(s: DiagState, zo: ZeroOneTest | None, tail: int):
    """Median over ``c`` of ``K_c = corr(m, M_c(m))`` (see the module docstring); NaN if off."""
    dt = s.phi.dtype
    if not zo:
        return jnp.full((), jnp.nan, dt)
    stride = zo.stride(tail)
    n_full = min(zo.samples, tail // stride)  # samples that close a whole block
    n_cut = max(2, n_full // 4)
    c = jnp.asarray(zo.c, dt)
    times = jnp.asarray(np.arange(1, n_full + 1) * stride, dt)[:, None]
    half = 0.5 * c
    sum_cos = (jnp.sin((times + 0.5) * c) - jnp.sin(half)) / (2 * jnp.sin(half))  # sum_{j<=n} cos(j c)
    sum_sin = (jnp.cos(half) - jnp.cos((times + 0.5) * c)) / (2 * jnp.sin(half))
    mean = s.phi / tail
    P = s.samples[:n_full, 0] - mean * sum_cos
    Qs = s.samples[:n_full, 1] - mean * sum_sin
    msd = jnp.stack([
        _ordered_mean((P[m:] - P[:-m]) ** 2 + (Qs[m:] - Qs[:-m]) ** 2) for m in range(1, n_cut + 1)
    ])  # (n_cut, n_c)
    lags = jnp.arange(1, n_cut + 1, dtype=dt)[:, None]
    lc, mc = lags - lags.mean(), msd - _ordered_mean(msd)
    den = jnp.sqrt(jnp.sum(lc**2) * _ordered_sum(mc**2))
    k_c = jnp.where(den > 0, _ordered_sum(lc * mc) / jnp.where(den > 0, den, 1.0), 0.0)
    floor = jnp.sqrt(jnp.finfo(dt).eps) * (1.0 + jnp.abs(mean))
    return jnp.where(jnp.max(msd) <= n_cut * stride * floor**2, 0.0, jnp.median(k_c))


def spectrum(s: DiagState, tail: int):
    """Lyapunov exponents, descending (natural log per iteration)."""
    return -jnp.sort(-s.log_r / tail)


def convergence_rate(s: DiagState):
    """Fitted contraction factor; NaN if no significant step was seen."""
    num, den = s.rate
    return jnp.where(den > 0, num / jnp.where(den > 0, den, 1.0), jnp.nan)
