"""Lyapunov exponents and period detection of the generic rollout against known maps."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.engine.orbit import rollout


def logistic(mu):
    return lambda x: mu * x * (1.0 - x)


def test_logistic_r4_exponent_is_ln2():
    """The logistic map at mu = 4 has largest exponent ln 2 (ChaosTools' reference value)."""
    orbit = jax.jit(lambda x0: rollout(logistic(4.0), x0, steps=60000, tail=50000))(jnp.array([0.3]))
    assert float(orbit.lyapunov) == pytest.approx(np.log(2.0), abs=0.01)
    assert int(orbit.period) == 0


@pytest.mark.parametrize("mu,period", [(3.2, 2), (3.5, 4), (2.8, 1)])
def test_logistic_stable_cycles(mu, period):
    """Stable cycles have negative exponents and the right period (2-cycle at 3.2, 4-cycle at 3.5)."""
    orbit = jax.jit(lambda x0: rollout(logistic(mu), x0, steps=4000, tail=1000))(jnp.array([0.3]))
    assert float(orbit.lyapunov) < -0.05
    assert int(orbit.period) == period


def test_exponent_of_linear_map_is_log_spectral_radius():
    """For x -> M x the largest exponent is log of the largest eigenvalue modulus."""
    M = jnp.array([[0.5, 0.2], [-0.1, 0.8]])
    orbit = rollout(lambda x: M @ x, jnp.array([1.0, 1.0]), steps=500, tail=400, bound=1e300)
    assert float(orbit.lyapunov) == pytest.approx(np.log(np.max(np.abs(np.linalg.eigvals(M)))), abs=1e-6)


def test_divergence_is_frozen_not_nan():
    """x -> 3x exceeds the bound: frozen at the step it happened, no NaN anywhere but lyapunov."""
    orbit = rollout(lambda x: 3.0 * x, jnp.array([1.0]), steps=100, tail=50, bound=1e6)
    assert bool(orbit.final.frozen)
    assert int(orbit.final.diverged_at) == 13  # 3**13 > 1e6 > 3**12
    assert np.all(np.isfinite(orbit.window))
    assert np.isnan(float(orbit.lyapunov))


def test_nan_from_step_is_frozen():
    """A step that produces NaN (sqrt of a negative number) is treated as divergence."""
    orbit = rollout(lambda x: jnp.sqrt(x - 2.0), jnp.array([1.0]), steps=10, tail=5)
    assert int(orbit.final.diverged_at) == 1
    assert float(orbit.final.x[0]) == 1.0
