"""4th-order MIMO system: two point masses coupled by a directional spring (thesis 6.3.2,
(6.18)-(6.25)).

State ``(x, y, x', y')`` (12; ``x, y`` in R^3); input ``F`` (3, on ``m_y``); controlled output
``x`` (3) with the response ``x''``. The relative order of ``x`` with respect to ``F`` is 4.

**Exact** (6.18)/(6.19): ``m_x x'' = m_x g + h + H``, ``m_y y'' = m_y g - h - H + F`` with
``N = ||y - x||``, ``h = k (y - x)/N (N - L0)``, ``H = b (y - x)/N (y - x)^T (y' - x')/N``,
``g = (0, 0, -g)``. Thesis: ``m_x = 3``, ``m_y = 1``, ``b = 0.1``, ``k = 100``, ``L0 = 1``,
``g = 9.81``; model: ``2, 1.5, 0.1, 120, 1.2, 10``.

**Controller** (the RFPT map deforms ``x''``, the "response" is the realized ``x''(t_n)`` of
(6.25): the kinematic block (6.20) with ``Lam`` (= 6/s) gives ``x''_Des``, the map gives the
deformed ``r``; then, with the model parameters:

1. (6.21)-(6.23): ``c = r - g^``, ``y_N = x + alpha c`` with ``alpha = (m_x^ + k^ L0^/||c||)/k^``
   (the ``alpha > 0`` branch: stretched spring, ``y`` on the side the force needs; the
   ``alpha < 0`` branch would compress the spring and needs ``m_x^ < k^ L0^/||c||``);
2. ``y_N'`` and ``y_N''`` from the polynomial differentiator (:mod:`rfpt_jax.controllers.differentiator`,
   order 4, ``2 half_width + 1`` points, evaluated at the latest point) over the history of
   ``y_N`` - the history is the plant's sensor memory (``measure`` gets the last deformed ``r``),
   so the derivatives are one cycle old;
3. (6.24) PID for ``y`` with ``Lam_y`` (= 12/s) and the integral ``Int (y_N - y)``;
4. the second equation of (6.18) with the model parameters, ``H`` neglected:
   ``F = m_y^ (y''_Des - g^) + h^(x, y)``.

The realized ``x''`` depends on positions only, so ``f`` does not react to ``u`` within the cycle
(``df/dr = 0`` at the frozen state): the map converges through the dynamics, with a lag of a few
cycles, which is why ``A K`` must be small here (``1e-6 * 1e5 = 0.1``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.controllers.differentiator import PolynomialDifferentiator
from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import Plant, PlantConfig, build_plant

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class Config(PlantConfig):
    """``plant: {name: twomass, ...}``; defaults are the thesis values."""

    m_x: float = Field(3.0, gt=0)
    m_y: float = Field(1.0, gt=0)
    b: float = Field(0.1, ge=0)
    k: float = Field(100.0, gt=0)
    L0: float = Field(1.0, gt=0)
    g: float = 9.81
    m_x_hat: float = Field(2.0, gt=0)
    m_y_hat: float = Field(1.5, gt=0)
    b_hat: float = Field(0.1, ge=0)
    k_hat: float = Field(120.0, gt=0)
    L0_hat: float = Field(1.2, gt=0)
    g_hat: float = 10.0
    Lam_y: float = Field(12.0, gt=0, description="Lambda of the y tracking (6.24) [1/s]")
    N_min: float = Field(0.05, gt=0, description="||y - x|| below this counts as divergence [m]")
    half_width: int = Field(4, ge=2, description="differentiator N_p (2 N_p + 1 points)")
    x0: list[float] = [0.0, 0.0, 0.0]


def _gvec(gz, like):
    z = jnp.zeros_like(like)
    return jnp.stack([z, z, -gz + z])


def spring_force(x, y, k, L0):
    """``h`` of (6.19) and ``N``."""
    d = y - x
    N = jnp.sqrt(jnp.sum(d * d))
    return k * d / N * (N - L0), N


def nominal_y(x, r, p):
    """(6.21)-(6.23), ``alpha > 0`` branch, with the model parameters."""
    c = r - _gvec(p["g_hat"], r[0])
    nc = jnp.sqrt(jnp.sum(c * c))
    alpha = (p["m_x_hat"] + p["k_hat"] * p["L0_hat"] / nc) / p["k_hat"]
    return x + alpha * c


@dataclass(frozen=True)
class TwoMass(Plant):
    x0: tuple = (0.0, 0.0, 0.0)
    diff: PolynomialDifferentiator = field(default_factory=PolynomialDifferentiator)

    n_x = 12
    n_out = 3
    n_u = 3
    order = 2
    output_names = ("x1", "x2", "x3")
    input_names = ("F1", "F2", "F3")
    units = {"t": "s", "x1": "m", "x2": "m", "x3": "m", "F1": "N", "F2": "N", "F3": "N"}

    @staticmethod
    def split(x):
        return x[0:3], x[3:6], x[6:9], x[9:12]

    def initial_state(self, p, dtype):
        """At rest in the exact static equilibrium: ``y`` above ``x`` by ``L0 + m_x g / k``."""
        x0 = jnp.asarray(self.x0, dtype)
        lift = p["L0"] + p["m_x"] * p["g"] / p["k"]
        y0 = x0 + jnp.stack([0.0 * lift, 0.0 * lift, lift]).astype(dtype)
        return jnp.concatenate([x0, y0, jnp.zeros(6, dtype)])

    def dynamics(self, s, u, p):
        """(6.18)/(6.19)."""
        x, y, xd, yd = self.split(s)
        h, N = spring_force(x, y, p["k"], p["L0"])
        d = (y - x) / N
        H = p["b"] * d * jnp.dot(d, yd - xd)
        g = _gvec(p["g"], x[0])
        return jnp.concatenate([xd, yd, g + (h + H) / p["m_x"], g + (u - h - H) / p["m_y"]])

    def outputs(self, s, p):
        x, _, xd, _ = self.split(s)
        return jnp.stack([x, xd], axis=-1)

    def response(self, s, sdot, p):
        return sdot[6:9]

    def is_valid(self, s, p):
        x, y, _, _ = self.split(s)
        return jnp.sqrt(jnp.sum((y - x) ** 2)) > p["N_min"]

    # controller-side memory: the y_N history, the last x, y and the integral Int (y_N - y) ------
    def _unpack(self, m):
        W = self.diff.window
        return m[: 3 * W].reshape(3, W), m[3 * W : 3 * W + 3], m[3 * W + 3 : 3 * W + 6], m[3 * W + 6 :]

    def sensor_init(self, s0, p, dtype):
        x, y, _, _ = self.split(s0)
        yN = nominal_y(x, jnp.zeros(3, dtype), p)  # the model's static equilibrium
        return jnp.concatenate([self.diff.init(yN, dtype).reshape(-1), x, y, jnp.zeros(3, dtype)])

    def measure(self, m, s, p, dt, r_prev, u_prev):
        buf, x_prev, y_prev, c_y = self._unpack(m)
        yN_prev = nominal_y(x_prev, r_prev, p)
        buf, est = self.diff.push(buf, yN_prev, dt)  # (3, order + 1) at the last cycle
        c_y = c_y + dt * (yN_prev - y_prev)
        x, y, _, _ = self.split(s)
        m = jnp.concatenate([buf.reshape(-1), x, y, c_y])
        return m, self.outputs(s, p), jnp.concatenate([s, est[:, 1], est[:, 2], c_y])

    def control(self, xh, r, p):
        """Steps 1-4 of the module docstring at the deformed ``r = x''`` (``xh``: the state plus the
        controller signals of ``measure``; a bare state means ``y_N' = y_N'' = 0``, no integral)."""
        if xh.shape[0] == self.n_x:
            xh = jnp.concatenate([xh, jnp.zeros(9, xh.dtype)])
        x, y, _, yd = self.split(xh[:12])
        yNd, yNdd, c_y = xh[12:15], xh[15:18], xh[18:21]
        yN = nominal_y(x, r, p)
        L = p["Lam_y"]
        y_des = yNdd + L**3 * c_y + 3 * L**2 * (yN - y) + 3 * L * (yNd - yd)
        h, _ = spring_force(x, y, p["k_hat"], p["L0_hat"])
        return p["m_y_hat"] * (y_des - _gvec(p["g_hat"], x[0])) + h


def build(cfg: Config):
    if len(cfg.x0) != 3:
        raise ValueError("x0 needs 3 components")
    return build_plant(
        TwoMass, cfg, x0=tuple(cfg.x0), diff=PolynomialDifferentiator(order=4, half_width=cfg.half_width)
    )
