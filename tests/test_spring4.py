"""4th-order SISO plant through a spring (thesis 6.3.1) with the polynomial differentiator."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from tests.cl_helpers import point, resolved, trace

SHORT = ("simulation.duration=2.5", "simulation.transient=1.0", "traces=[]", "grid={}")


@pytest.fixture(scope="module")
def res():
    return resolved("configs/spring4.yaml", *SHORT)


def test_open_loop_poles_and_df_dr(res):
    plant, p = res.plant, {k: jnp.asarray(v) for k, v in res.base.items()}
    J = np.asarray(jax.jacfwd(lambda x: plant.dynamics(x, jnp.zeros(1), p))(jnp.zeros(4)))
    np.testing.assert_allclose(np.linalg.eigvals(J).real, -1.0, atol=2e-3)  # (s + Omega)^4, stable
    x = jnp.array([0.1, -0.2, 0.3, 0.4])
    dfdr = jax.grad(lambda r: plant.response(x, plant.dynamics(x, plant.control(x, jnp.stack([r]), p), p), p)[0])(1.0)
    assert float(dfdr) == pytest.approx(3.0)
    assert 1 - 1e-10 * 1e9 * float(dfdr) == pytest.approx(0.7)


def test_adaptive_beats_non_adaptive_with_estimated_derivatives(res):
    assert res.plant.sensor == "polynomial"
    o = point(res)
    assert o["regime"] in (0, 1) and o["diverged_at"] == -1
    assert o["tracking_rms"][0] * 5 < o["tracking_rms_baseline"][0], (o["tracking_rms"], o["tracking_rms_baseline"])
    assert abs(o["deformation_slope"] - 0.7) < 0.02
    tr = trace(res)
    late = tr["t"] > 1.0
    # Fig 6.41: desired ~ realized q'''', the deformed value differs
    gap_fr = np.abs(tr["f"][late, 0] - tr["r_des"][late, 0]).mean()
    gap_rd = np.abs(tr["r"][late, 0] - tr["r_des"][late, 0]).mean()
    assert gap_fr * 5 < gap_rd


def test_perfect_model_exact_sensor_realizes_the_kinematic_block():
    r = resolved(
        "configs/spring4.yaml",
        *SHORT,
        "plant.sensor=exact",
        "plant.m_hat=1.0",
        "plant.Omega_mod=1.0",
        "simulation.substeps=4",
    )
    tr = trace(r)
    np.testing.assert_allclose(tr["f"][:, 0], tr["r"][:, 0], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(tr["u_recalculated"], tr["u_exerted"], rtol=1e-9, atol=1e-6)
    e = tr["y_nominal"][:, 0] - tr["y"][:, 0]
    assert np.abs(e[tr["t"] > 1.0]).max() < 1e-3  # only the Euler/ZOH discretisation remains
    base = trace(r)["y_baseline"][:, 0]
    assert np.abs((tr["y_nominal"][:, 0] - base)[tr["t"] > 1.0]).max() < 1e-3


def test_result_file_with_traces_loads(tmp_path):
    """A closed-loop result (with its ``traces`` group) reads back with ``load_result``."""
    from rfpt_jax.io.storage import load_result
    from rfpt_jax.sweep.runner import sweep_to_file

    r = resolved(
        "configs/spring4.yaml",
        "simulation.duration=0.2",
        "simulation.transient=0.1",
        "grid={A_c: [1.0e-10, 2.0e-10]}",
        "traces=[{A_c: 1.0e-10}]",
    )
    out = tmp_path / "s4.h5"
    sweep_to_file(r, out, force=True)
    res = load_result(out)
    assert res.data["regime"].shape == (2,) and "traces" not in res.data
