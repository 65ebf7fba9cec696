"""Two point masses and a directional spring (thesis 6.3.2)."""

import jax.numpy as jnp
import numpy as np

from rfpt_jax.plants import twomass
from tests.cl_helpers import point, resolved, trace

SHORT = ("simulation.duration=2.5", "simulation.transient=1.0", "traces=[]", "grid={}")
EXACT = (
    "plant.b=0.0",
    "plant.b_hat=0.0",
    "plant.m_x_hat=3.0",
    "plant.m_y_hat=1.0",
    "plant.k_hat=100.0",
    "plant.L0_hat=1.0",
    "plant.g_hat=9.81",
)


def test_static_equilibrium_and_action_reaction():
    plant, p = twomass.build(twomass.Config())
    p = {k: jnp.asarray(v) for k, v in p.items()}
    s0 = plant.initial_state(p, jnp.float64)
    F_hold = jnp.array([0.0, 0.0, (p["m_x"] + p["m_y"]) * p["g"]])
    np.testing.assert_allclose(plant.dynamics(s0, F_hold, p)[6:], 0.0, atol=1e-12)  # at rest
    s = s0.at[6:].set(jnp.array([0.1, -0.2, 0.3, -0.4, 0.5, 0.2])).at[3].add(0.3)
    sd = plant.dynamics(s, jnp.array([1.0, 2.0, 3.0]), p)
    total = p["m_x"] * sd[6:9] + p["m_y"] * sd[9:12]  # internal forces cancel (Newton III)
    np.testing.assert_allclose(total, jnp.array([1.0, 2.0, 3.0 - (p["m_x"] + p["m_y"]) * p["g"]]), atol=1e-12)


def test_adaptive_tracks_better():
    r = resolved("configs/twomass.yaml", *SHORT)
    o = point(r)
    assert o["diverged_at"] == -1
    assert np.all(o["tracking_rms"] * 10 < o["tracking_rms_baseline"]), (o["tracking_rms"], o["tracking_rms_baseline"])
    tr = trace(r)
    late = tr["t"] >= 1.0

    def fluct(u):
        return np.sqrt(np.mean(np.sum((u[2:] - 2 * u[1:-1] + u[:-2]) ** 2, axis=1)))

    # our reading shows no hectic force fluctuations in either run (not reproduced: see README)
    scale = np.sqrt(np.mean(np.sum(tr["u_exerted"][late] ** 2, axis=1)))
    assert fluct(tr["u_exerted"][late]) < 1e-5 * scale and fluct(tr["u_exerted_baseline"][late]) < 1e-5 * scale
    # Fig 6.44: non-adaptive deformed = desired; adaptive: they separate, simulated ~ desired
    sep = np.abs(tr["r"] - tr["r_des"])[late].mean()
    miss = np.abs(tr["f"] - tr["r_des"])[late].mean()
    assert miss * 10 < sep


def test_perfect_model_tracks_without_adaptation():
    o = point(resolved("configs/twomass.yaml", *SHORT, *EXACT))
    assert np.all(o["tracking_rms_baseline"] < 5e-5)  # only the differentiator and Euler remain
    assert o["response_error_rms_baseline"] < 1e-3
