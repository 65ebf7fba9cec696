"""The continuation engine against theory: closed forms, published values and brute force.

References: the logistic map's flips (Feigenbaum 1978; the values to 13 digits as tabulated e.g.
in Briggs, Math. Comp. 57 (1991)), delta = 4.669201609102990...; the Henon map's fixed points
(fold at a = -(1-b)^2/4, flip at a = 3(1-b)^2/4, from the fixed-point equation
a x^2 + (1-b) x - 1 = 0 and its multipliers); the delayed logistic map's Neimark-Sacker point at
r = 2 with multipliers exp(+-i pi/3) (from its Jacobian at the fixed point x = y = 1 - 1/r:
trace 1, determinant r - 1); the flip normal form x -> -(1+a)x + s x^3 (c = s); the
affine RFPT map of thesis 4.1, whose slope at r* is 1 + (r* + K_c) B_c A_c s'(0) a (1 + Lam).
Every special point is confirmed by the attractor's period just below and just above it.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.bifurcation.branch import (
    ContinuationSettings,
    continue_cycles,
    continue_cycles_batch,
    find_cycle,
)
from rfpt_jax.bifurcation.cascade import cascade
from rfpt_jax.bifurcation.confirm import attractor_period, iterate_orbit
from rfpt_jax.engine.iteration import MapIteration
from rfpt_jax.plants.affine import Affine

pytestmark = pytest.mark.xdist_group("continuation_engine")  # compiled systems are shared across tests

FEIGENBAUM_DELTA = 4.669201609102990
LOGISTIC_FLIPS = [3.0, 1.0 + np.sqrt(6.0), 3.5440903595519, 3.5644072660954, 3.5687594195, 3.5696916098]
LOGISTIC_ACCUMULATION = 3.5699456718695445
EVENT_TOL = 1e-10


def logistic(x, p):
    return p["r"] * x * (1.0 - x)


def cubic_flip(x, p):
    """The flip normal form: supercritical for s = +1, subcritical for s = -1."""
    return -(1.0 + p["a"]) * x + p["s"] * x**3


def henon(x, p):
    return jnp.array([1.0 - p["a"] * x[0] ** 2 + x[1], p["b"] * x[0]])


def delayed_logistic(x, p):
    return jnp.array([p["r"] * x[0] * (1.0 - x[1]), x[0]])


RFPT = MapIteration(Affine(), variant="siso", sigmoid="rational")
#: configs/affine.yaml (thesis 4.1): f(r) = a r + b, r_des = r_nom + Lam (r_nom - f)
RFPT_BASE = dict(a=1.0, b=1.0, r_nom=5.0, r0=-10.0, noise=0.0, K_c=-6.0, B_c=1.0, A_c=0.2, K_s=1.0, eps=1.0, Lam=0.9)


def rfpt_siso(x, p):
    return RFPT.map_fn(p)(x)


def rfpt_flip_closed_form(K_c, a=1.0, b=1.0, r_nom=5.0, B_c=1.0, Lam=0.9, slope0=1.0):
    """``A_c`` where ``G'(r*) = 1 + (r* + K_c) B_c A_c s'(0) a (1 + Lam) = -1``, ``r* = (r_nom - b)/a``."""
    r_star = (r_nom - b) / a
    return -2.0 / ((r_star + K_c) * B_c * slope0 * a * (1.0 + Lam))


def labelled(curve, label):
    return [s for s in curve.special if s.label == label]


def period_at(F, x0, params, name, value, **kw):
    return attractor_period(F, np.asarray(x0, float), {**params, name: value}, **kw)


# ---------------------------------------------------------------- logistic map


@pytest.fixture(scope="module")
def logistic_branch():
    return continue_cycles(logistic, [1.0 / 3.0], {"r": 1.5}, "r", (0.5, 3.3))


def test_logistic_fixed_point_branch_point_flip_and_stability(logistic_branch):
    curve = logistic_branch
    assert curve.ends == ("bounds", "bounds")
    r = curve.params["r"]
    np.testing.assert_allclose(curve.x[:, 0], 1.0 - 1.0 / r, rtol=0, atol=1e-12)
    # multiplier r(1 - 2x) = 2 - r: stable exactly for 1 < r < 3
    np.testing.assert_allclose(curve.multipliers[:, 0].real, 2.0 - r, atol=1e-10)
    inside = (r > 1.0 + 1e-9) & (r < 3.0 - 1e-9)
    assert np.array_equal(curve.stable[inside | (r < 1) | (r > 3)], inside[inside | (r < 1) | (r > 3)])
    (bp,) = labelled(curve, "BP")  # the transcritical crossing with x = 0
    (pd,) = labelled(curve, "PD")
    assert abs(bp.params["r"] - 1.0) < EVENT_TOL and abs(bp.x[0]) < EVENT_TOL
    assert abs(pd.params["r"] - 3.0) < EVENT_TOL and abs(pd.x[0] - 2.0 / 3.0) < EVENT_TOL
    assert not labelled(curve, "LP")


def test_logistic_flip_is_supercritical_with_the_closed_form_coefficient(logistic_branch):
    (pd,) = labelled(logistic_branch, "PD")
    # 1-D: c = f'''/6 + f''^2/4 with f'' = -2r, f''' = 0 at r = 3
    assert pd.smooth and pd.coefficient == pytest.approx(9.0, rel=1e-10)
    # brute force: a fixed point below, a stable 2-cycle of amplitude ~ sqrt(beta / c) above
    assert period_at(logistic, [0.3], {}, "r", 2.99) == 1
    assert period_at(logistic, [0.3], {}, "r", 3.01) == 2
    tail = iterate_orbit(logistic, np.array([0.3]), {"r": 3.0 + 1e-4}, 200000, 2)[:, 0]
    beta = 1e-4  # the multiplier is -(1 + beta) with beta = r - 3
    assert abs(tail[0] - tail[1]) / 2 == pytest.approx(np.sqrt(beta / 9.0), rel=0.02)


def test_logistic_cascade_to_depth_six_and_the_feigenbaum_ratios():
    found = cascade(
        logistic, [0.6], {"r": 2.8}, "r", (2.5, 3.7), depth=6, settings=ContinuationSettings(max_segments=4)
    )
    assert len(found.flips) == 6
    np.testing.assert_allclose(found.flips[:4], LOGISTIC_FLIPS[:4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(found.flips[4:], LOGISTIC_FLIPS[4:], rtol=0, atol=1e-10)
    assert np.all(np.diff(found.deltas[1:]) * np.sign(FEIGENBAUM_DELTA - found.deltas[1:-1]) > 0)
    assert abs(found.deltas[-1] - FEIGENBAUM_DELTA) < 5e-4
    assert abs(found.accumulation - LOGISTIC_ACCUMULATION) < 1e-7
    assert [b.period for b in found.branches] == [1, 2, 4, 8, 16, 32, 64]
    # brute force: the attractor between consecutive flips has period 2^k
    for k in range(3):
        middle = 0.5 * (found.flips[k] + found.flips[k + 1])
        assert period_at(logistic, [0.3], {}, "r", middle) == 2 ** (k + 1)


def test_find_cycle_from_the_attractor():
    found = find_cycle(logistic, [0.3], {"r": 3.5})
    assert found.converged and found.period == 4
    orbit = iterate_orbit(logistic, found.x, {"r": 3.5}, 0, 5)[:, 0]
    assert abs(orbit[4] - orbit[0]) < 1e-13 and min(abs(orbit[1:4] - orbit[0])) > 0.1
    # the multiplier is the product of f'(x_i) = r (1 - 2 x_i) around the cycle
    assert found.multipliers[0].real == pytest.approx(np.prod(3.5 * (1 - 2 * orbit[:4])), abs=1e-12)
    assert abs(found.multipliers[0]) < 1


def nan_beyond(x, p):
    return jnp.where(p["r"] > 3.1, jnp.nan, p["r"] * x * (1.0 - x))


@pytest.mark.slow
def test_a_nan_from_the_map_ends_the_curve_with_its_reason():
    curve = continue_cycles(nan_beyond, [0.6], {"r": 2.5}, "r", (2.0, 3.5))
    assert curve.ends[0] == "bounds" and curve.ends[1] in ("nonfinite", "newton_failed")
    assert np.all(curve.params["r"] <= 3.1) and curve.params["r"][-1] > 3.1 - 1e-3
    assert [s.label for s in curve.special] == ["PD"]


@pytest.mark.slow
def test_logistic_cascade_to_depth_ten():
    found = cascade(logistic, [0.6], {"r": 2.8}, "r", (2.5, 3.7), depth=10)
    assert len(found.flips) == 10
    np.testing.assert_allclose(found.flips[:4], LOGISTIC_FLIPS[:4], rtol=0, atol=1e-12)
    # the limit of double precision: the 10th flip is 2e-6 from the 9th and located to ~1e-13
    assert abs(found.deltas[-1] - FEIGENBAUM_DELTA) < 1e-5
    assert abs(found.accumulation - LOGISTIC_ACCUMULATION) < 1e-10


@pytest.mark.slow
def test_batch_equals_one_by_one():
    starts = np.array([[1.0 / 3.0], [0.5], [0.6]])
    rs = np.array([1.5, 2.0, 2.5])
    batch = continue_cycles_batch(logistic, starts, {"r": rs}, "r", (0.5, 3.3))
    for start, r, curve in zip(starts, rs, batch):
        one = continue_cycles(logistic, start, {"r": r}, "r", (0.5, 3.3))
        assert curve.ends == one.ends and len(curve) == len(one)
        np.testing.assert_allclose(curve.x, one.x, rtol=0, atol=1e-12)
        assert [s.label for s in curve.special] == [s.label for s in one.special]
        for s, t in zip(curve.special, one.special):
            assert abs(s.params["r"] - t.params["r"]) < 1e-12


# ---------------------------------------------------------------- the flip normal form


@pytest.mark.slow
@pytest.mark.parametrize("s, kind", [(1.0, "supercritical"), (-1.0, "subcritical")])
def test_flip_normal_form_sign(s, kind):
    curve = continue_cycles(cubic_flip, [0.0], {"a": -0.2, "s": s}, "a", (-0.5, 0.5))
    (pd,) = labelled(curve, "PD")
    assert abs(pd.params["a"]) < EVENT_TOL
    assert pd.coefficient == pytest.approx(s, rel=1e-10)  # C(q,q,q) = 6 s, B = 0
    below = period_at(cubic_flip, [0.05], {"s": s}, "a", -0.01)
    above = period_at(cubic_flip, [0.05], {"s": s}, "a", 0.01)
    if kind == "supercritical":
        assert (below, above) == (1, 2)  # a stable 2-cycle of amplitude sqrt(a) beyond the flip
    else:
        assert (below, above) == (1, -1)  # an unstable 2-cycle on the stable side; beyond: escape


# ---------------------------------------------------------------- Henon and delayed logistic


@pytest.mark.slow
def test_henon_fixed_point_fold_and_flip_for_several_b():
    bs = np.array([0.3, -0.3, 0.5])
    a0 = 0.2
    x = (-(1 - bs) + np.sqrt((1 - bs) ** 2 + 4 * a0)) / (2 * a0)
    curves = continue_cycles_batch(
        henon, np.stack([x, bs * x], 1), {"a": a0, "b": bs}, "a", (-0.6, 1.4), state_bounds=(-20.0, 20.0)
    )
    for b, curve in zip(bs, curves):
        fold = [s for s in labelled(curve, "LP")]
        flip = [s for s in labelled(curve, "PD") if s.params["a"] > 0]
        assert abs(fold[0].params["a"] + (1 - b) ** 2 / 4) < EVENT_TOL
        assert abs(flip[0].params["a"] - 3 * (1 - b) ** 2 / 4) < EVENT_TOL
        assert fold[0].coefficient != 0 and flip[0].smooth
        assert np.min(np.abs(fold[0].multipliers - 1)) < 1e-9 and np.min(np.abs(flip[0].multipliers + 1)) < 1e-9
    b = 0.3
    a_lp, a_pd = -((1 - b) ** 2) / 4, 3 * (1 - b) ** 2 / 4
    x_pd = 2 / (3 * (1 - b))  # the fixed point at the flip: x = 2 / (3 (1 - b))
    start = [x_pd, b * x_pd]
    assert period_at(henon, start, {"b": b}, "a", a_lp - 0.01) == -1  # no fixed point below the fold
    assert period_at(henon, [-(1 - b) / (2 * a_lp) + 0.05, 0.0], {"b": b}, "a", a_lp + 0.01) == 1
    assert period_at(henon, start, {"b": b}, "a", a_pd - 0.01) == 1
    assert period_at(henon, start, {"b": b}, "a", a_pd + 0.01) == 2


@pytest.mark.slow
def test_delayed_logistic_neimark_sacker_at_two_with_rotation_pi_over_3():
    curve = continue_cycles(delayed_logistic, [1 / 3, 1 / 3], {"r": 1.5}, "r", (1.2, 2.3))
    (ns,) = labelled(curve, "NS")
    assert abs(ns.params["r"] - 2.0) < EVENT_TOL
    np.testing.assert_allclose(sorted(np.angle(ns.multipliers)), [-np.pi / 3, np.pi / 3], atol=1e-10)
    assert ns.smooth and ns.coefficient < 0  # supercritical: a stable invariant circle beyond
    start = [0.5, 0.5]
    assert period_at(delayed_logistic, start, {}, "r", 1.98) == 1
    assert period_at(delayed_logistic, start, {}, "r", 2.02) == 0  # quasi-periodic: no period
    # its radius grows as sqrt(r - 2): quadrupling the distance doubles it
    radii = []
    for r in (2.0025, 2.01):
        tail = iterate_orbit(delayed_logistic, np.array(start), {"r": r}, 200000, 2000)
        radii.append(np.max(np.abs(tail[:, 0] - (1 - 1 / r))))
    assert radii[1] / radii[0] == pytest.approx(2.0, rel=0.1)


# ---------------------------------------------------------------- the RFPT map (thesis 4.1)


@pytest.fixture(scope="module")
def rfpt_branches():
    K_c = np.array([-6.0, -10.0, -20.0])
    params = {**RFPT_BASE, "K_c": K_c}
    return K_c, continue_cycles_batch(rfpt_siso, np.full((3, 1), 4.0), params, "A_c", (0.02, 1.0))


@pytest.mark.slow
def test_rfpt_flip_matches_the_closed_form_and_is_not_smooth(rfpt_branches):
    K_c, curves = rfpt_branches
    for k, curve in zip(K_c, curves):
        np.testing.assert_allclose(curve.x[:, 0], 4.0, atol=1e-12)  # r* = (r_nom - b) / a
        A = curve.params["A_c"]
        slope = 1 + (4.0 + k) * A * (1 + 0.9)
        np.testing.assert_allclose(curve.multipliers[:, 0].real, slope, atol=1e-10)
        (pd,) = labelled(curve, "PD")
        assert abs(pd.params["A_c"] - rfpt_flip_closed_form(k)) < EVENT_TOL
        # x/(1+|x|) is C^1, not C^2, at r*: no smooth normal form there
        assert not pd.smooth and pd.coefficient is None and pd.one_sided["order"] == 2
        # one-sided G'' = 2 B kappa -/+ 2 (r* + K_c) B kappa^2, kappa = A_c a (1 + Lam)
        kappa = pd.params["A_c"] * 1.9
        expected = sorted([2 * kappa - 2 * (4 + k) * kappa**2, 2 * kappa + 2 * (4 + k) * kappa**2])
        got = sorted([pd.one_sided["plus"], pd.one_sided["minus"]])
        np.testing.assert_allclose(got, expected, rtol=5e-3)
    A_flip = rfpt_flip_closed_form(-6.0)
    assert period_at(rfpt_siso, [4.5], RFPT_BASE, "A_c", A_flip - 0.01) == 1
    assert period_at(rfpt_siso, [4.5], RFPT_BASE, "A_c", A_flip + 0.01) == 2


def test_rfpt_flip_grows_its_two_cycle_linearly_not_as_a_square_root():
    A_flip = rfpt_flip_closed_form(-6.0)
    distances = np.array([1e-3, 4e-3, 1.6e-2])
    amplitudes = []
    for d in distances:
        tail = iterate_orbit(rfpt_siso, np.array([4.5]), {**RFPT_BASE, "A_c": A_flip + d}, 100000, 2)[:, 0]
        amplitudes.append(abs(tail[0] - tail[1]) / 2)
    slopes = np.diff(np.log(amplitudes)) / np.diff(np.log(distances))
    np.testing.assert_allclose(slopes, 1.0, atol=0.05)  # a smooth flip gives 0.5
