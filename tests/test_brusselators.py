"""Brusselators (thesis 3.2.3-3.2.8): perfect models, the
truncated PID, the input-coupled inverse, the fractional kinematic block."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.controllers.kinematics import fractional_coefficients
from tests.cl_helpers import resolved, trace
from tests.plant_checks import check_perfect_model, points

PERFECT_K = ("plant.k1_model=1.0", "plant.k2_model=1.0", "plant.k3_model=1.0", "plant.k4_model=1.0")


def nominal(H):
    return (
        f"kinematics.nominal=[{{constant: 1.0, sines: [{{amplitude: {H}, omega: 3.0}}]}}, "
        f"{{constant: 1.0, sines: [{{amplitude: {H}, omega: 3.0, phase: 1.5707963267948966}}]}}]"
    )


def test_voting_grids():
    for cfg, K in (("configs/brusselator.yaml", 600.0), ("configs/brusselator_cstr.yaml", 225.0)):
        A = resolved(cfg, "grid={}", "traces=[]").cfg.tuning.A_grid
        np.testing.assert_allclose(np.asarray(A) * K, 10 ** np.arange(-2, 1, 0.5), rtol=2e-4)


def test_dosing_perfect_model_gives_pid_error_dynamics():
    res = resolved(
        "configs/brusselator.yaml",
        "grid={}",
        "traces=[]",
        "tuning.rule=fixed",
        "simulation.adapt_on=0.0",
        "plant.x0=[1.0,1.0,1.0,1.05]",
        *PERFECT_K,
    )  # starts near the nominal: no truncated inflow
    check_perfect_model(res.problem(), dict(res.base, A_c=1.0 / 600.0), t_end=1.5, rel=0.08)  # ZOH 10 ms: O(Lam dt)


def test_truncated_pid_fails_large_amplitude_adaptive_improves_small():
    big = trace(resolved("configs/brusselator.yaml", "grid={}", "traces=[]", "simulation.duration=8.0", nominal(0.5)))
    on = big["t"] >= 6.0
    err = np.sqrt(np.mean((big["y_nominal"] - big["y_baseline"])[on] ** 2, axis=0))
    assert np.all(err > 0.3), err  # measured ~1 mole/L: "completely unapplicable"
    assert np.all(np.mean(big["u_exerted_baseline"][on] <= 0, axis=0) > 0.5)  # long u = 0 sessions (97-100 %)
    small = {
        k: v[0]
        for k, v in points(
            resolved("configs/brusselator.yaml", "grid={}", "traces=[]", "simulation.duration=10.0"), [{}]
        ).items()
    }
    base, ad = small["tracking_rms_baseline"], small["tracking_rms"]
    assert np.all(base < 3e-3), base  # the truncated PID works for H = 0.05 (measured 1e-3)
    assert np.all(ad < base / 3), (ad, base)  # adaptive from 5 s (measured ~13x on 15 s)


@pytest.fixture(scope="module")
def cstr():
    return resolved("configs/brusselator_cstr.yaml", "grid={}", "traces=[]")


def test_cstr_coupling_affine(cstr):
    pl, p = cstr.plant, {k: jnp.asarray(v) for k, v in cstr.base.items()}
    x = jnp.array([0.6, 0.1, 0.5, 0.2, 0.0, 0.0])
    f = lambda W: pl.model_response(x, W, p)  # noqa: E731
    comb = lambda W: x[3] * f(W)[0] - x[2] * f(W)[1]  # noqa: E731
    H, HX = jax.jit(lambda W: (jax.hessian(comb)(W), jax.hessian(lambda w: f(w)[0])(W)))(jnp.array([0.05, 0.02]))
    np.testing.assert_allclose(H, 0.0, atol=1e-12)  # Y X'' - X Y'' is affine in (W_A, W_B)
    np.testing.assert_allclose(HX, 2 * x[2] / p["V"] ** 2, rtol=1e-12)  # X'' itself has X S^2 / V^2


def test_cstr_perfect_model_gives_pid_error_dynamics():
    args = (
        "configs/brusselator_cstr.yaml",
        "grid={}",
        "traces=[]",
        "tuning.rule=fixed",
        "simulation.adapt_on=0.0",
        "simulation.duration=6.0",
        "simulation.transient=0.0",
        "plant.x0=[0.5,0.1,0.45,0.22]",
        *PERFECT_K,
    )
    W0 = trace(resolved(*args))["u_exerted"][0]  # hold the first inflows from before t = 0: no jump of X', Y'
    res = resolved(*args, f"plant.W0=[{W0[0]},{W0[1]}]")
    # 12 %: the kinematic block sees X', Y' with the previous cycle's inflows; every inflow change shifts
    # the error derivative by X dS/V (measured 9.5 %; 24 % with the jump from W = 0 at t = 0)
    check_perfect_model(res.problem(), dict(res.base, A_c=1.0 / 225.0), t_end=6.0, rel=0.12)


def test_cstr_real_nonnegative_inflows_and_adaptive_improvement(cstr):
    pl, p = cstr.plant, {k: np.float64(v) for k, v in cstr.base.items()}
    tr = trace(cstr)
    disc = jax.vmap(lambda x, r: pl.discriminant(x, r, p))(tr["state"], tr["r"])
    assert float(disc.min()) > 0  # real roots of (3.22) throughout (measured min 2.40, at t = 27.8 s)
    assert tr["u_exerted"].min() >= 0 and tr["u_exerted_baseline"].min() >= 0
    on = tr["t"] >= 5.0
    e_ad = np.sqrt(np.mean((tr["y_nominal"] - tr["y"])[on] ** 2, axis=0))
    e_b = np.sqrt(np.mean((tr["y_nominal"] - tr["y_baseline"])[on] ** 2, axis=0))
    assert np.all(e_b < 0.02), e_b  # the non-adaptive PID is stable
    assert np.all(e_ad < 0.9 * e_b), (e_ad, e_b)  # measured X 16 %, Y 39 % smaller rms error (30 s)
    des_real = np.sqrt(np.mean((tr["f"] - tr["r_des"])[on] ** 2, axis=0))
    des_req = np.sqrt(np.mean((tr["r"] - tr["r_des"])[on] ** 2, axis=0))
    assert np.all(des_real < 0.1 * des_req)  # Fig 3.33: desired ~ realized, both far from required


def test_fractional_coefficients():
    np.testing.assert_allclose(
        fractional_coefficients(0.8, 6), [1, -0.8, -0.08, -0.032, -0.0176, -0.011264], rtol=1e-12
    )
    np.testing.assert_allclose(fractional_coefficients(1.0, 3), [1, -1, 0], atol=1e-15)


@pytest.mark.parametrize("dt", [0.08, pytest.param(0.05, marks=pytest.mark.slow)])
def test_fractional_block_usable_at_both_sampling_times(dt):
    res = resolved(
        "configs/brusselator_fractional.yaml",
        "grid={}",
        "traces=[]",
        "simulation.duration=12.0",
        f"simulation.dt={dt}",
        f"simulation.substeps={int(round(dt / 1e-3))}",
    )
    out = {k: v[0] for k, v in points(res, [{}]).items()}
    assert out["diverged_at"] == -1
    assert np.all(out["tracking_rms"] < 0.01), out["tracking_rms"]  # see README: X ~5e-3, Y ~1e-3
    assert np.all(out["tracking_rms"] < out["tracking_rms_baseline"])
