"""Aeroelastic wing section (thesis 6.1.1): physical sanity of the corrected parameters,
MRAC illusion and damping of the flap swinging."""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.plants import wing
from tests.cl_helpers import point, resolved, trace

SHORT = ("simulation.duration=3.0", "simulation.transient=1.0", "traces=[]", "grid={}")


def linear_max_real(U):
    plant, p = wing.build(wing.Config(U=U))
    p = {k: jnp.asarray(v) for k, v in p.items()}
    J = jax.jacfwd(lambda x: plant.dynamics(x, jnp.zeros(1), p))(jnp.zeros(6))
    return float(np.linalg.eigvals(np.asarray(J)).real.max())


def test_corrected_parameters_are_physical():
    plant, p = wing.build(wing.Config())
    for alpha in (-0.5, 0.0, 0.5):
        M = np.asarray(plant.mass_matrix(jnp.array([0.0, alpha, 0.1]), p))
        np.testing.assert_allclose(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
    assert np.sqrt(p["k_bs"] / p["I_b"]) == pytest.approx(27.7, abs=0.1)  # servo, not 3e-4 rad/s
    assert 0.5 < p["c_bs"] / (2 * np.sqrt(p["k_bs"] * p["I_b"])) < 1.0  # damping ratio 0.75
    assert linear_max_real(5.0) < 0 and linear_max_real(10.0) < 0 < linear_max_real(14.1)  # flutter
    x = jnp.array([0.01, 0.05, 0.02, 0.1, -0.2, 0.3])
    dfdr = jax.grad(lambda r: plant.response(x, plant.dynamics(x, plant.control(x, jnp.stack([r]), p), p), p)[0])(1.0)
    assert float(dfdr) == pytest.approx(0.8, abs=1e-3)


@pytest.fixture(scope="module")
def mrac():
    return resolved("configs/wing.yaml", *SHORT)


def test_mrac_pid_damps_swinging_and_keeps_the_illusion(mrac):
    o = point(mrac)
    assert o["regime"] in (0, 1) and o["diverged_at"] == -1
    assert o["tracking_rms"][0] * 5 < o["tracking_rms_baseline"][0]
    tr = trace(mrac)
    late = tr["t"] >= 1.0
    rec = np.abs(tr["u_recalculated"] - tr["u_desired"])[late].mean()
    exe = np.abs(tr["u_exerted"] - tr["u_desired"])[late].mean()
    assert rec * 4 < exe, (rec, exe)  # Fig 6.8: recalculated ~ desired, exerted differs
    e = (tr["y_nominal"] - tr["y"])[late, 0]
    assert abs(e.mean()) < 0.1 * e.std() + 1e-5  # centred on 0


@pytest.mark.slow
def test_plain_rfpt_pi_damps_the_swinging():
    o = point(resolved("configs/wing_pi.yaml", *SHORT))
    assert o["diverged_at"] == -1 and o["tracking_rms"][0] * 3 < o["tracking_rms_baseline"][0]


@pytest.mark.slow
def test_mrac_pi_non_adaptive_unstable_adaptive_damped():
    r = resolved("configs/wing_pi.yaml", *SHORT, "plant.I_b_ratio=2.0", "plant.c_ratio=1.1", "controller.A_c=5e-7")
    o = point(r)
    assert o["diverged_at"] == -1 and o["tracking_rms"][0] < 0.05
    assert not np.isfinite(o["tracking_rms_baseline"][0]) or o["tracking_rms_baseline"][0] > 10 * o["tracking_rms"][0]


@dataclass(frozen=True)
class PerfectWing(wing.Wing):
    """The controller inverts the exact flap acceleration (all three rows of (6.1))."""

    def inverse_model(self, q, qd, r, p):
        a0 = self.accelerations(q, qd, jnp.zeros(1), p)[2]
        g = self.accelerations(q, qd, jnp.ones(1), p)[2] - a0
        return jnp.stack([(r[0] - a0) / g])


def test_perfect_model_realizes_the_desired_flap_acceleration(mrac):
    from rfpt_jax.sweep.traces import compute_trace

    prob = mrac.problem()
    prob = type(prob)(**{**prob.__dict__, "plant": PerfectWing(q0=prob.plant.q0, qd0=prob.plant.qd0), "cycles": 1500})
    tr = compute_trace(prob, mrac.base)
    np.testing.assert_allclose(tr["f"], tr["r"], rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(tr["f_baseline"], tr["r_des_baseline"], rtol=1e-8, atol=1e-8)
    e = (tr["y_nominal"] - tr["y_baseline"])[:, 0]
    assert np.abs(e[500:]).max() < 2e-3  # (Lam + d/dt)^3 Int e = 0 up to Euler/ZOH
