"""3-DoF cart + beam + hamper MRAC (thesis 3.1.3-3.1.4): perfect model, precise
tracking under noise, recalculated ~ reference forces, non-chaotic forces, seeded noise."""

from dataclasses import replace

import numpy as np
import pytest

from tests.cl_helpers import resolved, trace
from tests.plant_checks import Perfect, check_perfect_model, points

SHORT = ("simulation.duration=2.0", "simulation.transient=1.0", "grid={}", "traces=[]")


@pytest.fixture(scope="module")
def res():
    return resolved("configs/cartbeam3dof.yaml", *SHORT)


def test_perfect_model_gives_pid_error_dynamics(res):
    r0 = resolved("configs/cartbeam3dof.yaml", *SHORT, "plant.q0=[0.1,-0.2,0.05]", "plant.noise=0.0")
    prob = replace(r0.problem(), plant=Perfect(r0.plant))
    check_perfect_model(prob, dict(r0.base, A_c=1.0 / 7000.0), t_end=1.0)


def test_precise_tracking_and_mrac_illusion_under_noise(res):
    out = {k: v[0] for k, v in points(res, [{}]).items()}
    ad, base = out["tracking_rms"], out["tracking_rms_baseline"]
    assert np.all(ad < base / 10), (ad, base)  # measured 17-136x on 2 s (40-100x on 10 s), noise 0.1
    # curbed chaos: not chaotic by the engine's criterion (exponent < lyap_tol / dt = 10/s); the 1 s window
    # of this test gives +4.5/s (not yet converged), the 10 s run of cartbeam3dof.yaml -4.3/s
    assert int(out["regime"]) != 3 and float(out["lyapunov"]) < 10.0 and out["diverged_at"] == -1
    tr = trace(res)
    on = tr["t"] >= 1.0
    rec = np.abs(tr["u_recalculated"] - tr["u_desired"])[on].mean(axis=0)
    exe = np.abs(tr["u_exerted"] - tr["u_desired"])[on].mean(axis=0)
    assert np.all(rec < 0.4 * exe), (rec, exe)  # thesis 3.1.3: recalculated ~ reference (measured 0.19-0.29 x exerted)
    # force fluctuation: second difference small against the force level (no chaotic force pattern)
    Q = tr["u_exerted"][on]
    # measured 5-13 % with noise 0.1 (the noise drives it; 0.4 % without noise)
    assert np.all(np.sqrt(np.mean(np.diff(Q, 2, axis=0) ** 2, axis=0)) < 0.2 * np.sqrt(np.mean(Q**2, axis=0)))


def test_noise_keyed_by_seed_and_grid_index():
    res = resolved(
        "configs/cartbeam3dof.yaml", "simulation.duration=0.3", "simulation.transient=0.1", "grid={}", "traces=[]"
    )
    a, b, c, quiet = points(res, [dict(_index=3), dict(_index=3), dict(_index=4), dict(noise=0.0)])[
        "response_error_rms"
    ]
    assert a == b and a != c
    assert quiet < 0.2 * a  # the noise dominates the response error
