"""Affine response plant: analytic regime boundaries and the thesis claims of 4.1 and 4.2."""

import numpy as np
import pytest

from rfpt_jax.analysis.classify import Regime
from tests.helpers import THESIS_41, deep_update, sweep


@pytest.mark.parametrize(
    "sigmoid,eps",
    [("rational", 1.0), ("tanh", 1.0), ("truncated", 0.5), ("truncated", 2.4)],
)
def test_analytic_slope_predicts_regime(sigmoid, eps):
    """G'(r*) = 1 + (r* + K_c) B_c A_c s'(0) a (1 + Lam) (2.2 with the P-type h):
    monotone for 0 < G' < 1, precursor for -1 < G' < 0, away from the boundaries."""
    raw = deep_update(
        THESIS_41,
        {
            "controller": {"sigmoid": sigmoid, "eps": eps},
            "plant": {"r0": 3.0},  # inside the unsaturated zone of every sigmoid (see next test)
            "grid": {"A_c": {"logspace": [-2.5, 0.5, 61]}, "K_c": {"linspace": [-20, -7, 14]}},
        },
    )
    _, res = sweep(raw)
    A, K = np.meshgrid(np.logspace(-2.5, 0.5, 61), np.linspace(-20, -7, 14), indexing="ij")
    a, Lam, r_star, s0 = 1.0, 0.9, 4.0, (1 / eps if sigmoid == "truncated" else 1.0)
    g = 1 + (r_star + K) * 1.0 * A * s0 * a * (1 + Lam)
    regime = res["regime"]
    mono = (g > 0.05) & (g < 0.95)
    prec = (g > -0.95) & (g < -0.05)
    assert mono.sum() > 100 and prec.sum() > 50
    assert np.all(regime[mono] == Regime.MONOTONE)
    assert np.all(regime[prec] == Regime.PRECURSOR)
    # beyond g < -1 the solution is repulsive: never classified as converging to it
    assert not np.any(np.isin(regime[g < -1.05], [Regime.MONOTONE, Regime.PRECURSOR]))
    # converged points sit at r* = 4 and the measured exponent is ln |G'(r*)|
    conv = mono | prec
    np.testing.assert_allclose(res["r_final"][conv], 4.0, atol=1e-9)
    fast = conv & (np.abs(g) > 0.2)
    np.testing.assert_allclose(res["lyapunov"][fast], np.log(np.abs(g[fast])), atol=0.02)


def test_truncated_saturation_locks_on_trivial_fixed_point():
    """With the truncated sigmoid (5.1) a saturated step sig = -1 gives G = (r + K_c)(1 - 1) - K_c
    = -K_c exactly, and the (repulsive) trivial point is then kept forever: a start far on the
    safe side with A_c |h(r0)| > eps is classified spurious even where G'(r*) predicts monotone."""
    raw = deep_update(
        THESIS_41, {"controller": {"sigmoid": "truncated", "eps": 1.0, "A_c": 0.1}, "grid": {"r0": [3.0, -25.0]}}
    )
    _, res = sweep(raw)  # G'(r*) = 1 - 0.38 = 0.62: monotone near r*
    assert list(res["regime"]) == [Regime.MONOTONE, Regime.SPURIOUS]
    assert res["r_final"][1] == 6.0


def test_thesis_41_sequence():
    """4.1: A_c = 0.2 monotone to r* = 4, 0.4 oscillating convergence, 2 bounded non-convergent."""
    raw = deep_update(THESIS_41, {"grid": {"A_c": [0.2, 0.4, 2.0], "r0": [-10.0, -3.0, 0.0, 5.5]}})
    _, res = sweep(raw)
    reg = res["regime"]
    assert np.all(reg[0] == Regime.MONOTONE) and np.all(reg[1] == Regime.PRECURSOR)
    np.testing.assert_allclose(res["r_final"][:2], 4.0, atol=1e-12)
    assert np.all(np.isin(reg[2], [Regime.PERIODIC, Regime.CHAOTIC]))
    assert np.all(res["diverged_at"][2] == -1)
    assert np.all(res["converge_error"][2] > 0.1)


