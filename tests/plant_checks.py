"""Shared checks of the issue-6 plant tests: a perfect inverse model gives the prescribed error
dynamics, and small trace statistics."""

from __future__ import annotations

from dataclasses import replace
from math import comb

import jax
import numpy as np
from scipy.linalg import expm


def prescribed_error(n: int, Lam: float, e_init, t: np.ndarray, rho: int = 2) -> np.ndarray:
    """Solution ``e(t)`` of ``(Lam + d/dt)^n e^(rho - n) = 0`` (``rho <= n <= rho + 1``) for one
    output with ``[e, e', ..., e^(rho-1)](0) = e_init`` and, for the PID-type ``n = rho + 1``,
    ``Int e (0) = 0``: the companion system of ``z = e^(rho - n)``."""
    if not rho <= n <= rho + 1:
        raise ValueError("closed form only for n = rho or rho + 1")
    coef = [comb(n, j) * Lam ** (n - j) for j in range(n)]  # z^(n) = -sum coef_j z^(j)
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -np.asarray(coef)
    e_init = list(np.atleast_1d(e_init)[:rho])
    z0 = np.asarray(([0.0] if n == rho + 1 else []) + e_init)
    col = n - rho  # e = z^(n - rho)
    t = np.asarray(t, float)
    h = t[1] - t[0] if len(t) > 1 else 0.0
    if t[0] == 0 and np.allclose(np.diff(t), h):  # uniform samples from 0: one matrix exponential
        M, z, out = expm(A * h), z0, []
        for _ in t:
            out.append(z[col])
            z = M @ z
        return np.asarray(out)
    return np.array([(expm(A * tt) @ z0)[col] for tt in t])


def check_perfect_model(problem, params, t_end=1.5, rel=0.03):
    """Simulate ``problem`` (whose plant's inverse model is exact) non-adaptively and adaptively;
    the realized response equals the required one and the tracking error of every output follows
    its prescribed linear dynamics to O(dt) (explicit Euler) from the initial error. Returns the
    largest relative deviation."""
    pl = problem.plant
    p = {k: np.float64(v) for k, v in params.items()}
    x0 = pl.initial_state(p, np.float64)
    Y0 = np.asarray(pl.measured(x0, p) if hasattr(pl, "measured") else pl.outputs(x0, p))
    YN = np.asarray(problem.nominal.derivatives(np.float64(0.0), pl.order))
    E0 = YN[:, : pl.order] - Y0[:, : pl.order]
    cycles = int(round(t_end / problem.dt))
    cl = replace(problem, cycles=cycles, transient=0)
    t = np.arange(cycles) * cl.dt
    ref = np.stack(
        [
            prescribed_error(n, float(params["Lam"]), E0[i], t, rho)
            for i, (n, rho) in enumerate(zip(cl._ns(), cl._rhos()))
        ],
        axis=1,
    )
    worst = 0.0
    for adaptive in (False, True):
        tr = {k: np.asarray(v) for k, v in jax.jit(lambda q: cl.trace(q, adaptive))(params).items()}
        e = tr["y_nominal"] - tr["y"]
        f = tr["f"]
        if hasattr(pl, "allocate"):  # r lives in the deformation space: compare the allocated f
            f = np.asarray(jax.vmap(lambda x, y: pl.allocate(x, y, p))(tr["state"], tr["f"]))
        np.testing.assert_allclose(f[1:], tr["r"][1:], rtol=1e-7, atol=1e-7 * np.max(np.abs(tr["r"])))
        dev = np.max(np.abs(e - ref)) / np.max(np.abs(ref))
        worst = max(worst, dev)
        assert dev < rel, (adaptive, dev)
    return worst


_POINTS: dict = {}


def points(res, overrides: list[dict]) -> dict[str, np.ndarray]:
    """Diagnostics of several parameter sets (base values updated by each dict), one compiled
    ``vmap`` per problem structure."""
    prob = res.problem
    if prob not in _POINTS:
        _POINTS[prob] = jax.jit(jax.vmap(prob.point))
    keys = set(res.base) | {k for o in overrides for k in o}
    P = {k: np.asarray([o.get(k, res.base.get(k, 0)) for o in overrides], np.float64) for k in keys}
    return {k: np.asarray(v) for k, v in _POINTS[prob](P).items()}


def jump_rms(series: np.ndarray) -> np.ndarray:
    """RMS of the second difference ``s_n - 2 s_{n-1} + s_{n-2}`` of each column: the size of the
    cycle-to-cycle chattering, without the smooth part of the signal."""
    return np.sqrt(np.mean(np.diff(series, 2, axis=0) ** 2, axis=0))


class Perfect:
    """Wrap a plant whose response is affine in the input: the controller's model becomes exact,
    ``control(x, r) = J^-1 (r - f(x, 0))`` with ``f(x, u) = response(x, dynamics(x, u))``."""

    def __init__(self, plant):
        object.__setattr__(self, "base", plant)

    def __getattr__(self, name):
        return getattr(object.__getattribute__(self, "base"), name)

    def __hash__(self):
        return hash(("perfect", self.base))

    def __eq__(self, other):
        return isinstance(other, Perfect) and other.base == self.base

    def control(self, x, r, p):
        pl = self.base
        f = lambda u: pl.response(x, pl.dynamics(x, u, p), p)  # noqa: E731
        u0 = jax.numpy.zeros(pl.n_u, x.dtype)
        J = jax.jacfwd(f)(u0)
        return jax.numpy.linalg.solve(J, r - f(u0))
