"""Shared checks of the plant tests: a perfect inverse model gives the prescribed error dynamics,
small trace statistics, and the test-side facts about plants (which short runs are chaotic, where
float32 is meaningless)."""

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
    model = problem.parts.model
    Y0 = np.asarray(model.measurement.seen(x0, p))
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
        # r lives in the deformation space: compare f mapped there (the identity without allocation)
        f = np.asarray(jax.vmap(lambda x, y: model.allocation.to_d(x, y, p))(tr["state"], tr["f"]))
        np.testing.assert_allclose(f[1:], tr["r"][1:], rtol=1e-7, atol=1e-7 * np.max(np.abs(tr["r"])))
        dev = np.max(np.abs(e - ref)) / np.max(np.abs(ref))
        worst = max(worst, dev)
        assert dev < rel, (adaptive, dev)
    return worst


#: plants (by class) whose short adaptive runs are chaotic: two runs of the same point agree only up
#: to exponentially amplified rounding, so they are compared through their baseline (non-adaptive) runs
CHAOTIC_STARTUP = {
    # the start-up (model equilibrium != true one, y_N'' from the differentiator) has a largest
    # Lyapunov exponent of +25 .. +170 /s over the first 0.4 s for A_c = 0.5 .. 2e-6; later ~ +1/s
    "TwoMass": "start-up transient with lyapunov exponent ~ +50/s",
    # with the printed A_c, K_c the adaptive loop is unstable in the discrete reading (map
    # integrator vs coil lag, see the module docstring)
    "WmrDC": "adaptive loop unstable with the printed settings",
}


def chaotic_startup(plant) -> str | None:
    """Why short adaptive runs of ``plant`` are chaotic, or None."""
    return CHAOTIC_STARTUP.get(type(plant).__name__)


def float64_only(plant) -> str | None:
    """Why float32 is meaningless for ``plant`` (None where it is fine): the polynomial
    differentiator's 4th-derivative weights scale like 1/dt^4 = 1e12, so float32 rounding of q
    (~1e-7) becomes an error of order 1e5 in the 4th derivative."""
    if type(plant).__name__ == "Spring4" and plant.sensor == "polynomial":
        return "polynomial differentiator: eps32 / dt^4 ~ 1e5"
    return None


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
        u_zero = jax.numpy.zeros(pl.n_u, x.dtype)
        J = jax.jacfwd(f)(u_zero)
        return jax.numpy.linalg.solve(J, r - f(u_zero))
