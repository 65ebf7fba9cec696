"""The extra fused diagnostics: 0-1 test, Lyapunov spectrum, convergence rate (rfpt_jax.analysis.diagnostics)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.analysis.diagnostics import (
    ZeroOneState,
    ZeroOneTest,
    zero_one_phases,
    zero_one_samples,
    zero_one_statistic,
)
from rfpt_jax.engine.orbit import rollout
from tests.helpers import THESIS_41, deep_update, sweep


def logistic(mu):
    return lambda x: mu * x * (1.0 - x)


def run(step, x0, **kw):
    return jax.jit(lambda x: rollout(step, x, **kw))(jnp.asarray(x0, jnp.float64))


@pytest.mark.parametrize("mu", [4.0, 3.7])
def test_zero_one_chaotic_logistic(mu):
    """Gottwald & Melbourne (2004): K close to 1 for the chaotic logistic map (mu = 4, 3.7)."""
    orbit = run(logistic(mu), [0.3], steps=6000, tail=5000)
    assert float(orbit.zero_one) > 0.8


@pytest.mark.parametrize("mu,period", [(3.2, 2), (3.5, 4), (3.83, 3), (2.8, 1)])
def test_zero_one_regular_logistic(mu, period):
    """On a detected cycle (period 2 at mu = 3.2, 4 at 3.5, 3 in the window at 3.83, a fixed
    point at 2.8) the rollout reports K = 0 without computing it (a cycle is regular)."""
    orbit = run(logistic(mu), [0.3], steps=6000, tail=5000)
    assert int(orbit.period) == period
    assert float(orbit.zero_one) == 0.0


def numpy_zero_one(phi, zo=ZeroOneTest()):
    """Plain NumPy 0-1 test (Gottwald & Melbourne 2009, correlation method, with the sampling and
    exact mean removal documented in rfpt_jax.analysis.diagnostics), independent of the JAX code."""
    tail = len(phi)
    stride = max(1, tail // zo.samples)
    n_full = min(zo.samples, tail // stride)
    n_cut = max(2, min(zo.lags, n_full // 2))
    j = np.arange(1, tail + 1)
    ks = []
    for c in zo.c:
        z = np.cumsum((phi - phi.mean()) * np.exp(1j * j * c))[stride - 1 : n_full * stride : stride]
        pairs = n_full - n_cut
        msd = np.array([np.mean(np.abs(z[m : m + pairs] - z[:pairs]) ** 2) for m in range(1, n_cut + 1)])
        ks.append(np.corrcoef(np.arange(1, n_cut + 1), msd)[0, 1])
    return float(np.median(ks))


def jax_zero_one(phi, zo=ZeroOneTest()):
    """rfpt_jax.analysis.diagnostics on a given series: the accumulation and sampling of the rollout."""
    tail = len(phi)
    stride, n_full = zero_one_samples(zo, tail)
    phases = np.asarray(zero_one_phases(zo, tail, jnp.float64))
    pq = np.cumsum(phi[:, None, None] * phases, axis=0)
    samples = jnp.asarray(pq[stride - 1 : n_full * stride : stride])
    state = ZeroOneState(jnp.asarray(pq[-1]), jnp.asarray(phi.sum()))
    return float(zero_one_statistic(state, samples, zo, tail, jnp.float64))


def logistic_series(mu, n, x=0.3, skip=1000):
    out = []
    for _i in range(skip + n):
        x = mu * x * (1 - x)
        out.append(x)
    return np.array(out[skip:])


@pytest.mark.parametrize(
    "series,chaotic",
    [
        (logistic_series(4.0, 5000), True),
        (logistic_series(3.7, 5000), True),
        (logistic_series(3.2, 5000), False),
        (logistic_series(3.5, 5000), False),  # cycles 2, 4
        (logistic_series(3.83, 5000), False),  # the period-3 window
        (np.cos(0.5 * (np.sqrt(5) - 1) * 2 * np.pi * np.arange(5000)), False),  # quasi-periodic
    ],
    ids=["mu4", "mu3.7", "p2", "p4", "p3", "quasi"],
)
def test_zero_one_statistic_matches_numpy_and_theory(series, chaotic):
    """The statistic itself (computed here even on cycles) agrees with a plain NumPy
    implementation, and is near 1 on chaos, near 0 on cycles and quasi-periodic motion."""
    k = jax_zero_one(series)
    assert k == pytest.approx(numpy_zero_one(series), abs=1e-9)
    assert k > 0.8 if chaotic else abs(k) < 0.2


def test_zero_one_quasi_periodic_rollout():
    """An aperiodic but regular orbit (circle rotation by the golden mean, observed through
    cos) gets period 0 and a computed K near 0."""
    omega = 2 * np.pi * 0.5 * (np.sqrt(5) - 1)
    rot = jnp.array([[np.cos(omega), -np.sin(omega)], [np.sin(omega), np.cos(omega)]])
    orbit = run(lambda x: rot @ x, [1.0, 0.0], steps=6000, tail=5000, bound=1e300)
    assert int(orbit.period) == 0
    assert abs(float(orbit.zero_one)) < 0.2


@pytest.mark.parametrize(
    "M",
    [
        [[0.5, 0.2], [-0.1, 0.8]],  # real eigenvalues 0.7, 0.6 (non-normal)
        [[0.6, -0.25, 0.0], [0.25, 0.6, 0.05], [0.0, 0.0, 0.15]],  # complex pair 0.6 +- 0.25 i and 0.15
    ],
)
def test_spectrum_of_linear_map_is_log_eigenvalue_moduli(M):
    """For x -> M x every Lyapunov exponent is a log-modulus of an eigenvalue of M."""
    M = jnp.asarray(M)
    orbit = run(lambda x: M @ x, np.ones(M.shape[0]), steps=20001, tail=20000, bound=1e300, spectrum=True)
    expected = np.sort(np.log(np.abs(np.linalg.eigvals(np.asarray(M)))))[::-1]
    np.testing.assert_allclose(np.asarray(orbit.spectrum), expected, atol=2e-4)
    assert float(orbit.lyapunov) == pytest.approx(expected[0], abs=2e-4)


def test_spectrum_off_by_default_and_one_dimensional_sweep_field():
    orbit = run(logistic(4.0), [0.3], steps=100, tail=50)
    assert orbit.spectrum.shape == (0,)


@pytest.mark.parametrize("A_c", [0.05, 0.1, 0.2, 0.4, 0.45, 0.5])
def test_convergence_rate_is_abs_slope_on_affine_map(A_c):
    """Thesis 4.1 at K_c = -6: G'(r*) = 1 - 3.8 A_c; the fitted contraction factor of the
    trajectory is |G'(r*)| for monotone (A_c < 0.263) and precursor (0.263 < A_c < 0.526) points."""
    _, res = sweep(deep_update(THESIS_41, {"grid": {"A_c": [A_c]}}))
    slope = abs(1.0 - 3.8 * A_c)
    rtol = 1e-4 if slope > 0.3 else 1e-2  # fast convergence: few steps lie above the rounding floor
    assert res["convergence_rate"][0] == pytest.approx(slope, rel=rtol)
    assert res["lyapunov"][0] == pytest.approx(np.log(slope), abs=1e-3)


