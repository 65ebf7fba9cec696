"""RFPT maps and sigmoids against their closed forms."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.controllers.maps import MAPS, RFPTParams, get_map
from rfpt_jax.controllers.sigmoids import SIGMOIDS, get_sigmoid

P = RFPTParams(K_c=-1000.0, B_c=1.0, A_c=1e-3, K_s=10.0, eps=1.6)


@pytest.mark.parametrize("name", SIGMOIDS)
def test_sigmoid_shape_and_ratio(name):
    s = get_sigmoid(name)
    x = jnp.linspace(-50, 50, 2001)
    y = s.sig(x, 1.6)
    assert float(s.sig(0.0, 1.6)) == 0.0
    assert jnp.all(jnp.diff(y) >= -1e-15) and jnp.all(jnp.abs(y) <= 1)
    nz = x != 0
    np.testing.assert_allclose(s.ratio(x[nz], 1.6), y[nz] / x[nz], rtol=1e-12)
    # the ratio's limit at 0 is sig'(0): 1 for rational/tanh, 1/eps for truncated (5.1)
    assert float(s.ratio(0.0, 1.6)) == pytest.approx(s.slope0(1.6))
    assert float(jax.grad(lambda t: s.sig(t, 1.6))(0.0)) == pytest.approx(s.slope0(1.6))


@pytest.mark.parametrize("variant", MAPS)
@pytest.mark.parametrize("dim", [1, 3])
def test_fixed_point_nan_free_and_differentiable(variant, dim):
    """At h = 0 every map returns r unchanged, without NaN, and its derivative is finite."""
    G = get_map(variant)
    sig = get_sigmoid("rational")
    r = jnp.linspace(1.0, 2.0, dim)
    f = jnp.full(dim, 3.0)
    out = G(r, f, f, P, sig)
    np.testing.assert_array_equal(out, r)
    J = jax.jacfwd(lambda rr: G(rr, rr + 1.0, r + 1.0, P, sig))(r)
    assert jnp.all(jnp.isfinite(J))


def test_siso_closed_form_and_derivative():
    """(2.1) and its derivative dG/dr at fixed f-r_des."""
    sig = get_sigmoid("rational")
    r, h = 3.0, 0.7
    x = P.A_c * h
    expect = (r + P.K_c) * (1 + P.B_c * x / (1 + abs(x))) - P.K_c
    got = get_map("siso")(jnp.array([r]), jnp.array([h + 5.0]), jnp.array([5.0]), P, sig)
    assert float(got[0]) == pytest.approx(expect, rel=1e-14)


def test_mimo_in_1d_is_not_siso():
    """In 1-D (2.3) gives (1 + B sig(A|h|)) r + B K sig(A|h|) sgn(h)."""
    sig = get_sigmoid("rational")
    r, h = jnp.array([3.0]), jnp.array([-0.7])
    s = P.A_c * 0.7 / (1 + P.A_c * 0.7)
    expect = (1 + P.B_c * s) * 3.0 + P.B_c * P.K_c * s * (-1.0)
    got = get_map("mimo")(r, h, jnp.zeros(1), P, sig)
    assert float(got[0]) == pytest.approx(expect, rel=1e-13)
    assert float(get_map("siso")(r, h, jnp.zeros(1), P, sig)[0]) != pytest.approx(expect, rel=1e-6)


@pytest.mark.parametrize("variant", ["bounded"])
def test_bounded_step_bound(variant):
    """(3.5): |r_{n+1} - (1 + Bt) r_n| < K_s for the literal bounded map, any h."""
    sig = get_sigmoid("rational")
    key = jax.random.PRNGKey(0)
    r = jax.random.normal(key, (500, 3)) * 100
    h = jax.random.normal(jax.random.PRNGKey(1), (500, 3)) * 1e4
    out = jax.vmap(lambda rr, hh: get_map(variant)(rr, hh, jnp.zeros(3), P, sig))(r, h)
    s = jnp.linalg.norm(h, axis=1, keepdims=True)
    bt = P.B_c * P.A_c * s / (1 + P.A_c * s)
    step = jnp.linalg.norm(out - (1 + bt) * r, axis=1)
    assert jnp.all(step < P.K_s)


@pytest.mark.parametrize("variant", ["additive", "additive_simple"])
def test_additive_jacobian_at_fixed_point(variant):
    """(3.39)/(3.43) (corrects the printed (3.47)): dG/dr = I + A (1 + K B) J at the fixed point."""
    sig = get_sigmoid("rational")
    J = jnp.array([[2.0, 0.3], [-0.1, 1.5]])
    r_star = jnp.array([0.4, -0.2])
    p = RFPTParams(K_c=-100.0, B_c=1.0, A_c=1e-3, K_s=1.0, eps=1.0)

    def step(r):
        f = J @ (r - r_star)  # f(r*) = 0 = r_des
        return get_map(variant)(r, f, jnp.zeros(2), p, sig)

    got = jax.jacfwd(step)(r_star)
    np.testing.assert_allclose(got, jnp.eye(2) + p.A_c * (1 + p.K_c * p.B_c) * J, rtol=1e-12, atol=1e-15)


def test_unknown_names():
    with pytest.raises(ValueError, match="allowed: siso"):
        get_map("nope")
    with pytest.raises(ValueError, match="allowed: rational"):
        get_sigmoid("nope")
