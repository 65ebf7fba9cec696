"""Extra orbit diagnostics accumulated inside the fused rollout of :mod:`rfpt_jax.engine.orbit`.

The spectrum and the rate are running accumulations carried through ``lax.scan``; the 0-1 test
reads the observable recorded over the tail. Memory per point is bounded and independent of
``steps``.

* **0-1 test for chaos** (Gottwald & Melbourne, Proc. R. Soc. A 460 (2004) 603; correlation
  method of SIAM J. Appl. Dyn. Syst. 8 (2009) 129). For the observable ``phi_j`` (first component
  of ``x``) over the tail ``j = 1..tail`` and a few fixed frequencies ``c``, the translation
  variables ``p_c(n) = sum_j phi_j cos(j c)``, ``q_c(n) = sum_j phi_j sin(j c)`` are accumulated
  step by step from the recorded observable (``cos(j c), sin(j c)`` come from a constant table,
  no trig in the loop) and *sampled* every ``s = tail // samples`` steps (outputs of an outer
  scan over blocks of ``s`` steps). At the end the mean of ``phi`` (also
  accumulated) is removed exactly, ``p_c - E(phi) sum_j cos(j c)``, which makes the oscillatory
  correction ``V_osc`` of the 2009 paper vanish; the mean-square displacement
  ``M_c(m) = (1/N') sum_{k<N'} |P(k+m) - P(k)|^2`` is formed for lags ``m = 1 .. n_cut``
  (``n_cut = 10`` samples, i.e. ``m s`` steps, and ``N' = samples - n_cut`` pairs for every lag, as
  in (2.4) of the 2009 paper) and ``K_c = corr(m, M_c(m))``. ``K`` is the median over ``c``: near
  1 for chaotic (diffusive ``p, q``), near 0 for regular motion (bounded ``p, q``). Where every
  ``M_c`` stays below ``n_cut s (sqrt(eps)(1 + |E phi|))^2`` (a fixed point, whose ``p, q`` only
  random-walk by rounding) ``K = 0``. The rollout computes ``K`` only for bounded orbits without
  a detected period (a cycle is regular: ``K = 0``), in a compacted second pass over only those
  points (:mod:`rfpt_jax.engine.orbit`). Memory: the observable over the tail and
  ``2 * len(c) * samples`` floats (640 by default) per point of that pass.
* **Lyapunov spectrum** (Benettin et al. 1980; ChaosTools ``lyapunovspectrum``): ``d`` tangent
  vectors ``J Q`` (one ``jax.linearize`` per step, applied to the columns) re-orthonormalised by
  QR every step; the exponents are the means of ``log |diag R|``. A static option, costing a
  ``d x d`` QR per step, so the iteration turns it on only for vector ``r``.
* **Convergence rate**: the contraction factor ``|r_{n+1} - r_n| / |r_n - r_{n-1}|`` (max norm)
  of the last step whose two differences both lie above the rounding floor
  ``sqrt(eps)(1 + |r|)``, over the whole run. Near a fixed point the ratio tends to the spectral
  radius of ``G'(r*)``, in 1-D ``|G'(r*)|`` (thesis (2.2), section 4.1: ``1 - 3.8 A_c`` at
  ``K_c = -6``), so it measures from the trajectory what the tangent gives as
  ``exp(lyapunov)``. The loop only keeps the two step sizes (no log, no division per step);
  the ratio is formed at the end. The rollout accumulates it only for converged orbits, in a
  replay of their run (:mod:`rfpt_jax.engine.orbit`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


@dataclass(frozen=True)
class ZeroOneTest:
    """Static settings of the 0-1 test: frequencies ``c`` in ``(pi/5, 4 pi/5)`` (away from the
    resonances at 0 and pi, as Gottwald & Melbourne 2009 recommend), each also at least 0.08 away
    from the resonances ``2 pi k / p`` of cycles of period ``p <= 8`` (a resonant ``c`` makes
    ``p_c`` of a cycle grow linearly and ``K_c`` spuriously near 1), and the sample buffer size."""

    c: tuple[float, ...] = (0.97, 1.15, 1.41, 1.68, 1.94)
    samples: int = 64
    lags: int = 10  # n_cut, in samples (GM 2009: n_cut << N, about N / 10)

    def stride(self, tail: int) -> int:
        return max(1, tail // self.samples)


class RateState(NamedTuple):
    """Convergence-rate accumulator, carried through the whole run (scalars: they fuse)."""

    step_prev: jax.Array  # |x_n - x_{n-1}|_inf of the previous step
    num: jax.Array  # the last significant pair (|d_n|, |d_{n-1}|); zeros if none yet
    den: jax.Array


class SpectrumState(NamedTuple):
    Q: jax.Array  # (d, d) orthonormal tangent frame
    log_r: jax.Array  # (d,) sums of log |diag R|


class ZeroOneState(NamedTuple):
    pq: jax.Array  # (2, n_c): p_c(j), q_c(j)
    phi: jax.Array  # (): sum of phi over the tail


def init_rate(dtype) -> RateState:
    zero = jnp.zeros((), dtype)
    return RateState(zero, zero, zero)


def init_spectrum(x0) -> SpectrumState:
    d = x0.shape[0]
    return SpectrumState(jnp.eye(d, dtype=x0.dtype), jnp.zeros(d, x0.dtype))


def init_zero_one(zero_one: ZeroOneTest, dtype) -> ZeroOneState:
    return ZeroOneState(jnp.zeros((2, len(zero_one.c)), dtype), jnp.zeros((), dtype))


def zero_one_phases(zo: ZeroOneTest, tail: int, dtype) -> jax.Array:
    """``(tail, 2, n_c)``: ``cos(j c), sin(j c)`` for tail steps ``j = 1 .. tail``, a constant
    table shared by every point (fed to the tail loop as its scanned input)."""
    jc = np.arange(1, tail + 1)[:, None] * np.asarray(zo.c)[None, :]
    return jnp.asarray(np.stack([np.cos(jc), np.sin(jc)], axis=1), dtype)


def update_rate(s: RateState, step_size, floor, ok) -> RateState:
    """Keep the last pair of consecutive step sizes that both exceed the rounding ``floor``."""
    significant = ok & (step_size > floor) & (s.step_prev > floor)
    return RateState(
        step_prev=jnp.where(ok, step_size, s.step_prev),
        num=jnp.where(significant, step_size, s.num),
        den=jnp.where(significant, s.step_prev, s.den),
    )


def update_spectrum(s: SpectrumState, lin, ok) -> SpectrumState:
    """QR step of the tangent frame (``lin`` is the linearised map at the current point)."""
    q, r = jnp.linalg.qr(jax.vmap(lin, in_axes=1, out_axes=1)(s.Q))
    diag = jnp.abs(jnp.diagonal(r))
    ok = ok & jnp.all(jnp.isfinite(diag)) & jnp.all(diag > 0)
    tiny = jnp.finfo(diag.dtype).tiny
    return SpectrumState(
        Q=jnp.where(ok, q, s.Q), log_r=jnp.where(ok, s.log_r + jnp.log(jnp.maximum(diag, tiny)), s.log_r)
    )


def zero_one_accumulate(series, zo: ZeroOneTest, dtype) -> tuple[ZeroOneState, jax.Array]:
    """``p_c, q_c`` of the observable ``series`` (``phi_1 .. phi_tail``), accumulated step by step
    and sampled every ``stride`` steps (:func:`zero_one_samples`): the final state and the samples
    ``(n_full, 2, n_c)``."""
    tail = series.shape[0]
    stride, n_full = zero_one_samples(zo, tail)
    phases = zero_one_phases(zo, tail, dtype)
    head = n_full * stride

    def add(s, step):
        phi, phase = step
        return ZeroOneState(pq=s.pq + phi * phase, phi=s.phi + phi), None

    def block(s, steps):
        s, _ = jax.lax.scan(add, s, steps)
        return s, s.pq

    blocks = (series[:head].reshape(n_full, stride), phases[:head].reshape(n_full, stride, *phases.shape[1:]))
    s, samples = jax.lax.scan(block, init_zero_one(zo, dtype), blocks)
    rest = jax.lax.scan(lambda total, phi: (total + phi, None), s.phi, series[head:])[0]  # the mean needs every step
    return s._replace(phi=rest), samples


def zero_one_from_series(series, zo: ZeroOneTest, dtype):
    """The 0-1 statistic ``K`` of the observable ``series`` over the tail (``(tail,)``)."""
    s, samples = zero_one_accumulate(series, zo, dtype)
    return zero_one_statistic(s, samples, zo, series.shape[0], dtype)


def _ordered_sum(x):
    """Sum over the last axis in a fixed order. ``jnp.sum`` inside ``vmap`` may be vectorised
    differently for different batch sizes, which changes the last bits; results must not depend
    on the chunk size (rfpt_jax.sweep.driver), so the 0-1 statistic sums this way: trees of elementwise
    adds of contiguous halves over power-of-two pieces (static slices only, no reduction op, no
    concatenation, no loop: XLA fuses it with the terms' computation)."""
    n = x.shape[-1]
    if n & (n - 1):  # not a power of two: the largest power-of-two piece plus the rest
        head = 1 << (n.bit_length() - 1)
        return _ordered_sum(x[..., :head]) + _ordered_sum(x[..., head:])
    while x.shape[-1] > 1:
        half = x.shape[-1] // 2
        x = x[..., :half] + x[..., half:]
    return x[..., 0]


def _ordered_mean(x):
    return _ordered_sum(x) / x.shape[-1]


def zero_one_samples(zo: ZeroOneTest, tail: int) -> tuple[int, int]:
    """``(stride, n_full)``: ``p_c, q_c`` are sampled after tail steps ``stride, 2 stride, ..,
    n_full stride`` (whole blocks only)."""
    stride = zo.stride(tail)
    return stride, min(zo.samples, tail // stride)


def zero_one_statistic(s: ZeroOneState | None, samples, zo: ZeroOneTest | None, tail: int, dtype):
    """Median over ``c`` of ``K_c = corr(m, M_c(m))`` (see the module docstring); NaN if off.

    ``samples``: ``(n_full, 2, n_c)``, the sampled ``p_c, q_c`` (:func:`zero_one_samples`)."""
    dt = dtype
    if not zo:
        return jnp.full((), jnp.nan, dt)
    stride, n_full = zero_one_samples(zo, tail)
    n_cut = max(2, min(zo.lags, n_full // 2))
    pairs = n_full - n_cut  # the same number of pairs for every lag (GM 2009, (2.4))
    c = np.asarray(zo.c)[:, None]
    times = (np.arange(1, n_full + 1) * stride)[None, :]
    sum_cos = (np.sin((times + 0.5) * c) - np.sin(c / 2)) / (2 * np.sin(c / 2))  # sum_{j<=n} cos(j c)
    sum_sin = (np.cos(c / 2) - np.cos((times + 0.5) * c)) / (2 * np.sin(c / 2))
    mean = s.phi / tail  # type: ignore[union-attr]
    # (n_c, n_full): the sample axis last and contiguous
    P = samples[:, 0].T - mean * jnp.asarray(sum_cos, dt)
    Qs = samples[:, 1].T - mean * jnp.asarray(sum_sin, dt)

    def add_pair(k, acc):  # pair k of every lag at once: |Z(k + m) - Z(k)|^2, m = 1 .. n_cut
        window = lambda a: jax.lax.dynamic_slice_in_dim(a, k + 1, n_cut, axis=-1)  # noqa: E731
        start = lambda a: jax.lax.dynamic_slice_in_dim(a, k, 1, axis=-1)  # noqa: E731
        return acc + (window(P) - start(P)) ** 2 + (window(Qs) - start(Qs)) ** 2

    # a sequential sum over the pairs (the same bits for every batch size), all lags per pass
    msd = jax.lax.fori_loop(0, pairs, add_pair, jnp.zeros((len(zo.c), n_cut), dt)) / pairs  # (n_c, n_cut)
    lags = np.arange(1, n_cut + 1, dtype=np.float64)
    lags -= lags.mean()
    mc = msd - _ordered_mean(msd)[:, None]
    den = jnp.sqrt(float(np.sum(lags**2)) * _ordered_sum(mc**2))
    k_c = jnp.where(den > 0, _ordered_sum(jnp.asarray(lags, dt) * mc) / jnp.where(den > 0, den, 1.0), 0.0)
    floor = jnp.sqrt(jnp.finfo(dt).eps) * (1.0 + jnp.abs(mean))
    return jnp.where(jnp.max(msd) <= n_cut * stride * floor**2, 0.0, jnp.median(k_c))


def spectrum(s: SpectrumState | None, tail: int, dtype):
    """Lyapunov exponents, descending (natural log per iteration); ``(0,)`` if not computed."""
    if s is None:
        return jnp.zeros((0,), dtype)
    return -jnp.sort(-s.log_r / tail)


def convergence_rate(s: RateState):
    """Fitted contraction factor; NaN if no significant step was seen."""
    num, den = s.num, s.den
    return jnp.where(den > 0, num / jnp.where(den > 0, den, 1.0), jnp.nan)
