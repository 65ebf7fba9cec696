"""Two DC-motor-driven wheels of a cart: the pieces the wheeled robots share (thesis (6.9)-(6.11),
(6.36)-(6.38)).

**Wheel-space cart inertia.** The wheel speeds ``w = (qr', ql')`` give the forward speed ``v`` and
the yaw rate ``omega`` through ``(v, omega) = J w``, ``J = [[r/2, r/2], [s r/(2D), -s r/(2D)]]``
(``s = +1`` for (6.4), ``s = -1`` for (6.31)). A cart with ``M_c (v', omega')^T = (F, tau)^T + c``
(``F, tau`` the traction force and yaw torque, ``c`` the velocity terms) needs the wheel torques
``T = J^T (M_c J w' - c)`` (virtual work: ``F v + tau omega = T . w``).

**Motors** (identical, (6.10)/(6.36) with the load sign corrected): ``Th nu q'' = Qe - T/nu -
b nu q'``, ``Qe' = (-R Qe - K^2 nu q' + K U) / L``. With the cart: ``(Th nu 1 + A/nu) q'' = Qe -
b nu q' + J^T c / nu``, ``A = J^T M_c J`` (positive definite for a positive definite ``M_c``).
**Controller side** (the order reduction, (6.11)/(6.37)): ``Qe_Des = Th nu q''_Des + T/nu + b nu
q'`` and the steady-state voltage ``U = (R/K) Qe_Des + K nu q'`` (``Qe' = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field, model_validator

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import Plant, PlantConfig, build_plant

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class CartConfig(PlantConfig):
    """Wheel and motor fields of a cart's ``plant:`` section (defaults: thesis 6.2 values; ``*_hat``:
    the model's) and the initial pose."""

    r: float = Field(0.1, gt=0, description="wheel radius [m]")
    D: float = Field(1.0, gt=0, description="wheel-to-centre distance [m]")
    R: float = Field(1.0, gt=0, description="coil resistance [Ohm]")
    L: float = Field(0.5, gt=0, description="coil inductance [H]")
    Th: float = Field(0.01, gt=0, description="rotor inertia [kg m^2]")
    b: float = Field(0.1, ge=0, description="motor viscous friction [N m s/rad]")
    K: float = Field(0.01, gt=0, description="torque constant")
    nu: float = Field(0.1, gt=0, description="gear ratio (6.10) placement")
    R_hat: float = Field(1.0, gt=0)
    K_hat: float = Field(0.01, gt=0)
    b_hat: float = Field(0.1, ge=0)
    pose0: list[float] = [0.0, 0.0, 0.0]

    @model_validator(mode="after")
    def _pose(self):
        if len(self.pose0) != 3:
            raise ValueError("pose0 needs 3 components (the controlled outputs)")
        return self


@dataclass(frozen=True)
class DrivenCart(Plant):
    """Mixin of the two-wheel carts (frozen dataclasses with a field ``pose0``): state ``(pose (3),
    qr', ql', Qe_r, Qe_l)``, inputs the voltages, the least-squares wheel accelerations
    (``allocate``) as the deformation space; subclasses define the kinematics, ``allocate`` and
    ``control_d``."""

    n_x = 7
    n_out = 3
    n_u = 2
    n_d = 2
    order = 2
    input_names = ("U_r", "U_l")

    def initial_state(self, p, dtype):
        return jnp.concatenate([jnp.asarray(self.pose0, dtype), jnp.zeros(4, dtype)])

    def control(self, s, X2, p):
        return self.control_d(s, self.allocate(s, X2, p), p)

    def is_valid(self, s, p):
        return jnp.asarray(True)


def build_cart(cls, cfg: CartConfig, **fields):
    """``build`` of a :class:`DrivenCart`: the static initial pose, scalar params as base values."""
    return build_plant(cls, cfg, pose0=tuple(cfg.pose0), **fields)


def drive_jacobian(r, D, yaw_sign: float):
    """``J`` with ``(v, omega) = J (qr', ql')``."""
    a, c = 0.5 * r, yaw_sign * 0.5 * r / D
    return jnp.stack([jnp.stack([a, a]), jnp.stack([c, -c])])


def wheel_inertia(M_c, J):
    """``A = J^T M_c J``: the cart inertia seen by the wheels (``T = A q'' - J^T c``)."""
    return J.T @ M_c @ J


def effective_inertia(A, p):
    """``Th nu 1 + A/nu`` (positive definite with the corrected load sign)."""
    return p["Th"] * p["nu"] * jnp.eye(2, dtype=A.dtype) + A / p["nu"]


def wheel_accelerations(A, Jc, Qe, w, p):
    """The exact ``q''`` of the motors driving the cart: ``(Th nu 1 + A/nu) q'' = Qe - b nu w + J^T c / nu``."""
    return jnp.linalg.solve(effective_inertia(A, p), Qe - p["b"] * p["nu"] * w + Jc / p["nu"])


def coil_rate(Qe, w, U, p):
    """``Qe' = (-R Qe - K^2 nu q' + K U) / L`` (6.10)."""
    return (-p["R"] * Qe - p["K"] ** 2 * p["nu"] * w + p["K"] * U) / p["L"]


def steady_voltage(T, qdd, w, p):
    """(6.11)/(6.37) with the model's motor: ``Qe_Des`` for the wheel torques ``T`` at ``q''``, then
    ``U = (R^/K^) Qe_Des + K^ nu q'``."""
    nu = p["nu"]
    Qe = p["Th"] * nu * qdd + T / nu + p["b_hat"] * nu * w
    return p["R_hat"] / p["K_hat"] * Qe + p["K_hat"] * nu * w
