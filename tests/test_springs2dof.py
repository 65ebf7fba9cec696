"""2-DoF nonlinear springs (thesis 3.1.1-3.1.2, 5.1.2): response Jacobian, perfect
model, voting in the non-convergent regime, K_s limitation, truncated sigmoid."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from tests.cl_helpers import resolved, trace
from tests.plant_checks import Perfect, check_perfect_model, jump_rms, points

SHORT = ("simulation.duration=3.0", "simulation.transient=1.0", "grid={}", "traces=[]")


def test_response_jacobian_is_diag_2_4_3():
    res = resolved("configs/springs2dof.yaml", *SHORT)
    pl, p = res.plant, {k: jnp.asarray(v) for k, v in res.base.items()}
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = jnp.asarray(rng.normal([2.0, 3.9, 0, 0], 0.5))
        J = jax.jacfwd(lambda r: pl.response(x, pl.dynamics(x, pl.control(x, r, p), p), p))(jnp.zeros(2))
        np.testing.assert_allclose(J, np.diag([2.0, 4.0 / 3.0]), rtol=1e-12, atol=1e-12)


def test_perfect_model_gives_pid_error_dynamics():
    res = resolved("configs/springs2dof.yaml", *SHORT, "plant.q0=[1.9,4.0]", "tuning.rule=fixed")
    prob = replace(res.problem(), plant=Perfect(res.plant), vote_grid=())
    check_perfect_model(prob, dict(res.base, A_c=1e-6), t_end=1.0)  # A_c K_c df/dr = 1: deadbeat deformation


@pytest.fixture(scope="module")
def runs():
    """Voting runs on the thesis grid and on the grid shifted up by 10^1.5, unbounded and K_s = 15."""
    u = resolved("configs/springs2dof.yaml", *SHORT)
    b = resolved("configs/springs2dof_bounded.yaml", *SHORT)
    return u, b


def test_nonconvergent_regime_is_chaotic_but_tracks(runs):
    u, _ = runs
    out = {k: v[0] for k, v in points(u, [{}]).items()}
    # thesis 3.1.1: chaotic control signal (positive exponent), acceptable tracking
    assert int(out["regime"]) == 3 and float(out["lyapunov"]) > 5.0, out["lyapunov"]  # measured ~22/s (10 s)
    assert np.all(out["tracking_rms"] < 5e-3), out["tracking_rms"]  # measured 0.8 / 2.2 mm (nominal +-0.4 m)
    assert np.isnan(out["tracking_rms_baseline"]).all()  # the rough model alone (PID) diverges
    tr = trace(u)
    jumps = jump_rms(tr["r"][tr["t"] >= 1.0])
    assert jumps[0] > 2.5 * jumps[1], jumps  # 3.1.2: chattering concentrates in q1''Req (measured 3.9x; 5.3x on 10 s)
    w = tr["weights"][tr["t"] >= 1.0]
    assert np.all(w.mean(axis=0) > 0.1)  # every grid value takes part in the vote


def test_bounded_map_curbs_chaos_on_shifted_grid(runs):
    """At the thesis grid |B~ K_c| ~ 0.05 << K_s = 15: the bound is inactive (same numbers). With
    the grid shifted to A_c = 1e-5 the unbounded loop diverges, K_s = 15 keeps it bounded and
    non-chaotic (negative exponent)."""
    u, b = runs
    o_u = {k: v[0] for k, v in points(u, [dict(A_c=1e-5)]).items()}
    o_b = {k: v[0] for k, v in points(b, [dict(A_c=1e-5)]).items()}
    assert int(o_u["regime"]) == 4
    assert int(o_b["regime"]) in (1, 2) and float(o_b["lyapunov"]) < 0, o_b["lyapunov"]
    assert np.all(o_b["tracking_rms"] < 5e-3)


def test_truncated_sigmoid_smoother_weights_less_precise():
    """5.1.2: eps = 1 ~ rational; eps = 2.4 gives much smoother voting weights at a small cost in
    precision (measured on 3 s: weight jumps 0.13 -> 1e-4 per cycle, q1 error 0.8 -> 3.4 mm)."""
    b = resolved("configs/springs2dof_bounded.yaml", *SHORT)
    t = resolved("configs/springs2dof_truncated.yaml", *SHORT)
    tr_b = trace(b)
    tr_1, tr_24 = trace(t, eps=1.0), trace(t, eps=2.4)
    on = tr_b["t"] >= 1.0
    dw = [float(np.linalg.norm(jump_rms(tr["weights"][on]))) for tr in (tr_b, tr_1, tr_24)]
    assert abs(dw[1] - dw[0]) < 0.2 * dw[0] and dw[2] < 0.01 * dw[0], dw
    err = [np.sqrt(np.mean((tr["y_nominal"] - tr["y"])[on] ** 2, axis=0)) for tr in (tr_b, tr_1, tr_24)]
    assert np.all(err[2] > err[0]) and np.all(err[2] < 10e-3), err  # less precise, still tracks
