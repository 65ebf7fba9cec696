"""Wheeled mobile robot with DC motors (thesis 6.2): physics with the corrected load sign,
kappa-free least-squares allocation, order-reduced non-adaptive tracking."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.plants import wmr_dc
from tests.cl_helpers import point, resolved

P = {k: jnp.asarray(v) for k, v in wmr_dc.build(wmr_dc.Config())[1].items()}
PLANT = wmr_dc.build(wmr_dc.Config())[0]


def test_effective_inertia_positive_only_with_corrected_load_sign():
    J = np.asarray(PLANT.effective_inertia(P))
    assert np.linalg.eigvalsh(J).min() > 0
    A = np.asarray(wmr_dc.wheel_torque_matrix(P["M"], P["I"], P["r"], P["D"]))
    printed = float(P["Th"] * P["nu"]) * np.eye(2) - A / float(P["nu"])  # "+ Qext/nu" taken literally
    assert np.linalg.eigvalsh(printed).max() < 0
    # free coasting: friction and back-EMF only dissipate (open loop with U = 0 is stable)
    Jac = np.asarray(jax.jacfwd(lambda s: PLANT.dynamics(s, jnp.zeros(2), P))(jnp.zeros(7)))
    ev = np.linalg.eigvals(Jac[3:, 3:])
    assert ev.real.max() < 0


@pytest.mark.parametrize("kappa", [0.1, 1.0, 10.0])
def test_least_squares_allocation_is_kappa_free(kappa):
    rng = np.random.default_rng(0)
    for _ in range(5):
        s = jnp.asarray(np.concatenate([rng.normal(size=3), rng.normal(size=2) * 5, np.zeros(2)]))
        X2 = jnp.asarray(rng.normal(size=3))
        th, w = float(s[2]), np.asarray(s[3:5])
        r, D = 0.1, 1.0
        # X'' = J q'' + c (6.5): minimise (x''-.)^2 + (y''-.)^2 + kappa (th''-.)^2 numerically
        Jm = np.array([[r / 2 * np.cos(th)] * 2, [r / 2 * np.sin(th)] * 2, [r / (2 * D), -r / (2 * D)]])
        vs, om = r / 2 * w.sum(), r / (2 * D) * (w[0] - w[1])
        c = np.array([-vs * np.sin(th) * om, vs * np.cos(th) * om, 0.0])
        Wt = np.diag([1.0, 1.0, kappa])
        q = np.linalg.solve(Jm.T @ Wt @ Jm, Jm.T @ Wt @ (np.asarray(X2) - c))
        np.testing.assert_allclose(PLANT.allocate(s, X2, P), q, rtol=1e-9, atol=1e-9)
        # the realized X'' maps back to the realized wheel accelerations exactly
        sd = PLANT.dynamics(s.at[5:].set(jnp.array([0.3, -0.2])), jnp.zeros(2), P)
        f = PLANT.response(s, sd, P)
        np.testing.assert_allclose(PLANT.allocate(s, f, P), sd[3:5], rtol=1e-9, atol=1e-9)


def test_order_reduced_non_adaptive_controller_tracks_the_slalom():
    r = resolved("configs/wmr_dc.yaml", "simulation.duration=6.0", "simulation.transient=3.0", "traces=[]", "grid={}")
    o = point(r)
    assert np.all(o["tracking_rms_baseline"] < 0.1), o["tracking_rms_baseline"]
