"""Caster-supported cart with an offset mass centre and DC motors (thesis 6.4):
Newton-Euler check of the offset-CoM model, the least-squares allocation (6.56)-(6.58), the exact
order-reduced model, and the order-reduced adaptive tracking of the axle midpoint."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.plants import caster_cart, wmr_dc
from tests.cl_helpers import resolved
from tests.plant_checks import points, prescribed_error

CFG = "configs/caster_cart.yaml"
PLANT, P0 = caster_cart.build(caster_cart.Config())
P = {k: jnp.asarray(v) for k, v in P0.items()}


def world_check(s, qdd, p):
    """Newton-Euler in the world frame, independent of the body-frame model: the mass centre
    ``p_c = R + V(qv) S0`` (6.27) accelerates by ``M p_c'' = F e_f + N e_l`` (traction along the
    heading, a lateral constraint force at the axle) and ``I_c qv'' = tau + moment of (F, N) about
    the mass centre``, with the motors' wheel torques ``T = nu (Qe - b nu q' - Th nu q'')`` (6.36).
    Returns the residuals of the heading and the moment equations."""
    s, qdd = np.asarray(s), np.asarray(qdd)
    r, D, nu = float(p["r"]), float(p["D"]), float(p["nu"])
    qv, w, Qe = s[0], s[3:5], s[5:7]
    v, om = r * w.sum() / 2, -(r / D) * (w[0] - w[1]) / 2
    acc, om_d = r * qdd.sum() / 2, -(r / D) * (qdd[0] - qdd[1]) / 2
    e_f, e_l = np.array([np.sin(qv), -np.cos(qv)]), np.array([np.cos(qv), np.sin(qv)])
    S0 = np.array([float(p["S1"]), float(p["S2"])])
    V = lambda a: np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # noqa: E731
    Vd = lambda a: np.array([[-np.sin(a), -np.cos(a)], [np.cos(a), -np.sin(a)]])  # noqa: E731
    R_dd = acc * e_f + v * om * e_l  # (6.41): d/dt (v e_f), e_f' = om e_l
    pc_dd = R_dd + Vd(qv) @ S0 * om_d - V(qv) @ S0 * om * om
    T = nu * (Qe - float(p["b"]) * nu * w - float(p["Th"]) * nu * qdd)
    F, tau = T.sum() / r, D * (T[1] - T[0]) / r
    M, I_c = float(p["M"]), float(p["Th11"] + p["Th22"])
    N = M * pc_dd @ e_l
    arm = -(V(qv) @ S0)  # axle midpoint relative to the mass centre
    force = F * e_f + N * e_l
    moment = arm[0] * force[1] - arm[1] * force[0]
    return M * pc_dd @ e_f - F, I_c * om_d - (tau + moment)


def test_offset_mass_centre_dynamics_newton_euler_and_positive_inertia():
    rng = np.random.default_rng(1)
    accel, inertia = jax.jit(PLANT.wheel_accelerations), jax.jit(PLANT.inertia)
    for _ in range(5):
        s = jnp.asarray(np.concatenate([rng.normal(size=3), rng.normal(size=2) * 5, rng.normal(size=2) * 0.5]))
        res = world_check(s, accel(s, P), P)
        np.testing.assert_allclose(res, 0.0, atol=1e-9)
        A = np.asarray(inertia(s, P))
        np.testing.assert_allclose(A, A.T, atol=1e-15)
        assert np.linalg.eigvalsh(A).min() > 0
    # with the mass centre on the axle the cart reduces to (6.9) (the wmr_dc matrix, any yaw sign)
    p0 = dict(P, S1=jnp.asarray(0.0), S2=jnp.asarray(0.0))
    np.testing.assert_allclose(
        PLANT.inertia(jnp.zeros(7), p0),
        wmr_dc.wheel_torque_matrix(P["M"], P["Th11"] + P["Th22"], P["r"], P["D"]),
        rtol=1e-12,
    )
    # free coasting (U = 0): friction, back-EMF and the coils only dissipate
    J = np.asarray(jax.jit(jax.jacfwd(lambda x: PLANT.dynamics(x, jnp.zeros(2), P)))(jnp.zeros(7)))
    assert np.linalg.eigvals(J[3:, 3:]).real.max() < 0


@pytest.mark.parametrize("k2,k3", [(1.0, 1.0), (0.3, 2.0)])
def test_least_squares_allocation_6_56(k2, k3):
    """(6.49) minimised numerically (kappa1 cancels, kappa2/kappa3 matter); the realized
    ``xi''`` maps back to the realized wheel accelerations for any weights."""
    p = dict(P, kappa2=jnp.asarray(k2), kappa3=jnp.asarray(k3))
    rng = np.random.default_rng(0)
    r, D = 0.1, 1.0
    for _ in range(4):
        s = jnp.asarray(np.concatenate([rng.normal(size=3), rng.normal(size=2) * 5, rng.normal(size=2)]))
        X2 = rng.normal(size=3)
        qv, w = float(s[0]), np.asarray(s[3:5])
        v, om = r * w.sum() / 2, -(r / D) * (w[0] - w[1]) / 2
        Jm = np.array([[-r / (2 * D), r / (2 * D)], [r / 2 * np.sin(qv)] * 2, [-r / 2 * np.cos(qv)] * 2])
        c = np.array([0.0, v * np.cos(qv) * om, v * np.sin(qv) * om])
        for k1 in (0.5, 5.0):
            Wt = np.diag([k1, k2, k3])
            q = np.linalg.solve(Jm.T @ Wt @ Jm, Jm.T @ Wt @ (X2 - c))
            np.testing.assert_allclose(PLANT.allocate(s, jnp.asarray(X2), p), q, rtol=1e-9, atol=1e-9)
        sd = PLANT.dynamics(s, jnp.array([3.0, -2.0]), p)
        np.testing.assert_allclose(PLANT.allocate(s, PLANT.response(s, sd, p), p), sd[3:5], rtol=1e-9, atol=1e-9)


def test_exact_order_reduced_model_realizes_the_desired_accelerations():
    """With the exact parameters in the model and the coil at its steady state (``Qe' = 0``, the
    assumption behind (6.37)) the realized wheel accelerations are the commanded ones; in closed
    loop with a fast coil the along-heading error follows (6.44), ``(Lam + d/dt)^2 e = 0``."""
    exact = {f"{k}_hat": P[k] for k in ("M", "Th11", "Th22", "S1", "S2", "b", "R", "K")}
    p = dict(P, **exact)
    rng = np.random.default_rng(2)
    s = jnp.asarray(np.concatenate([rng.normal(size=3), rng.normal(size=2) * 5, np.zeros(2)]))
    qdd = jnp.array([1.5, -0.7])
    U = PLANT.control_d(s, qdd, p)
    Qe_ss = (p["K"] * U - p["K"] ** 2 * p["nu"] * s[3:5]) / p["R"]  # Qe' = 0
    np.testing.assert_allclose(PLANT.wheel_accelerations(s.at[5:7].set(Qe_ss), p), qdd, rtol=1e-9)

    over = [f"plant.{k}={float(v)}" for k, v in exact.items()]
    res = resolved(
        CFG,
        *over,
        "plant.L=0.001",
        "simulation.substeps=4",
        "simulation.duration=2.0",
        "simulation.transient=0.5",
        "plant.pose0=[1.5707963267948966, 0.05, 0.0]",
        "kinematics.nominal=[{constant: 1.5707963267948966}, {constant: 0.0}, {constant: 0.0}]",
        "traces=[]",
        "grid={}",
    )
    tr = {k: np.asarray(v) for k, v in jax.jit(lambda q: res.problem().trace(q, False))(res.base).items()}
    e = tr["y_nominal"] - tr["y"]
    ref = prescribed_error(2, 3.0, [-0.05, 0.0], tr["t"], rho=2)  # R1 starts 5 cm ahead along the heading
    assert np.max(np.abs(e[:, 1] - ref)) < 0.02 * 0.05
    assert np.max(np.abs(e[:, [0, 2]])) < 1e-4  # no rotation, no lateral motion


def test_order_reduced_adaptive_tracking_of_the_axle_midpoint():
    """6.4: the 2nd-order adaptive controller tracks the axle midpoint (not the mass centre) of the
    3rd-order cart. Measured (8 s; qv, R1, R2): with a coil of L/R = 0.1 s (L = 0.1 H) errors 35x,
    30x, 8x smaller at voltages of ~17 V RMS; with the printed L = 0.5 H (L/R = 0.5 s) the same A_c loses
    the cart, and A_c = 1e-3 tracks only through deformed accelerations of the order of K_c,
    i.e. voltages of ~1e5 V (not reproduced in a physical sense)."""
    res = resolved(CFG, "simulation.duration=8.0", "simulation.transient=2.0", "traces=[]", "grid={}")
    o = points(res, [dict(L=0.1, A_c=1e-6), dict(L=0.5, A_c=1e-6), dict(L=0.5, A_c=1e-3)])
    fast_coil = o["tracking_rms_baseline"][0] / o["tracking_rms"][0]
    assert o["regime"][0] == 0 and np.all(fast_coil > 5), fast_coil
    assert o["control_rms"][0] < 50  # volts
    assert np.all(o["tracking_rms"][1] > 100 * o["tracking_rms_baseline"][1])  # printed coil: lost
    assert np.all(o["tracking_rms"][2] < o["tracking_rms_baseline"][2]) and o["control_rms"][2] > 1e4
