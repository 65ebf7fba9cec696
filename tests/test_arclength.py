"""Pseudo-arclength continuation on curves known in closed form (a circle, a parabola fold)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.bifurcation.arclength import END_CODE, ArclengthSettings, continue_curve, locate_event


def circle(u, radius):
    return jnp.array([u[0] ** 2 + u[1] ** 2 - radius**2])


def circle_tests(u, tangent, jac, radius):
    return jnp.array([u[1], tangent[1]])  # crosses y = 0; a fold in the "parameter" u[1]


SETTINGS = ArclengthSettings(ds0=0.05, ds_max=0.2, max_steps=400)


@jax.jit
def _circle_path(u_start, radius):
    return continue_curve(circle, u_start, radius, settings=SETTINGS, tests=circle_tests)


def test_circle_closes_on_itself_with_every_point_on_it():
    path = _circle_path(jnp.array([2.05, 0.0]), 2.0)
    n = int(path.count)
    assert int(path.end) == END_CODE["closed"]
    u = np.asarray(path.u[:n])
    np.testing.assert_allclose(np.hypot(u[:, 0], u[:, 1]), 2.0, rtol=0, atol=1e-12)
    # went once around: the polar angle covers the whole circle
    angles = np.unwrap(np.arctan2(u[:, 1], u[:, 0]))
    assert abs(angles[-1] - angles[0]) > 2 * np.pi - 0.25
    assert 2 * np.pi * 2.0 / 0.2 < n < 400


@pytest.mark.slow
def test_bounds_end_the_curve_just_beyond_them():
    path = jax.jit(
        lambda u_start: continue_curve(
            circle, u_start, 1.0, settings=SETTINGS, lower=jnp.array([-jnp.inf, -0.5]), upper=jnp.array([jnp.inf, 0.5])
        )
    )(jnp.array([1.0, 0.0]))
    n = int(path.count)
    assert int(path.end) == END_CODE["bounds"]
    assert path.u[n - 1, 1] > 0.5 and path.u[n - 2, 1] <= 0.5


@pytest.mark.slow
def test_event_on_the_circle_located_to_1e_10():
    path = _circle_path(jnp.array([1.0, 0.1]), 1.5)
    n = int(path.count)
    tests = np.asarray(path.tests[:n])
    k = int(np.nonzero(np.sign(tests[1:, 0]) != np.sign(tests[:-1, 0]))[0][0])
    event = jax.jit(lambda a, b: locate_event(circle, circle_tests, 0, a, b, 1.5, settings=SETTINGS))(
        path.u[k], path.u[k + 1]
    )
    assert bool(event.converged)
    assert abs(float(event.u[1])) < 1e-10 and abs(abs(float(event.u[0])) - 1.5) < 1e-10
    # the fold in u[1] (the tangent's u[1] component changes sign) at the top or the bottom
    k = int(np.nonzero(np.sign(tests[1:, 1]) != np.sign(tests[:-1, 1]))[0][0])
    fold = locate_event(circle, circle_tests, 1, path.u[k], path.u[k + 1], 1.5, settings=SETTINGS)
    assert abs(float(fold.u[0])) < 1e-10 and abs(abs(float(fold.u[1])) - 1.5) < 1e-10


def test_nan_from_the_system_is_an_end_reason():
    def nan_right(u, _):
        return jnp.array([jnp.where(u[0] > 0.5, jnp.nan, u[1] - u[0] ** 2)])

    path = continue_curve(nan_right, jnp.array([0.0, 0.0]), None, settings=SETTINGS, t0=jnp.array([1.0, 0.0]))
    assert int(path.end) in (END_CODE["nonfinite"], END_CODE["newton_failed"])
    n = int(path.count)
    assert np.all(np.asarray(path.u[:n, 0]) <= 0.5) and n > 3


@pytest.mark.slow
def test_vmap_over_starts_and_args_equals_one_by_one():
    starts = jnp.array([[1.0, 0.0], [2.1, 0.0], [0.0, 3.0]])
    radii = jnp.array([1.0, 2.0, 3.0])
    batch = jax.vmap(_circle_path)(starts, radii)
    for i in range(3):
        one = _circle_path(starts[i], radii[i])
        assert int(one.count) == int(batch.count[i]) and int(one.end) == int(batch.end[i])
        np.testing.assert_allclose(np.asarray(batch.u[i]), np.asarray(one.u), rtol=0, atol=1e-12)