def test_thesis_41_divergence_beyond_trivial_fixed_point():
    """4.1: r0 > -K_c = 6 diverges (on the other side of the repulsive trivial fixed point)."""
    raw = deep_update(THESIS_41, {"grid": {"A_c": [0.2, 0.4, 2.0], "r0": [6.5, 20.0]}})
    _, res = sweep(raw)
    assert np.all(res["regime"] == Regime.DIVERGENT)
    assert np.all(res["diverged_at"] > 0)
    assert np.all(np.isnan(res["lyapunov"]))


BOUNDED_42 = deep_update(
    THESIS_41,
    {
        "plant": {"r0": 0.0},
        "controller": {"variant": "bounded_signed", "K_s": 10.0, "K_c": -1000.0, "B_c": 1.0},
    },
)


@pytest.mark.parametrize("variant", ["bounded", "bounded_signed"])
def test_thesis_42_precursor_sequence(variant):
    """4.2: K_s = 10, K_c = -1000, B_c = 1: 1e-4 monotone, 1e-3 precursor, 2e-3 bounded chattering."""
    raw = deep_update(BOUNDED_42, {"controller": {"variant": variant}, "grid": {"A_c": [1e-4, 1e-3, 2e-3]}})
    _, res = sweep(raw)
    reg = res["regime"]
    assert reg[0] == Regime.MONOTONE and reg[1] == Regime.PRECURSOR
    assert reg[2] in (Regime.PERIODIC, Regime.CHAOTIC)
    assert abs(res["r_final"][0] - 4.0) < 1e-9


@pytest.mark.parametrize("variant", ["bounded", "bounded_signed"])
def test_thesis_42_dangerous_settings_not_convergent(variant):
    """4.2: B_c K_c > 0 with A_c = 1e-2 is 'dangerous' for df/dr > 0: never converges to r*."""
    raw = deep_update(
        BOUNDED_42,
        {
            "controller": {"variant": variant, "A_c": 1e-2},
            "grid": {"K_c": [1000.0, -1000.0], "r0": [-30.0, 0.0, 30.0]},
        },
    )
    raw["controller"].pop("K_c")
    _, res = sweep(deep_update(raw, {"grid": {"B_c": [1.0, -1.0]}}))
    reg = res["regime"]  # (K_c, r0, B_c)
    dangerous = np.stack([reg[0, :, 0], reg[1, :, 1]])  # K_c B_c > 0
    assert not np.any(np.isin(dangerous, [Regime.MONOTONE, Regime.PRECURSOR]))


def test_thesis_42_flat_attractor_signed_reading():
    """4.2 (signed 1-D reading): K_c = 1000, B_c = 1 settles on a flat fixed point of order -K_s
    (about -26.5 at A_c = 1e-2, about -53 at 2e-3, Fig 4.14), which is a *spurious* fixed point."""
    raw = deep_update(BOUNDED_42, {"controller": {"K_c": 1000.0, "B_c": 1.0}, "grid": {"A_c": [1e-2, 2e-3]}})
    _, res = sweep(raw)
    assert np.all(res["regime"] == Regime.SPURIOUS)
    np.testing.assert_allclose(res["r_final"], [-26.5, -53.0], rtol=0.02)


def test_trivial_fixed_point_is_spurious():
    """(2.1): with B_c s (K_c + r*) > 0 the trivial point -K_c attracts: spurious regime."""
    raw = deep_update(THESIS_41, {"controller": {"K_c": 6.0, "A_c": 0.05}, "plant": {"r0": 0.0}})
    _, res = sweep(raw)
    assert res["regime"] == Regime.SPURIOUS
    assert abs(res["r_final"] + 6.0) < 1e-8
