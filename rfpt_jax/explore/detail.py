"""What the explorer computes live for one clicked point, and along one axis through it.

* Open loop (:func:`orbit`): the orbit ``r_n`` of the RFPT iteration from the plant's initial
  input, the running estimate of the largest Lyapunov exponent (tangent vector carried with
  ``jax.jvp`` and renormalised every step, as the sweep does over its tail), and ``G'(r*)`` at the
  solution where it is known in closed form (the affine plant of thesis 4.1, 4.2:
  ``r* = (a M)^-1 (r_nom - b)``, since ``f(r*) = r_des`` means ``f(r*) = r_nom`` for the P-type
  desired response); the derivative there is exact (forward-mode differentiation of the map).
* Closed loop (:func:`closed_loop`): the adaptive and the non-adaptive runs of
  :func:`rfpt_jax.sweep.traces.trace_run`.
* Along one axis (:func:`orbit_diagram`): tail iterates and exponent of independent starts or of
  a continuation (:mod:`rfpt_jax.sweep.continuation`).

Every function is compiled once per problem (problems are frozen, hashable descriptions), so a
second click on the same map only runs.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Optional

import jax
import jax.numpy as jnp
import numpy as np

from rfpt_jax.engine.iteration import MapIteration, noise_key
from rfpt_jax.plants.affine import Affine

#: orbit-diagram resolution (values along the axis) and tail iterates drawn per value
DIAGRAM_POINTS = 300
DIAGRAM_TAIL = 200


@functools.lru_cache(maxsize=16)
def _orbit_fn(problem):
    steps, bound = problem.steps, problem.bound

    def run(params):
        dtype = problem.param_dtype(params)
        index = params["_index"]
        p = {k: jnp.asarray(v, dtype) for k, v in params.items() if k != "_index"}
        key = noise_key(problem.seed, index) if problem.noisy else None
        step = problem.map_fn(p, key)
        r0 = problem.start(p)
        v0 = jnp.ones_like(r0) / jnp.sqrt(r0.shape[0])

        def body(carry, n):
            r, v, growth, frozen = carry
            r_new, dv = jax.jvp(lambda x: step(x, n), (r,), (v,))
            norm = jnp.linalg.norm(dv)
            bad = frozen | ~jnp.all(jnp.isfinite(r_new)) | (jnp.max(jnp.abs(r_new)) > bound)
            growth = jnp.where(bad, growth, growth + jnp.log(norm))
            r_keep = jnp.where(bad, jnp.full_like(r, jnp.nan), r_new)
            v_new = jnp.where(bad | (norm == 0), v, dv / jnp.where(norm == 0, 1.0, norm))
            return (jnp.where(bad, r, r_new), v_new, growth, bad), (r_keep, growth, bad)

        ns = jnp.arange(steps, dtype=jnp.int32)
        init = (r0, v0, jnp.zeros((), dtype), jnp.asarray(False))
        _, (rs, growth, bad) = jax.lax.scan(body, init, ns)
        return jnp.concatenate([r0[None], rs]), growth, bad

    return jax.jit(run)


@functools.lru_cache(maxsize=16)
def _slope_fn(problem):
    def slope(params, r):
        p = {k: jnp.asarray(v, r.dtype) for k, v in params.items() if k != "_index"}
        return jax.jacfwd(lambda x: problem.map_fn(p)(x))(r)

    return jax.jit(slope)


def solution(problem, params: dict) -> Optional[np.ndarray]:
    """The solution ``r*`` of ``f(r*) = r_des`` where it is known in closed form (the RFPT map of
    the affine plant), else ``None`` (other plants, raw maps)."""
    plant = problem.plant if isinstance(problem, MapIteration) else None
    if isinstance(plant, Affine):
        M = params["a"] * np.asarray(plant.M, float)
        b = np.asarray(plant.b_vec, float) if plant.b_vec is not None else np.full(plant.dim, params["b"])
        nom = np.asarray(plant.r_nom_vec, float) if plant.r_nom_vec is not None else np.full(plant.dim, params["r_nom"])
        return np.linalg.solve(M, nom - b)
    return None


def orbit(problem, params: dict, dtype=np.float64) -> dict:
    """Orbit, running Lyapunov estimate and ``G'(r*)`` of one open-loop point.

    Returns ``n`` (0 .. steps), ``r`` (``steps + 1`` x dim; NaN after a divergence; a raw map's
    state ``x``, named by ``state``),
    ``lyapunov_running`` (``steps``; the mean log growth of the tangent up to step n),
    ``diverged_at`` (first divergent step or -1), and ``slope`` / ``slope_eigenvalues`` /
    ``r_star`` (``G'(r*)``; ``None`` where ``r*`` is not known)."""
    p = {k: (np.int64(v) if k == "_index" else np.asarray(v, dtype)) for k, v in params.items()}
    p.setdefault("_index", np.int64(0))
    rs, growth, bad = (np.asarray(a) for a in _orbit_fn(problem)(p))
    n = np.arange(1, len(growth) + 1)
    out = {
        "n": np.arange(len(rs)),
        "r": rs,
        "lyapunov_running": np.where(bad, np.nan, growth / n),
        "diverged_at": int(np.argmax(bad)) if bad.any() else -1,
        "state": "r" if isinstance(problem, MapIteration) else "x",  # a raw map iterates its state x
        "r_star": None,
        "slope": None,
        "slope_eigenvalues": None,
    }
    r_star = solution(problem, params)
    if r_star is not None:
        jac = np.asarray(_slope_fn(problem)({k: v for k, v in p.items() if k != "_index"}, np.asarray(r_star, dtype)))
        eig = np.linalg.eigvals(jac)
        out.update(r_star=r_star, slope=jac, slope_eigenvalues=eig)
    return out


def closed_loop(problem, params: dict, dtype=np.float64) -> dict[str, dict[str, np.ndarray]]:
    """The adaptive and the non-adaptive (baseline) runs of one closed-loop point."""
    from rfpt_jax.sweep.traces import trace_run

    p = {k: v for k, v in params.items() if k != "_index"}
    return {"adaptive": trace_run(problem, p, True, dtype), "non-adaptive": trace_run(problem, p, False, dtype)}


def axis_values(values: np.ndarray, log: bool, lo: float, hi: float, n: int = DIAGRAM_POINTS) -> np.ndarray:
    """``n`` values over ``[lo, hi]`` (geometric on a log axis)."""
    if log and lo > 0:
        return np.logspace(np.log10(lo), np.log10(hi), n)
    return np.linspace(lo, hi, n)


def orbit_diagram(problem, params: dict, axis: str, values, mode: str = "independent") -> dict:
    """Tail iterates and exponent along ``axis`` through the point ``params``.

    ``mode``: ``"independent"`` (every value from the plant's initial input) or ``"continuation"``
    (each value from the previous one's final input, :mod:`rfpt_jax.sweep.continuation`).
    Returns ``values``, ``tail`` (values x iterates x dim), ``lyapunov``, ``regime``."""
    from rfpt_jax.sweep.continuation import continuation
    from rfpt_jax.sweep.driver import Grid, sweep_to_arrays

    tail = min(problem.tail, DIAGRAM_TAIL)
    wide = dataclasses.replace(problem, store_tail=True, tail=tail)
    base = {k: float(v) for k, v in params.items() if k != "_index"}
    values = np.asarray(values, float)
    if mode == "continuation":
        res = continuation(wide, base, axis, values)
    else:
        res = sweep_to_arrays(wide, Grid({axis: values}, base))
    return {"values": values, "tail": res["tail"], "lyapunov": res["lyapunov"], "regime": res["regime"]}
