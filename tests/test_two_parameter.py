"""Two-parameter curves of LP, PD and NS points and their codimension-2 points, against closed forms.

Every located point is confirmed independently: the multipliers of a central finite-difference
Jacobian of the map (NumPy), or the closed form. Each curve call compiles its own programs
(about 15-20 s of CPU here), so the default suite runs two maps and the rest is ``slow``.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest  # noqa: F401  (slow marks below)

from rfpt_jax.bifurcation.arclength import ArclengthSettings
from rfpt_jax.bifurcation.two_parameter import curve_system, start_args, two_parameter_curves

SETTINGS = ArclengthSettings(max_steps=120, ds_max=0.1)


def henon(x, p):
    """Henon map ``x' = 1 - a x^2 + y, y' = b x``."""
    return jnp.stack([1.0 - p["a"] * x[0] ** 2 + x[1], p["b"] * x[0]])


def fold_flip(x, p):
    """``x' = x + a - x^2 + y, y' = y (x - 1 - b)``: fixed points ``(+-sqrt a, 0)``, upper
    triangular Jacobian with multipliers ``1 - 2x`` and ``x - 1 - b``. LP curve ``a = 0``; PD curve
    (second multiplier -1) ``a = b^2`` (``x = b``). They meet at the fold-flip ``(a, b) = (0, 0)``
    (multipliers 1, -1); on the LP curve the second multiplier ``-1 - b`` is 1 at ``b = -2`` (R1),
    on the PD curve the first ``1 - 2b`` is -1 at ``b = 1`` (R2); the coupling ``y`` makes both
    double multipliers Jordan blocks."""
    return jnp.stack([x[0] + p["a"] - x[0] ** 2 + x[1], x[1] * (x[0] - 1.0 - p["b"])])


def delayed_logistic(x, p):
    """``x' = r x (1 - y) + s y, y' = x`` (``s = 0``: the delayed logistic map).

    Fixed point ``x = y = 1 - (1 - s) / r``; Jacobian ``[[r (1 - x), s - r x], [1, 0]]`` with trace
    ``r (1 - x) = 1 - s`` and determinant ``r x - s = r - 1``. The NS curve (determinant 1) is
    the line ``r = 2``, with ``kappa = cos theta = (1 - s) / 2`` along it: ``theta = pi/3`` at
    ``s = 0`` (the delayed logistic map's NS), R4 (``theta = pi/2``) at ``s = 1``, R3
    (``theta = 2 pi / 3``) at ``s = 2``, R2 (double -1) at ``s = 3``, R1 (double 1) at ``s = -1``.
    """
    return jnp.stack([p["r"] * x[0] * (1.0 - x[1]) + p["s"] * x[1], x[0]])


def cusp(x, p):
    """``x' = x + a + b x - x^3``: fixed points ``a + b x - x^3 = 0``, fold where ``b = 3 x^2``, so
    the LP curve is ``a = -2 x^3``, ``27 a^2 = 4 b^3``, with the cusp (``F'' = -6x = 0``) at 0."""
    return x + p["a"] + p["b"] * x - x**3


def generalised_flip(x, p):
    """``x' = -(1 + a) x + b x^3 + x^5``: fixed point 0 with multiplier ``-(1 + a)``, so the PD
    curve is ``a = 0``; its flip coefficient ``c = 1/6 F''' = b`` vanishes at the GPD ``(0, 0)``."""
    return -(1.0 + p["a"]) * x + p["b"] * x**3 + x**5


def chenciner(x, p):
    """The NS normal form ``z' = e^{i w} z (1 + mu + b |z|^2 + |z|^4)`` in real coordinates
    (``w = 1``): fixed point 0 with multipliers ``(1 + mu) e^{+-i}``, NS curve ``mu = 0``; the
    cubic coefficient ``e^{i w} b`` gives ``d = Re(e^{-i w} e^{i w} b) |q|^2 ~ b``: the Chenciner point is
    ``(mu, b) = (0, 0)``."""
    r2 = x[0] ** 2 + x[1] ** 2
    f = 1.0 + p["mu"] + p["b"] * r2 + r2 * r2
    c, s = jnp.cos(1.0), jnp.sin(1.0)
    return jnp.stack([f * (c * x[0] - s * x[1]), f * (s * x[0] + c * x[1])])


@functools.cache
def _thesis_41():
    from rfpt_jax.config.schema import parse_config
    from tests.helpers import THESIS_41

    resolved = parse_config(THESIS_41)
    return resolved.problem, resolved.base


def rfpt_map(x, p):
    """The thesis 4.1 RFPT map ``r -> G(r, f(r), r_des)`` (``MapIteration.map_fn``)."""
    return _thesis_41()[0].map_fn(p)(x)


def rfpt_values(**changes):
    """Every parameter of the thesis 4.1 map (the config's values, with ``changes``)."""
    return {**_thesis_41()[1], **changes}


def fd_multipliers(F, x, params, period=1, h=1e-6):
    """Eigenvalues of the central finite-difference Jacobian of ``F^period`` (NumPy), sorted by
    decreasing modulus: the independent check of a located point."""

    def G(y):
        for _ in range(period):
            y = np.asarray(F(jnp.asarray(y), params))
        return y

    x = np.asarray(x, float)
    J = np.column_stack([(G(x + h * e) - G(x - h * e)) / (2 * h) for e in np.eye(x.size)])
    mu = np.linalg.eigvals(J)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def the(curve, label):
    points = [p for p in curve.special if p.label == label]
    assert len(points) == 1, [p.label for p in curve.special]
    return points[0]


def henon_fixed_point(a, b):
    x = (-(1 - b) + np.sqrt((1 - b) ** 2 + 4 * a)) / (2 * a)
    return np.array([x, b * x])


# -- defining systems on known points (no continuation) ---------------------------------------


def test_defining_systems_vanish_exactly_on_the_closed_form_curves():
    """The minimally augmented systems are zero on the closed-form curves and not off them:
    Henon LP ``a = -(1-b)^2/4`` (fixed point ``x = 2/(1-b)``), Henon PD ``a = 3(1-b)^2/4``
    (``x = 2/(3(1-b))``), and the NS line ``r = 2`` of the generalised delayed logistic map with
    ``kappa = (1-s)/2``; and a plain Newton iteration on the square system (``b`` held) lands on
    the closed form from a perturbed start."""
    b = 0.3
    cases = [
        ("LP", henon, ("a", "b"), -((1 - b) ** 2) / 4, b, 2 / (1 - b), None),
        ("PD", henon, ("a", "b"), 3 * (1 - b) ** 2 / 4, b, 2 / (3 * (1 - b)), None),
    ]
    for kind, F, names, a, b, x, _ in cases:
        system = curve_system(kind, F, names, names, 1, 2)
        u = jnp.array([x, b * x, a, b])
        args = jax.jit(functools.partial(start_args, system))(u, jnp.array([a, b]))
        residual = jax.jit(system.residual)
        jacobian = jax.jit(jax.jacfwd(system.residual))
        assert np.max(np.abs(np.asarray(residual(u, args)))) < 1e-13
        off = u.at[2].add(0.05)
        assert abs(float(residual(off, args)[-1])) > 1e-3
        # Newton on (x, y, a) with b held, from a perturbed start
        v = off.at[0].add(0.02)
        for _ in range(8):
            J = np.asarray(jacobian(v, args))[:, :3]
            v = v.at[:3].add(-np.linalg.solve(J, np.asarray(residual(v, args))))
        np.testing.assert_allclose(np.asarray(v)[:3], [x, b * x, a], atol=1e-12)
    system = curve_system("NS", delayed_logistic, ("r", "s"), ("r", "s"), 1, 2)
    residual = jax.jit(system.residual)
    for s in (0.0, 1.5):
        x = (1 + s) / 2
        u = jnp.array([x, x, (1 - s) / 2, 2.0, s])
        args = jax.jit(functools.partial(start_args, system))(u, jnp.array([2.0, s]))
        assert np.max(np.abs(np.asarray(residual(u, args)))) < 1e-13
        assert np.max(np.abs(np.asarray(residual(u.at[3].add(0.05), args))[2:])) > 1e-3


# -- curves against closed forms --------------------------------------------------------------


def test_henon_flip_curve_and_its_strong_resonance():
    """Henon PD curve of fixed points: ``a = 3 (1 - b)^2 / 4`` to 1e-10 along the whole curve
    (start near it at ``a = 0.3``, ``b = 0.3``: the fixed point is first continued along ``a`` to
    its flip at 0.3675). On it the second multiplier is ``-1 / (-1) * (-b) = b`` (``det = -b``), so
    ``b = -1`` is the R2 point (double -1) at ``a = 3``; the curve ends at the bounds.

    The LP and PD curves also meet at ``(a, b) = (0, 1)`` (multipliers +1 and -1, ``det = -1``), but
    there the fixed point is at infinity (``x = 2 / (3 (1 - b))``): no continuation reaches it, and
    the curve runs to its bound on ``x``'s growth instead (here ``b <= 0.9``)."""
    b = 0.3
    curves = two_parameter_curves(
        henon,
        "PD",
        ("a", "b"),
        {"a": 0.3, "b": b},
        henon_fixed_point(0.3, b),
        bounds={"a": (-1.0, 4.0), "b": (-1.5, 0.9)},
        settings=SETTINGS,
    )
    (curve,) = curves
    assert curve.type == "PD" and curve.along == ("a", "b") and curve.ends == ("bounds", "bounds")
    a, bb = curve.params["a"], curve.params["b"]
    assert a.max() > 3.99 and bb.max() > 0.89  # the bounds a <= 4 (b = -1.309) and b <= 0.9
    np.testing.assert_allclose(a, 3 * (1 - bb) ** 2 / 4, rtol=0, atol=1e-10)
    np.testing.assert_allclose(curve.x[:, 0], 2 / (3 * (1 - bb)), atol=1e-10)
    r2 = the(curve, "R2")
    assert abs(r2.params["a"] - 3.0) < 1e-8 and abs(r2.params["b"] + 1.0) < 1e-8
    np.testing.assert_allclose(fd_multipliers(henon, r2.x, r2.params), [-1, -1], atol=1e-4)  # a Jordan block
    assert {p.label for p in curve.special} == {"R2"}


def test_rfpt_flip_curves_are_the_hyperbolas_of_the_closed_form():
    """The thesis 4.1 map (affine plant ``f = a r + b``, SISO RFPT, rational sigmoid, ``B_c = 1``):
    ``G'(r*) = 1 + (r* + K_c) A_c s'(0) a (1 + Lam)`` with ``s'(0) = 1`` and ``r* = 4``, so the
    flip curve is ``A_c (1 + Lam) a |r* + K_c| = 2`` for ``K_c < -r*``: a hyperbola in
    ``(K_c, A_c)``. Three starts (``K_c = -20, -12, -6``) in one vmapped call, each first continued
    along ``A_c`` to its flip (``A_c = 2 / (1.9 |4 + K_c|)``)."""
    K = np.array([-20.0, -12.0, -6.0])
    params = rfpt_values(K_c=K, A_c=0.8 / (1.9 * np.abs(4 + K)))
    curves = two_parameter_curves(
        rfpt_map,
        "PD",
        ("A_c", "K_c"),
        params,
        np.array([4.0]),
        bounds={"K_c": (-20.5, -4.5), "A_c": (0.0, 10.0)},
        settings=SETTINGS._replace(ds_max=0.5),
    )
    assert len(curves) == 3
    for curve in curves:
        A, Kc = curve.params["A_c"], curve.params["K_c"]
        assert curve.ends == ("bounds", "bounds") and Kc.min() < -20.4 and Kc.max() > -4.6
        np.testing.assert_allclose(A * 1.9 * np.abs(4 + Kc), 2.0, rtol=1e-10)
        np.testing.assert_allclose(curve.x[:, 0], 4.0, atol=1e-12)
        np.testing.assert_allclose(curve.multipliers[:, 0].real, -1.0, atol=1e-10)
