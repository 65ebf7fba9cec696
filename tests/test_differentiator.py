"""Polynomial differentiator of thesis 6.3.1.3: exact on polynomials, sine amplitudes
omega^k, better than chained differences on an Euler-integrated signal; as a measurement model."""

import numpy as np
import pytest

from rfpt_jax.controllers.differentiator import (
    PolynomialDifferentiator,
    chained_differences,
)


@pytest.mark.parametrize("at", ["latest", "center"])
def test_exact_on_degree_4_polynomials(at):
    d = PolynomialDifferentiator(order=4, half_width=8, at=at)
    dt = 1e-3
    c = np.array([0.3, -1.2, 2.0, 0.7, -0.4])  # y = sum c_s t^s
    t = np.arange(40) * dt + 0.5
    y = np.polyval(c[::-1], t)
    est = np.asarray(d.apply(y, dt))[-1]
    t0 = t[-1] - d.delay * dt
    ref = [np.polyval(np.polyder(c[::-1], k), t0) for k in range(5)]
    for k in range(5):  # rounding grows like eps / dt^k
        np.testing.assert_allclose(est[k], ref[k], rtol=1e-6, atol=1e-14 / dt**k * 10)


def test_sine_amplitudes_2_4_8_16():
    """Amplitude 1, omega = 2/s, 17 points at 1 ms (Figs 6.35/6.38): amplitudes omega^k."""
    d = PolynomialDifferentiator(order=4, half_width=8, at="center")
    dt, w = 1e-3, 2.0
    t = np.arange(int(2 * np.pi / w / dt) + 40) * dt
    est = np.asarray(d.apply(np.sin(w * t), dt))
    amps = np.abs(est).max(axis=0)
    np.testing.assert_allclose(amps, [1, 2, 4, 8, 16], rtol=2e-3)


def test_beats_chained_differences_on_an_integrated_signal():
    """An Euler-integrated sine, read by a sensor of resolution 1e-10, differentiated four times:
    chained differences blow the quantisation up by 1/dt^4, the polynomial fit does not."""
    dt, w = 1e-3, 2.0
    n = 4000
    t = np.arange(n) * dt
    y = np.zeros(n)
    for i in range(1, n):  # y' = w cos(w t), Euler
        y[i] = y[i - 1] + dt * w * np.cos(w * t[i - 1])
    y = np.round(y / 1e-10) * 1e-10
    true4 = w**4 * np.sin(w * t)  # y ~ sin(w t) (+ O(dt))
    chained = np.asarray(chained_differences(y, dt, 4)[4])
    err_chain = np.sqrt(np.mean((chained - true4[4:]) ** 2))
    d = PolynomialDifferentiator(order=4, half_width=8, at="center")
    poly = np.asarray(d.apply(y, dt))[:, 4]
    err_poly = np.sqrt(np.mean((poly - true4[d.half_width : d.half_width + len(poly)]) ** 2))
    assert err_poly < 0.05 * w**4 and 100 * err_poly < err_chain, (err_poly, err_chain)


def test_push_buffer_matches_offline_and_starts_at_rest():
    d = PolynomialDifferentiator(order=4, half_width=4)
    y = np.sin(np.arange(30) * 0.01)
    buf = d.init(y[0])
    _, est0 = d.push(buf, y[0], 0.01)
    np.testing.assert_allclose(np.asarray(est0)[1:], 0.0, atol=1e-6)
    for v in y[1:]:
        buf, est = d.push(buf, v, 0.01)
    np.testing.assert_allclose(np.asarray(est), np.asarray(d.apply(y, 0.01))[-1], rtol=1e-10, atol=1e-8)
