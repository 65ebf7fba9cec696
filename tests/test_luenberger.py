"""Nonlinear oscillator with a Luenberger observer (thesis 5.2)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from tests.cl_helpers import resolved, trace
from tests.plant_checks import check_perfect_model, points

SHORT = ("simulation.duration=6.0", "simulation.transient=1.0", "grid={}", "traces=[]")


@pytest.fixture(scope="module")
def res():
    return resolved("configs/luenberger.yaml", *SHORT)


def test_gains_and_observer_poles(res):
    pl, p = res.plant, {k: jnp.asarray(v) for k, v in res.base.items()}
    prob = res.problem()
    lam1 = -float(p["Lam"])
    K1, K2 = lam1**2 - float(p["k"]), -float(p["b"]) - 2 * lam1
    assert (K1, K2) == (44.0, 14.0)
    rng = np.random.default_rng(1)
    ctrl = jax.jit(
        lambda x, t: (prob.desired(x, jnp.zeros(1), t, p)[1], pl.control(x, prob.desired(x, jnp.zeros(1), t, p)[2], p))
    )
    for _ in range(3):  # the non-adaptive control is exactly (5.6)/(5.7)
        x = jnp.asarray(rng.normal(size=4))
        YN, u = ctrl(x, jnp.asarray(rng.uniform(0, 5)))
        x1N, x2N = YN[0, 0], YN[0, 1]
        ref = p["k"] * x1N + p["b"] * x2N + K1 * (x1N - x[2]) + K2 * (x2N - x[3])
        np.testing.assert_allclose(u[0], ref, rtol=1e-12)
    # estimation error e = x - x^ obeys e' = (A - L I) e for c = 0 (5.11): poles -29 +- 8.66i (5.12)
    p0 = dict(p, c=jnp.asarray(0.0))
    J = jax.jacfwd(lambda x: pl.dynamics(x, jnp.zeros(1), p0))(jnp.zeros(4))
    T = jnp.array([[1, 0, -1, 0], [0, 1, 0, -1]], float)  # e = T x
    Ae = T @ J @ jnp.array([[1, 0], [0, 1], [0, 0], [0, 0]], float)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Ae)), [-29 - 8.660254j, -29 + 8.660254j], atol=1e-5)


def test_perfect_model_gives_pd_error_dynamics():
    r = resolved(
        "configs/luenberger.yaml",
        *SHORT,
        "plant.c=0.0",
        "kinematics.feedforward=true",
        "plant.q0=[0.2]",
        "plant.xhat0=[0.2,0.0]",
    )  # exact linear model, exact initial estimate
    check_perfect_model(r.problem(), dict(r.base, A_c=1e-6), t_end=1.0)


def _errors(tr, key="y"):
    on = tr["t"] >= 1.0
    track = np.sqrt(np.mean((tr["y_nominal"] - tr[key])[on] ** 2))
    return track


def test_working_regions(res):
    out = {}
    for c in (3.0, 6.0):
        tr = trace(res, c=c)
        out[c] = tr
    t3 = out[3.0]
    on = t3["t"] >= 1.0
    base3 = _errors(t3, "y_baseline")
    ad3 = _errors(t3)
    assert np.isfinite(base3) and base3 < 0.1  # non-adaptive works for c = 3 (measured 0.06)
    assert ad3 < 0.75 * base3, (ad3, base3)  # adaptive tracks better (measured 0.037)
    est = np.sqrt(np.mean((t3["state"][on, 0] - t3["state"][on, 2]) ** 2))
    assert est < 0.05  # estimation error of the adaptive run
    t6 = out[6.0]
    assert not t6["frozen"].any() and _errors(t6) < 0.1  # adaptive works at c = 6 (measured 0.07)
    # the non-adaptive run of the trace diverges at c = 6 (the thesis: "for higher values of c it was
    # found to be divergent") and is marked frozen from then on, holding its last valid state
    stop = int(np.argmax(t6["frozen_baseline"]))
    assert t6["frozen_baseline"].any() and t6["frozen_baseline"][stop:].all()
    assert np.all(t6["y_baseline"][stop:] == t6["y_baseline"][stop]) and np.abs(t6["y_baseline"][stop]).max() > 1
    pts = points(res, [dict(c=3.0), dict(c=6.0), dict(c=10.0)])
    assert np.isfinite(pts["tracking_rms_baseline"][0]).all()
    assert np.isnan(pts["tracking_rms_baseline"][1]).all()  # the non-adaptive controller diverges at c = 6
    assert int(pts["regime"][2]) == 4  # the adaptive one too, at c = 10 (the edge of its working region)
