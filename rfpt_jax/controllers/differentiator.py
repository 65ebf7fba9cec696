"""Polynomial differentiator of thesis 6.3.1.3 ((6.16)).

An order-``n`` polynomial ``g(z) = sum_s c_s z^s`` is fitted by least squares to the last
``2 N_p + 1`` samples of a signal taken every ``dt``, on the rescaled time axis
``z in {-N_p, ..., N_p}`` (``z = N_p`` is the latest sample, ``z = N_p - xi`` for the sample
``xi`` cycles ago). The derivatives ``0..n`` are ``f^(k)(t - (N_p - z) dt) = g^(k)(z) / dt^k``,
evaluated at ``z = N_p`` (``at="latest"``: no delay, larger window bias) or at the centre
``z = 0`` (``at="center"``: "for maintaining the initial philosophy"; the estimate is
``N_p dt`` old). Everything higher than order ``n`` is treated as noise.

The fit is a fixed linear map: ``c = (V^T V)^-1 V^T y`` with ``V_jk = z_j^k``, so the
estimates are ``D y`` with a constant ``(n + 1, 2 N_p + 1)`` matrix (built once in float64 on
unit spacing; ``1/dt^k`` is applied per row). The thesis uses ``n = 4`` with 17 points in the
test of Figs 6.38/6.39 and 9 points (``N_p = 4``) in the controller.

As a measurement model the window is a buffer (oldest first) carried in the closed loop's
sensor memory: :func:`init` fills it with the first sample (a signal at rest), :func:`push`
shifts the new sample in and returns the estimates.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial
from typing import TYPE_CHECKING

import numpy as np

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

AT = ("latest", "center")


@dataclass(frozen=True)
class PolynomialDifferentiator:
    """Estimates ``[f, f', ..., f^(order)]`` from the last ``2 half_width + 1`` samples."""

    order: int = 4
    half_width: int = 4  # N_p
    at: str = "latest"

    def __post_init__(self):
        if self.order < 0 or self.half_width < 1 or 2 * self.half_width + 1 <= self.order:
            raise ValueError("need 2 N_p + 1 > order samples and N_p >= 1")
        if self.at not in AT:
            raise ValueError(f"at must be one of {AT}")

    @property
    def window(self) -> int:
        return 2 * self.half_width + 1

    @property
    def delay(self) -> int:
        """Age of the estimate in samples."""
        return self.half_width if self.at == "center" else 0

    def unit_weights(self) -> np.ndarray:
        """``(order + 1, window)``: row ``k`` gives ``g^(k)(z0)`` from the samples (oldest first)
        on unit spacing."""
        z = np.arange(-self.half_width, self.half_width + 1, dtype=float)
        V = z[:, None] ** np.arange(self.order + 1)[None, :]
        coef = np.linalg.pinv(V)  # c = coef @ y
        z0 = float(self.half_width) if self.at == "latest" else 0.0
        rows = []
        for k in range(self.order + 1):
            # g^(k)(z0) = sum_{s >= k} c_s s!/(s-k)! z0^(s-k)
            d = np.array(
                [factorial(s) / factorial(s - k) * z0 ** (s - k) if s >= k else 0.0 for s in range(self.order + 1)]
            )
            rows.append(d @ coef)
        return np.array(rows)

    def weights(self, dt: float, dtype=np.float64):
        scale = np.array([dt ** (-k) for k in range(self.order + 1)])
        return jnp.asarray(self.unit_weights() * scale[:, None], dtype)

    def init(self, y0, dtype=None):
        """Buffer ``(..., window)`` filled with the first sample(s) ``y0`` (shape ``(...)``)."""
        y0 = jnp.asarray(y0, dtype)
        return jnp.repeat(y0[..., None], self.window, axis=-1)

    def estimate(self, buf, dt: float):
        """``(..., order + 1)`` derivative estimates of the buffer ``(..., window)``."""
        return buf @ self.weights(dt, buf.dtype).T

    def push(self, buf, y, dt: float):
        """Shift the new sample(s) ``y`` in; returns ``(buffer, estimates (..., order + 1))``."""
        buf = jnp.concatenate([buf[..., 1:], jnp.asarray(y, buf.dtype)[..., None]], axis=-1)
        return buf, self.estimate(buf, dt)

    def apply(self, y, dt: float):
        """Offline: estimates for every full window of the series ``y`` (``(T,)`` ->
        ``(T - window + 1, order + 1)``, row ``i`` uses samples ``i .. i + window - 1``)."""
        y = jnp.asarray(y)
        idx = np.arange(len(y) - self.window + 1)[:, None] + np.arange(self.window)[None, :]
        return y[idx] @ self.weights(dt, y.dtype).T


def chained_differences(y, dt: float, order: int):
    """``order`` chained backward differences ``(y_n - y_{n-1})/dt`` (the chained-derivator
    baseline of Figs 6.36/6.37); returns a list ``[y, y', ..., y^(order)]`` aligned on the last
    sample (each one shorter by one)."""
    out = [jnp.asarray(y)]
    for _ in range(order):
        out.append(jnp.diff(out[-1]) / dt)
    return out
