"""4th-order SISO system: a mass driven through a spring (thesis 6.3.1, (6.14)-(6.17)).

State ``x = (q, q', q'', q''')``; input ``F``; controlled output ``q`` with response
``rho = 4``: ``q''''``.

**Exact** (6.14), with the printed "a2 q'" read as ``a2 q''``::

    q'''' = (-a3 q''' - a2 q'' - a1 q' - a0 q + F) / m,   a_k = C(4, k) Omega^(4-k)

(characteristic polynomial ``(s + Omega)^4``: four stable open-loop poles at ``-Omega``).
Thesis: ``Omega = 1``, ``m = 1``.

**Approximate inverse** (6.15): ``F = m~ r + a3~ q''' + a2~ q'' + a1~ q' + a0~ q`` with the same
binomial pattern in ``Omega_mod = 2`` and ``m~ = 3``: ``df/dr = m~/m = 3`` (with
``K_c = -1e9``, ``A_c = 1e-10`` the map slope is ``G'(r*) ~ 1 - 1e-10 1e9 3 = 0.7``).

**Measurement** (``sensor``): ``exact`` (the state itself) or ``polynomial``: only ``q`` is
read, once per cycle, and the polynomial differentiator (:mod:`rfpt_jax.controllers.differentiator`, order
4, ``2 N_p + 1`` points, thesis 9 points: ``half_width = 4``) estimates ``q .. q''''``; the
kinematic block (6.17) and the inverse model (6.15) then use the estimates, and with
``simulation.observe: sensor`` the RFPT map also sees the estimated ``q''''``. Where the
estimate is evaluated (``at``: ``latest`` point of the window or its ``center``, the thesis's
"initial philosophy" with an ``N_p dt`` delay) is open; ``latest`` is our default (the
delayed centre estimate inside a 5th-order loop with ``Lam = 10/s`` costs phase margin).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, Optional

from pydantic import Field, model_validator

from rfpt_jax.controllers.differentiator import PolynomialDifferentiator
from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import Plant, PlantConfig, build_plant

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class Config(PlantConfig):
    """``plant: {name: spring4, ...}``; defaults are the thesis values."""

    m: float = Field(1.0, gt=0, description="mass [kg]")
    Omega: float = Field(1.0, gt=0, description="exact model: (s + Omega)^4 [1/s]")
    m_hat: float = Field(3.0, gt=0, description="model mass m~ (6.15)")
    Omega_mod: float = Field(2.0, gt=0, description="model Omega_mod (6.15) [1/s]")
    x0: Optional[list[float]] = None  # (q, q', q'', q''') at t = 0; default rest at 0
    sensor: Literal["exact", "polynomial"] = "polynomial"
    half_width: int = Field(4, ge=2, description="N_p of the differentiator (2 N_p + 1 points)")
    at: Literal["latest", "center"] = "latest"

    @model_validator(mode="after")
    def _x0(self):
        if self.x0 is None:
            self.x0 = [0.0] * 4
        elif len(self.x0) != 4:
            raise ValueError("x0 needs 4 components (q, q', q'', q''')")
        return self


def binomial_coefficients(Omega):
    """``(a0, a1, a2, a3)`` of ``(s + Omega)^4``."""
    return Omega**4, 4 * Omega**3, 6 * Omega**2, 4 * Omega


@dataclass(frozen=True)
class Spring4(Plant):
    x0: tuple = (0.0, 0.0, 0.0, 0.0)
    sensor: str = "polynomial"
    diff: PolynomialDifferentiator = field(default_factory=PolynomialDifferentiator)

    n_x = 4
    n_out = 1
    n_u = 1
    order = 4
    output_names = ("q",)
    input_names = ("F",)
    units = {"t": "s", "q": "m", "F": "N"}

    def initial_state(self, p, dtype):
        return jnp.asarray(self.x0, dtype)

    def dynamics(self, x, u, p):
        """(6.14) as a chain of integrators."""
        a0, a1, a2, a3 = binomial_coefficients(p["Omega"])
        q4 = (u[0] - a3 * x[3] - a2 * x[2] - a1 * x[1] - a0 * x[0]) / p["m"]
        return jnp.stack([x[1], x[2], x[3], q4])

    def outputs(self, x, p):
        return x[None, :]

    def response(self, x, xdot, p):
        return xdot[3:4]

    def control(self, x, r, p):
        """(6.15) at the required ``r = q''''`` and the (estimated) state ``x``."""
        a0, a1, a2, a3 = binomial_coefficients(p["Omega_mod"])
        return jnp.stack([p["m_hat"] * r[0] + a3 * x[3] + a2 * x[2] + a1 * x[1] + a0 * x[0]])

    def is_valid(self, x, p):
        return jnp.asarray(True)

    # measurement model --------------------------------------------------------------------
    def sensor_init(self, x0, p, dtype):
        if self.sensor == "exact":
            return jnp.zeros(0, dtype)
        return self.diff.init(x0[0], dtype)

    def measure(self, m, x, p, dt, r_prev=None, u_prev=None):
        if self.sensor == "exact":
            return m, x[None, :], x
        m, est = self.diff.push(m, x[0], dt)  # (5,): q .. q''''
        return m, est[None, :], est[:4]


def build(cfg: Config):
    return build_plant(
        Spring4,
        cfg,
        x0=tuple(cfg.x0 or ()),
        sensor=cfg.sensor,
        diff=PolynomialDifferentiator(order=4, half_width=cfg.half_width, at=cfg.at),
    )