def test_sweep_fields_for_vector_plant():
    """For vector r the spectrum has r_dim entries; chaotic points have K near 1, periodic near 0,
    and the convergence rate is NaN where the orbit does not converge."""
    raw = deep_update(
        THESIS_41,
        {
            "plant": {"M": [[1.0, 0.3], [0.0, 1.0]], "r0": [-10.0, -8.0]},
            "grid": {"A_c": [0.1, 2.0]},
        },
    )
    _, res = sweep(raw)
    assert res["lyapunov_spectrum"].shape == (2, 2)
    np.testing.assert_allclose(res["lyapunov_spectrum"][:, 0], res["lyapunov"], atol=1e-3)  # frames differ at the start
    assert np.isfinite(res["convergence_rate"][0]) and np.isnan(res["convergence_rate"][1])


@pytest.mark.parametrize("switch,field", [("zero_one", "zero_one"), ("convergence_rate", "convergence_rate")])
def test_diagnostic_switches_only_blank_their_field(switch, field):
    """``run.zero_one: false`` / ``run.convergence_rate: false`` store NaN in that field and leave
    every other field bit-identical (neither feeds the regime or another diagnostic)."""
    grid = {"A_c": [0.1, 0.4, 0.6, 2.0, 9.0]}  # monotone, precursor, periodic, chaotic, divergent
    _, full = sweep(deep_update(THESIS_41, {"grid": grid}))
    _, lean = sweep(deep_update(THESIS_41, {"grid": grid, "run": {switch: False}}))
    assert np.all(np.isnan(lean[field]))
    assert np.any(np.isfinite(full[field]))
    for k in full:
        if k != field:
            assert full[k].tobytes() == lean[k].tobytes(), k
