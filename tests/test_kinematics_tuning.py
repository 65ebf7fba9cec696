"""Kinematic block (binomial prescriptions, nominal trajectories) and the A_c tuning rules."""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.controllers import tuning
from rfpt_jax.controllers.kinematics import (
    NominalSpec,
    binomial_gains,
    desired_response,
    prescription_order,
    prescription_orders,
)


def test_binomial_gains_match_thesis_prescriptions():
    L = 10.0
    assert binomial_gains(3, L) == [L**3, 3 * L**2, 3 * L]  # (3.4): Lam^3 Int e + 3 Lam^2 e + 3 Lam e'
    assert binomial_gains(2, L) == [L**2, 2 * L]  # PD of 4.3
    assert binomial_gains(5, L) == [L**5, 5 * L**4, 10 * L**3, 10 * L**2, 5 * L]  # (6.17)
    assert [prescription_order(f, 2) for f in ("pid", "pd", "p")] == [3, 2, 1]
    with pytest.raises(ValueError):
        prescription_order("pid", 2, order=4)


def test_desired_response_pid_formula():
    errs = jnp.array([[0.3, 0.2, -0.1]])  # Int e, e, e'
    L = 10.0
    got = desired_response(errs, jnp.array([1.5]), L, 3)
    np.testing.assert_allclose(got, [1.5 + L**3 * 0.3 + 3 * L**2 * 0.2 + 3 * L * -0.1])
    got = desired_response(errs, jnp.array([1.5]), L, 2)  # PD ignores the integral
    np.testing.assert_allclose(got, [1.5 + L**2 * 0.2 + 2 * L * -0.1])


