"""Diagnostic accumulators of a closed-loop rollout (not part of the dynamics) and the per-point
results computed from them."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

from rfpt_jax.analysis.classify import classify_closed_loop
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


class Acc(NamedTuple):
    """Sums and extremes over the evaluation window (``n >= transient``, before a divergence)."""

    frozen: jax.Array
    diverged_at: jax.Array
    n_eval: jax.Array
    sq_track: jax.Array  # (n_out,)
    max_track: jax.Array  # (n_out,)
    sq_resp: jax.Array
    sq_u: jax.Array
    sq_fluct: jax.Array
    n_chatter: jax.Array
    A_min: jax.Array
    A_max: jax.Array


def init_acc(n_out: int, dtype, A0) -> Acc:
    z = jnp.zeros((), dtype)
    zero = jnp.asarray(0, jnp.int32)
    return Acc(
        jnp.asarray(False), jnp.asarray(-1, jnp.int32), zero, jnp.zeros(n_out, dtype), jnp.zeros(n_out, dtype),
        z, z, z, zero, A0, A0,
    )  # fmt: skip


def accumulate(acc: Acc, obs, n, frozen, diverged_at, transient: int, dtype) -> Acc:
    """Add cycle ``n``'s observables ``obs`` (``frozen``, ``diverged_at``: after this cycle).
    A cycle outside the window leaves every sum as it is (a ``where``, not a term weighted by 0:
    a frozen point's later cycles, whatever they observe, 0 * inf being NaN, change nothing, so
    the driver may skip micro-batches of frozen points)."""
    ev = (n >= transient) & ~frozen
    err = jnp.abs(obs["y_nominal"] - obs["y"])
    resp = obs["f"] - obs["r_des"]
    u = obs["u"]
    floor = (jnp.sqrt(jnp.finfo(dtype).eps) * (1.0 + jnp.max(jnp.abs(u)))) ** 2
    chat = (obs["F_u"] < -floor) & ev
    A = obs["A_c"]
    add = lambda total, term: jnp.where(ev, total + term, total)  # noqa: E731
    return Acc(
        frozen=frozen,
        diverged_at=diverged_at,
        n_eval=acc.n_eval + ev.astype(jnp.int32),
        sq_track=add(acc.sq_track, err * err),
        max_track=jnp.where(ev, jnp.maximum(acc.max_track, err), acc.max_track),
        sq_resp=add(acc.sq_resp, jnp.dot(resp, resp)),
        sq_u=add(acc.sq_u, jnp.dot(u, u)),
        sq_fluct=add(acc.sq_fluct, jnp.sum((obs["du"] - obs["du_prev"]) ** 2)),
        n_chatter=acc.n_chatter + chat.astype(jnp.int32),
        A_min=jnp.where(frozen, acc.A_min, jnp.minimum(acc.A_min, A)),
        A_max=jnp.where(frozen, acc.A_max, jnp.maximum(acc.A_max, A)),
    )


def point_results(acc: Acc, base: Acc, A_c_final, lyap_log, slope_log, slope_sign, n_tan: int, cl, dtype):
    """The per-point diagnostics of :meth:`ClosedLoop.point` from the adaptive run's ``acc``, the
    baseline's ``base``, the summed logs of the state tangent and the deformation tangent over
    ``n_tan`` cycles and the latter's mean sign; ``cl``: the problem (its thresholds)."""
    n_ev = jnp.maximum(acc.n_eval, 1).astype(dtype)
    n_ev_b = jnp.maximum(base.n_eval, 1).astype(dtype)
    frozen = acc.frozen
    nan = jnp.asarray(jnp.nan, dtype)
    lyap_cycle = jnp.where(frozen, nan, lyap_log / n_tan)
    slope = jnp.where(frozen, nan, jnp.sign(slope_sign) * jnp.exp(slope_log / n_tan))
    chatter = acc.n_chatter / n_ev
    resp = jnp.sqrt(acc.sq_resp / n_ev)
    resp_b = jnp.where(base.frozen, nan, jnp.sqrt(base.sq_resp / n_ev_b))
    worse = resp > cl.spurious_ratio * jnp.where(base.frozen, jnp.inf, resp_b)
    code = classify_closed_loop(frozen, lyap_cycle, chatter, slope, worse, cl.lyap_tol, cl.chatter_lo, cl.chatter_hi)
    # averages over the evaluated cycles (those before a divergence); NaN without any (the
    # run diverged before the transient ended), never a misleading 0
    none = acc.n_eval == 0
    blank = lambda a: jnp.where(none, nan, a)  # noqa: E731
    return {
        "regime": code.astype(jnp.int8),
        "lyapunov": lyap_cycle / cl.dt,
        "deformation_slope": slope,
        "tracking_rms": blank(jnp.sqrt(acc.sq_track / n_ev)),
        "tracking_max": blank(acc.max_track),
        "tracking_rms_baseline": jnp.where(base.frozen, nan, jnp.sqrt(base.sq_track / n_ev_b)),
        "response_error_rms": blank(resp),
        "response_error_rms_baseline": resp_b,
        "control_rms": blank(jnp.sqrt(acc.sq_u / n_ev)),
        "fluctuation_rms": blank(jnp.sqrt(acc.sq_fluct / n_ev)),
        "chatter_index": blank(chatter),
        "A_c_final": A_c_final,
        "A_c_min": acc.A_min,
        "A_c_max": acc.A_max,
        "diverged_at": acc.diverged_at,
    }
