"""Two-parameter curves of LP, PD and NS points and their codimension-2 points, against closed forms.

Every located point is confirmed independently: the multipliers of a central finite-difference
Jacobian of the map (NumPy), or the closed form. Each curve call compiles its own programs
(about 15-20 s of CPU here), so the default suite runs two maps and the rest is ``slow``.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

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
        special=False,
    )
    assert len(curves) == 3
    for curve in curves:
        A, Kc = curve.params["A_c"], curve.params["K_c"]
        assert curve.ends == ("bounds", "bounds") and Kc.min() < -20.4 and Kc.max() > -4.6
        np.testing.assert_allclose(A * 1.9 * np.abs(4 + Kc), 2.0, rtol=1e-10)
        np.testing.assert_allclose(curve.x[:, 0], 4.0, atol=1e-12)
        np.testing.assert_allclose(curve.multipliers[:, 0].real, -1.0, atol=1e-10)


# -- slow: one compilation per map and curve type ------------------------------------------------


@pytest.mark.slow
def test_henon_fold_curve_and_its_strong_resonance():
    """Henon LP curve of fixed points ``a = -(1 - b)^2 / 4`` to 1e-10; the second multiplier is
    ``det / 1 = -b``, so R1 (double 1, a Jordan block) is at ``b = -1``, ``a = -1``."""
    b = 0.3
    a0 = -0.1  # fixed points exist for a > -(1-b)^2/4 = -0.1225; the fold is reached along a
    (curve,) = two_parameter_curves(
        henon,
        "LP",
        ("a", "b"),
        {"a": a0, "b": b},
        henon_fixed_point(a0, b),
        bounds={"a": (-2.0, 1.0), "b": (-1.5, 0.9)},
        settings=SETTINGS,
    )
    a, bb = curve.params["a"], curve.params["b"]
    assert bb.min() < -1.3 and bb.max() > 0.8  # toward b = 1 the fixed point x = 2/(1-b) runs off
    np.testing.assert_allclose(a, -((1 - bb) ** 2) / 4, atol=1e-10)
    r1 = the(curve, "R1")
    assert abs(r1.params["a"] + 1.0) < 1e-8 and abs(r1.params["b"] + 1.0) < 1e-8
    np.testing.assert_allclose(fd_multipliers(henon, r1.x, r1.params), [1, 1], atol=1e-4)
    assert {p.label for p in curve.special} == {"R1"}


@pytest.mark.slow
def test_fold_flip_point_where_the_fold_and_flip_curves_meet():
    """:func:`fold_flip`: the LP curve ``a = 0`` carries LPPD at ``b = 0`` and R1 at ``b = -2``;
    the PD curve ``a = b^2`` carries LPPD at ``b = 0`` and R2 at ``b = 1`` (closed forms in the
    map's docstring), each confirmed by finite-difference multipliers."""
    bounds = {"a": (-1.0, 2.0), "b": (-2.5, 1.4)}
    (lp,) = two_parameter_curves(
        fold_flip, "LP", ("a", "b"), {"a": 0.1, "b": -0.5}, [np.sqrt(0.1), 0.0], bounds=bounds, settings=SETTINGS
    )
    np.testing.assert_allclose(lp.params["a"], 0.0, atol=1e-10)
    assert lp.params["b"].min() < -2.4 and lp.params["b"].max() > 1.3
    lppd, r1 = the(lp, "LPPD"), the(lp, "R1")
    assert max(abs(lppd.params["a"]), abs(lppd.params["b"])) < 1e-8
    assert abs(r1.params["a"]) < 1e-8 and abs(r1.params["b"] + 2.0) < 1e-8
    np.testing.assert_allclose(np.sort(fd_multipliers(fold_flip, lppd.x, lppd.params).real), [-1, 1], atol=1e-6)
    np.testing.assert_allclose(fd_multipliers(fold_flip, r1.x, r1.params), [1, 1], atol=1e-4)
    (pd,) = two_parameter_curves(
        fold_flip, "PD", ("a", "b"), {"a": 0.2, "b": 0.3}, [np.sqrt(0.2), 0.0], bounds=bounds, settings=SETTINGS
    )
    b = pd.params["b"]
    np.testing.assert_allclose(pd.params["a"], b**2, atol=1e-10)
    np.testing.assert_allclose(pd.x[:, 0], b, atol=1e-10)
    lppd, r2 = the(pd, "LPPD"), the(pd, "R2")
    assert max(abs(lppd.params["a"]), abs(lppd.params["b"])) < 1e-8
    assert abs(r2.params["a"] - 1.0) < 1e-8 and abs(r2.params["b"] - 1.0) < 1e-8
    np.testing.assert_allclose(fd_multipliers(fold_flip, r2.x, r2.params), [-1, -1], atol=1e-4)


@pytest.mark.slow
def test_cusp_on_the_fold_curve():
    """:func:`cusp`: the LP curve is ``27 a^2 = 4 b^3`` (both branches through the origin) and
    its cusp is at the origin, where the fold coefficient ``F''/2 = -3x`` vanishes."""
    (curve,) = two_parameter_curves(
        cusp,
        "LP",
        ("a", "b"),
        {"a": 0.2, "b": 1.0},
        [1.0],
        bounds={"a": (-1.0, 1.0), "b": (-0.5, 1.5)},
        settings=SETTINGS,
    )
    a, b = curve.params["a"], curve.params["b"]
    np.testing.assert_allclose(27 * a**2, 4 * b**3, atol=1e-10)
    np.testing.assert_allclose(a, -2 * curve.x[:, 0] ** 3, atol=1e-10)
    assert a.min() < -0.35 and a.max() > 0.35  # both branches of the cusp
    cp = the(curve, "CP")
    assert cp.smooth and cp.one_sided is None and cp.coefficient is None
    assert max(abs(cp.params["a"]), abs(cp.params["b"]), abs(cp.x[0])) < 1e-8
    np.testing.assert_allclose(fd_multipliers(cusp, cp.x, cp.params), [1.0], atol=1e-8)


@pytest.mark.slow
def test_generalised_flip():
    """:func:`generalised_flip`: PD curve ``a = 0``; GPD where ``c = b`` changes sign, at ``b = 0``."""
    (curve,) = two_parameter_curves(
        generalised_flip,
        "PD",
        ("a", "b"),
        {"a": -0.3, "b": 0.5},
        [0.0],
        bounds={"a": (-1.0, 1.0), "b": (-1.0, 1.0)},
        settings=SETTINGS,
    )
    np.testing.assert_allclose(curve.params["a"], 0.0, atol=1e-12)
    assert curve.ends == ("bounds", "bounds") and curve.params["b"].min() < -0.99
    gpd = the(curve, "GPD")
    assert gpd.smooth
    assert abs(gpd.params["b"]) < 1e-8 and abs(gpd.params["a"]) < 1e-10
    np.testing.assert_allclose(fd_multipliers(generalised_flip, gpd.x, gpd.params), [-1.0], atol=1e-8)


@pytest.mark.slow
def test_chenciner_point_of_the_normal_form():
    """:func:`chenciner`: NS curve ``mu = 0`` with ``theta = 1`` throughout (no resonance); CH
    where the NS coefficient (``~ b``) changes sign, at ``b = 0``."""
    (curve,) = two_parameter_curves(
        chenciner,
        "NS",
        ("mu", "b"),
        {"mu": -0.2, "b": 0.5},
        [0.0, 0.0],
        bounds={"mu": (-1.0, 1.0), "b": (-1.0, 1.0)},
        settings=SETTINGS,
    )
    np.testing.assert_allclose(curve.params["mu"], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.angle(curve.multipliers[:, 0]) % np.pi, 1.0, atol=1e-10)
    ch = the(curve, "CH")
    assert ch.smooth
    assert abs(ch.params["b"]) < 1e-8
    mu = fd_multipliers(chenciner, ch.x, ch.params)
    np.testing.assert_allclose(np.abs(mu), 1.0, atol=1e-8)
    assert {p.label for p in curve.special} == {"CH"}


@pytest.mark.slow
def test_delayed_logistic_neimark_sacker_curve_and_its_resonances():
    """:func:`delayed_logistic`: from ``r = 1.8, s = 0`` the fixed point is continued along ``r``
    to its NS at ``r = 2`` (rotation ``pi/3``), then the NS curve ``r = 2`` is followed in ``s``:
    ``kappa = (1 - s)/2`` along it, R1 at ``s = -1``, R4 at ``s = 1``, R3 at ``s = 2``, R2 at
    ``s = 3`` (closed forms in the map's docstring), each confirmed by FD multipliers."""
    (curve,) = two_parameter_curves(
        delayed_logistic,
        "NS",
        ("r", "s"),
        {"r": 1.8, "s": 0.0},
        [1 - 1 / 1.8, 1 - 1 / 1.8],
        bounds={"r": (0.5, 3.0), "s": (-1.5, 3.5)},
        settings=SETTINGS,
    )
    r, s = curve.params["r"], curve.params["s"]
    np.testing.assert_allclose(r, 2.0, atol=1e-10)
    np.testing.assert_allclose(curve.x[:, 0], (1 + s) / 2, atol=1e-10)
    inside = np.abs(1 - s) < 2
    theta = np.abs(np.angle(curve.multipliers[inside, 0]))
    np.testing.assert_allclose(np.cos(theta), (1 - s[inside]) / 2, atol=1e-10)
    expected = {"R1": -1.0, "R4": 1.0, "R3": 2.0, "R2": 3.0}
    assert {p.label for p in curve.special} == set(expected)
    for label, s_at in expected.items():
        point = the(curve, label)
        assert abs(point.params["s"] - s_at) < 1e-8 and abs(point.params["r"] - 2.0) < 1e-8, label
        angle = {"R1": 0.0, "R4": np.pi / 2, "R3": 2 * np.pi / 3, "R2": np.pi}[label]
        mu = fd_multipliers(delayed_logistic, point.x, point.params)
        tol = 1e-3 if label in ("R1", "R2") else 1e-6  # a Jordan block splits FD eigenvalues by sqrt(error)
        np.testing.assert_allclose(np.sort(np.abs(np.angle(mu))), [angle, angle], atol=tol)


@pytest.mark.slow
def test_vmapped_curves_equal_one_by_one():
    """A batched call (the thesis 4.1 flip curves from four K_c) gives the same curves as four calls
    with one start each."""
    K = np.array([-20.0, -14.0, -9.0, -6.0])
    kw = dict(bounds={"K_c": (-20.5, -4.5), "A_c": (0.0, 10.0)}, settings=SETTINGS._replace(ds_max=0.5))
    together = two_parameter_curves(
        rfpt_map, "PD", ("A_c", "K_c"), rfpt_values(K_c=K, A_c=0.8 / (1.9 * np.abs(4 + K))), [4.0], **kw
    )
    for k, curve in zip(K, together):
        (alone,) = two_parameter_curves(
            rfpt_map, "PD", ("A_c", "K_c"), rfpt_values(K_c=k, A_c=0.8 / (1.9 * abs(4 + k))), [4.0], **kw
        )
        assert alone.ends == curve.ends and len(alone) == len(curve)
        for name in ("A_c", "K_c"):
            np.testing.assert_allclose(alone.params[name], curve.params[name], rtol=1e-12, atol=1e-12)
        assert [p.label for p in alone.special] == [p.label for p in curve.special]


@pytest.mark.slow
def test_henon_flip_curve_of_the_two_cycle():
    """Henon 2-cycles (multiple shooting, two segments): ``x1 + x2 = (1 - b)/a``,
    ``x1 x2 = ((1 - b)^2 - a)/a^2``; the monodromy has trace ``4 a^2 x1 x2 + 2 b`` and determinant
    ``b^2``, so its flip (``1 + trace + det = 0``) is the curve ``a = (1 - b)^2 + (1 + b)^2 / 4``
    (``a = 5/4`` at ``b = 0``, the quadratic map's second flip), and the other multiplier
    ``-b^2`` is -1 at ``b = -1``: R2 at ``(a, b) = (4, -1)``."""
    a0, b = 0.8, 0.3
    S, P = (1 - b) / a0, ((1 - b) ** 2 - a0) / a0**2
    x1, x2 = np.roots([1.0, -S, P])
    (curve,) = two_parameter_curves(
        henon,
        "PD",
        ("a", "b"),
        {"a": a0, "b": b},
        [x1, b * x2],
        period=2,
        bounds={"a": (0.0, 5.0), "b": (-1.2, 0.9)},
        settings=SETTINGS,
    )
    assert curve.period == 2 and curve.params["b"].min() < -1.1
    a, bb = curve.params["a"], curve.params["b"]
    np.testing.assert_allclose(a, (1 - bb) ** 2 + (1 + bb) ** 2 / 4, atol=1e-10)
    r2 = the(curve, "R2")
    assert abs(r2.params["a"] - 4.0) < 1e-8 and abs(r2.params["b"] + 1.0) < 1e-8 and r2.period == 2
    np.testing.assert_allclose(fd_multipliers(henon, r2.x, r2.params, period=2), [-1, -1], atol=1e-3)
