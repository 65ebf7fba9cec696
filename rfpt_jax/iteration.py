"""Open-loop RFPT iteration ``r_{n+1} = G(r_n, f(r_n), r_des(f(r_n)))`` with fused diagnostics.

This is the per-grid-point computation of the affine-map sweeps (thesis 4.1, 4.2). One point is
a ``lax.scan`` over ``steps`` iterations in three phases: the transient (no outputs, no tangent),
the tail without recording, and the recorded part of the tail (the last ``window`` iterates, or
the whole tail when ``store_tail``). Over the tail a tangent vector is propagated with
``jax.jvp`` and renormalised every step, giving the largest Lyapunov exponent (natural log per
iteration). Points whose ``|r|`` exceeds ``bound`` or becomes non-finite are frozen from then on.

The desired response is P-type (thesis 4.1, L738): ``r_des = r_nom + Lam (r_nom - f_n)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from rfpt_jax.classify import classify
from rfpt_jax.maps import RFPTParams, get_map
from rfpt_jax.sigmoids import get_sigmoid

CONTROLLER_PARAMS = ("K_c", "B_c", "A_c", "K_s", "eps", "Lam")


def p_type_desired(f, r_nom, Lam):
    """P-type desired response of thesis 4.1: ``r_des = r_nom + Lam (r_nom - f)``."""
    return r_nom + Lam * (r_nom - f)


class Carry(NamedTuple):
    r: jax.Array  # current input, (d,)
    d_prev: jax.Array  # last difference r_n - r_{n-1}, (d,)
    alt: jax.Array  # alternation score (see classify)
    frozen: jax.Array  # bool: exceeded the bound or became non-finite
    diverged_at: jax.Array  # step of divergence, -1 if none
    n: jax.Array  # step counter
    v: jax.Array  # tangent vector, (d,)
    log_growth: jax.Array  # sum of log |J v| over the tail


@dataclass(frozen=True)
class MapIteration:
    """Static description of a sweep of the open-loop iteration; values come as ``params``.

    ``params`` (a dict of scalars) must hold the controller parameters ``K_c, B_c, A_c, K_s,
    eps, Lam`` and the plant's ``param_names``.
    """

    plant: Any
    variant: str = "siso"
    sigmoid: str = "rational"
    steps: int = 4000
    tail: int = 1000
    store_tail: bool = False
    bound: float = 1e12
    max_period: int = 64
    tol: float = 1e-9
    sol_tol: float = 1e-6
    lyap_tol: float = 0.01

    @property
    def window(self) -> int:
        return min(self.tail, 2 * self.max_period)

    def map_fn(self, params):
        """The one-step map ``r -> G(r)`` for fixed parameter values."""
        G = get_map(self.variant)
        sig = get_sigmoid(self.sigmoid)
        p = RFPTParams(*(params[k] for k in ("K_c", "B_c", "A_c", "K_s", "eps")))
        plant = self.plant

        def step(r):
            f = plant.response(r, params)
            r_des = p_type_desired(f, plant.nominal(params, r), params["Lam"])
            return G(r, f, r_des, p, sig)

        return step

    def response_error(self, r, params):
        """``h = f(r) - r_des`` and ``r_des`` at input ``r``."""
        f = self.plant.response(r, params)
        r_des = p_type_desired(f, self.plant.nominal(params, r), params["Lam"])
        return f - r_des, r_des

    def _advance(self, step, c: Carry, tangent: bool) -> Carry:
        if tangent:
            r_new, v_new = jax.jvp(step, (c.r,), (c.v,))
        else:
            r_new, v_new = step(c.r), c.v
        bad = ~jnp.all(jnp.isfinite(r_new)) | (jnp.max(jnp.abs(r_new)) > self.bound)
        frozen = c.frozen | bad
        diverged_at = jnp.where(bad & ~c.frozen, c.n + 1, c.diverged_at)
        d = r_new - c.r
        floor = jnp.sqrt(jnp.finfo(c.r.dtype).eps) * (1.0 + jnp.max(jnp.abs(c.r)))
        significant = (jnp.max(jnp.abs(d)) > floor) & (jnp.max(jnp.abs(c.d_prev)) > floor) & ~frozen
        alt = jnp.where(significant, 0.5 * c.alt + jnp.sign(jnp.vdot(d, c.d_prev)), c.alt)
        log_growth, v = c.log_growth, c.v
        if tangent:
            norm = jnp.linalg.norm(v_new)
            ok = (norm > 0) & jnp.isfinite(norm) & ~frozen
            tiny = jnp.finfo(c.r.dtype).tiny
            log_growth = jnp.where(ok, log_growth + jnp.log(jnp.maximum(norm, tiny)), log_growth)
            v = jnp.where(ok, v_new / jnp.where(ok, norm, 1.0), v)
        return Carry(
            r=jnp.where(frozen, c.r, r_new),
            d_prev=jnp.where(frozen, c.d_prev, d),
            alt=alt,
            frozen=frozen,
            diverged_at=diverged_at,
            n=c.n + 1,
            v=v,
            log_growth=log_growth,
        )

    def _roll(self, step, c: Carry, length: int, tangent: bool, record: bool):
        if length <= 0:
            return c, None

        def body(c, _):
            c = self._advance(step, c, tangent)
            return c, (c.r if record else None)

        return jax.lax.scan(body, c, None, length=length)

    def point(self, params) -> dict[str, jax.Array]:
        """Simulate one grid point and return its diagnostics (see :mod:`rfpt_jax.classify`)."""
        dtype = jnp.asarray(params["A_c"]).dtype
        params = {k: jnp.asarray(v, dtype) for k, v in params.items()}
        step = self.map_fn(params)
        r0 = self.plant.initial(params, jnp.zeros((), dtype))
        dim = r0.shape[0]
        c = Carry(
            r=r0,
            d_prev=jnp.zeros_like(r0),
            alt=jnp.zeros((), dtype),
            frozen=~jnp.all(jnp.isfinite(r0)),
            diverged_at=jnp.where(jnp.all(jnp.isfinite(r0)), -1, 0).astype(jnp.int32),
            n=jnp.zeros((), jnp.int32),
            v=jnp.full((dim,), 1.0 / jnp.sqrt(dim), dtype),
            log_growth=jnp.zeros((), dtype),
        )
        recorded = self.tail if self.store_tail else self.window
        c, _ = self._roll(step, c, self.steps - self.tail, tangent=False, record=False)
        c, _ = self._roll(step, c, self.tail - recorded, tangent=True, record=False)
        c, rs = self._roll(step, c, recorded, tangent=True, record=True)
        out = self._diagnose(c, rs[-self.window :], params)
        if self.store_tail:
            out["tail"] = rs.astype(jnp.float32)
        return out

    def _diagnose(self, c: Carry, window, params) -> dict[str, jax.Array]:
        w = window.shape[0]
        max_p = max(1, min(self.max_period, w // 2))
        scale = 1.0 + jnp.max(jnp.abs(window))
        # err[p-1] = max over the last (w - max_p) iterates of |r_n - r_{n-p}|_inf
        ref = window[max_p:]
        errs = jnp.stack(
            [jnp.max(jnp.abs(ref - window[max_p - p : w - p])) for p in range(1, max_p + 1)]
        )
        hits = errs <= self.tol * scale
        period = jnp.where(jnp.any(hits), jnp.argmax(hits) + 1, 0).astype(jnp.int32)
        period = jnp.where(c.frozen, 0, period)
        h, r_des = self.response_error(c.r, params)
        at_solution = jnp.max(jnp.abs(h)) <= self.sol_tol * (1.0 + jnp.max(jnp.abs(r_des)))
        lyapunov = jnp.where(c.frozen, jnp.nan, c.log_growth / self.tail)
        regime = classify(c.frozen, period, at_solution, c.alt < 0, lyapunov, self.lyap_tol)
        r_final = c.r if c.r.shape[0] > 1 else c.r[0]
        return {
            "regime": regime,
            "lyapunov": lyapunov,
            "period": period,
            "r_final": r_final,
            "converge_error": errs[0],
            "diverged_at": c.diverged_at,
        }