def test_nominal_derivatives_are_consistent():
    spec = NominalSpec.make(
        constant=0.1, sines=[(0.5, 2.0, 0.3)], knots=[0, 1, 3, 4], values=[0, 1, -0.5, 0.2], tau=0.4
    )
    t = jnp.linspace(0.0013, 5.0, 500)  # away from the knots (the acceleration jumps at the end knot)
    vals = jax.vmap(lambda s: jnp.stack(spec.derivatives(s, 2)))(t)
    for k in range(2):  # each derivative is the time derivative of the previous one
        auto = jax.vmap(jax.grad(lambda s: spec.derivatives(s, 2)[k]))(t)
        np.testing.assert_allclose(vals[:, k + 1], auto, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(spec.derivatives(jnp.asarray(0.0), 2), [0.0, 0.0, 0.0], atol=1e-12)  # smooth start
    plain = NominalSpec.make(knots=[0, 1, 3, 4], values=[0, 1, -0.5, 0.2])
    got = [float(plain.derivatives(jnp.asarray(x), 1)[0]) for x in (0.0, 1.0, 3.0, 4.0, 6.0)]
    np.testing.assert_allclose(got, [0, 1, -0.5, 0.2, 0.2], atol=1e-12)  # through the knots, held after
    assert float(plain.derivatives(jnp.asarray(4.0), 1)[1]) == pytest.approx(0.0, abs=1e-12)  # clamped


P = dict(tuning.TUNING_DEFAULTS, A_c=1e-7)


def test_precursor_rule_4_5():
    s = tuning.init(P, 2, jnp.float64)
    z = jnp.zeros(2)
    # steadily growing signal: F > F_thr -> A_c += dt v_plus per cycle, capped at 10 A_c_ini
    for n in range(200):
        s, _ = tuning.update("precursor", s, z + n * jnp.array([1.0, 0.5]), P, 1e-3, True)
    assert float(s.A_c) == pytest.approx(1e-6)
    # alternating signal: F < 0 -> fast decrease, c_v times the rate, floor 0.1 A_c_ini
    s2 = s._replace(z_prev=jnp.array([1.0, 1.0]), dz_prev=jnp.array([2.0, 2.0]), F_hat=jnp.asarray(0.0))
    for n in range(2):
        s2, F = tuning.update("precursor", s2, jnp.array([1.0, 1.0]) * (-1.0) ** (n + 1), P, 1e-3, True)
        assert float(F) == -8.0 and float(s2.F_hat) < 0
    assert float(s2.A_c) == pytest.approx(1e-6 - 2 * 3e-7)
    off, _ = tuning.update("precursor", s, z, P, 1e-3, False)  # before switch-on A_c is held
    assert float(off.A_c) == float(s.A_c)


def test_emerging_rule_4_9_and_fixed():
    p = dict(P, A_c=5e-3, A_c_max_ratio=2.0)
    s = tuning.init(p, 1, jnp.float64)
    for n in range(20):  # fast monotone variation: B > B_thr after the first products -> + dA_c
        s, _ = tuning.update("emerging", s, jnp.array([0.5 * n]), p, 1e-3, True)
    assert float(s.A_c) > 5e-3
    s_q = tuning.init(p, 1, jnp.float64)
    s_q, _ = tuning.update("emerging", s_q, jnp.array([0.0]), p, 1e-3, True)  # quiet: B = 0 <= B_thr
    assert float(s_q.A_c) == pytest.approx(5e-3 - 3e-6)
    s_f, _ = tuning.update("fixed", s, jnp.array([9.0]), p, 1e-3, True)
    assert float(s_f.A_c) == 5e-3


def test_desired_response_per_output_orders():
    """Output 0: rho = 2, n = 3 ((6.3) for u); output 1: rho = 1, n = 2 ((6.3) for w: the columns
    beyond rho_1 = 1 are ignored)."""
    errs = jnp.array([[0.3, 0.2, -0.1], [0.05, -0.4, 123.0]])  # Int e, e, e' (e' of output 1: unused)
    L = 12.0
    got = desired_response(errs, jnp.array([1.5, -0.7]), L, (3, 2), (2, 1))
    np.testing.assert_allclose(
        got, [1.5 + L**3 * 0.3 + 3 * L**2 * 0.2 + 3 * L * -0.1, -0.7 + L**2 * 0.05 + 2 * L * -0.4]
    )
    assert prescription_orders("pid", (2, 1)) == (3, 2) and prescription_orders("pd", (2, 1)) == (2, 1)
    assert prescription_orders("pid", (2, 1), [3, 1]) == (3, 1)
    with pytest.raises(ValueError, match="1..2"):
        prescription_orders("pid", (2, 1), [3, 3])
    with pytest.raises(ValueError, match="2 outputs"):
        prescription_orders("pid", (2, 1), [3])


@dataclass(frozen=True)
class MixedChain:
    """``q'' = u_0`` (response ``q''``, rho 2) and ``y' = u_1`` (response ``y'``, rho 1): an exact
    inverse model, so the closed loop realizes the kinematic block exactly (up to Euler/ZOH)."""

    n_x = 3
    n_out = 2
    n_u = 2
    order = 2
    orders = (2, 1)
    output_names = ("q", "y")
    input_names = ("input_a", "input_b")
    param_names = ()

    def initial_state(self, p, dtype):
        return jnp.asarray([0.2, -0.3, 0.1], dtype)  # q, q', y

    def dynamics(self, x, u, p):
        return jnp.stack([x[1], u[0], u[1]])

    def outputs(self, x, p):
        return jnp.stack([jnp.stack([x[0], x[1]]), jnp.stack([x[2], 0.0 * x[2]])])

    def response(self, x, xdot, p):
        return jnp.stack([xdot[1], xdot[2]])

    def control(self, x, r, p):
        return r

    def is_valid(self, x, p):
        return jnp.asarray(True)


@pytest.mark.parametrize("order", [(3, 2), (2, 1)])
def test_per_output_orders_follow_their_closed_form_error_dynamics(order):
    """``(Lam + d/dt)^(n_i) e_i^(rho_i - n_i) = 0`` per output, e.g. (6.3): ``u`` third order on
    ``Int e``, ``w`` second order on ``Int e``; closed forms of the companion systems."""
    from rfpt_jax.controllers.kinematics import Nominal
    from rfpt_jax.engine.closedloop import ClosedLoop
    from tests.plant_checks import check_perfect_model

    nominal = Nominal((NominalSpec.make(sines=[(0.1, 1.0, 0.0)]), NominalSpec.make(constant=0.05)))
    cl = ClosedLoop(MixedChain(), nominal, variant="mimo", order=order, cycles=10)
    p = dict(tuning.TUNING_DEFAULTS, K_c=-1e3, B_c=1.0, A_c=1e-3, K_s=1.0, eps=1.0, Lam=6.0, adapt_on=0.0)
    worst = check_perfect_model(cl, p, t_end=1.5, rel=0.02)
    assert worst < 0.02
    # the integral is carried only where the prescription uses it (n_i = rho_i + 1)
    assert cl._uses_integral() == tuple(n == r + 1 for n, r in zip(order, (2, 1)))
