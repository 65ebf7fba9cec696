"""Caster-supported cart with two DC-motor-driven wheels and an offset mass centre, order-reduced
RFPT control of the axle midpoint (thesis 6.4, (6.31), (6.37), (6.40)-(6.58)).

State ``(qv, R1, R2, qr', ql', Qe_r, Qe_l)``: the orientation, the axle midpoint ``R`` (the
tracked point; the mass centre is elsewhere), the wheel speeds and the motors' electromagnetic
torques; inputs the voltages ``(U_r, U_l)``; controlled ``xi = (qv, R1, R2)`` (three outputs, two
inputs). The plant is of 3rd order from ``U`` to ``xi`` (the coils), the controller of 2nd order.

**Kinematics** (6.31)/(6.40)/(6.41), the sign convention of 6.4 (not that of (6.4)):
``R1' = v sin qv``, ``R2' = -v cos qv``, ``qv' = omega``, ``v = r (qr' + ql')/2``,
``omega = -(r/D)(qr' - ql')/2``; the axle lies along ``x1`` at ``qv = 0``.

**Exact dynamics**: (6.39) is garbled; we use a first-principles offset-CoM model
(re-derived here by Newton-Euler): with the mass centre at ``a`` along the heading and ``b`` along
the axle (towards the right wheel) in the body frame, ``F = (T_r + T_l)/r``, ``tau = D (T_l - T_r)/r``
(the right wheel sits at ``+D`` along the axle, so it turns the cart towards ``-qv``)::

    M (v' - b omega' - a omega^2) = F
    (I_c + M (a^2 + b^2)) omega' - M b v' + M a omega v = tau

``M_c = [[M, -M b], [-M b, I_c + M (a^2 + b^2)]]`` is positive definite (``det = M (I_c + M a^2)``).
The offset ``(S1, S2)`` of 6.4.5 is given in the initial position (``qv = 0``: heading ``-x2``, axle
``+x1``), hence ``a = -S2``, ``b = S1``; ``I_c = Th11 + Th22`` (planar body, perpendicular axes;
our choice). Motors: :mod:`rfpt_jax.plants.components.dc_drive` (as the 6.2 robot, load sign corrected).

**Controller**: the kinematic block on ``xi`` gives ``xi''_Des`` (PID (6.43), PD (6.44) with
``Lam^2``); (6.56)-(6.58) (with the ``r`` factor the printed (6.56) lacks) give the
least-squares wheel accelerations (:meth:`allocate`; ``kappa1`` cancels; static weights
``kappa2, kappa3`` or the dynamic ``kappa20 sin^2 qv``, ``kappa30 cos^2 qv``); the RFPT map deforms
them (deformation space = wheel accelerations, like ``wmr_dc``); the model (mass centre on the axle
midpoint, ``Th11^, Th22^, M^``, motor ``b^, R^, K^``) gives the torques and (6.37) the voltage.

**Measured** (``configs/caster_cart.yaml``, README): the voltage acts on ``Qe'`` only, so the
realized ``q''`` does not react within the cycle and the map works as an integrator through the
coil lag ``L/R``. With the printed ``L = 0.5 H`` (``L/R = 0.5 s``) no ``A_c`` gives a physical run
(small ``A_c``: the cart is lost; ``A_c >= 1e-4``: tracking by deformed accelerations of the order
of ``K_c``, ~1e5 V): **not reproduced**. With ``L <= 0.1 H`` the adaptive controller tracks the
axle midpoint 40-400x better than the non-adaptive one at ~27 V (``A_c`` 3e-7 .. 3e-5).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.components import dc_drive
from rfpt_jax.plants.components.dc_drive import CartConfig, DrivenCart, build_cart

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

YAW = -1.0  # (6.31): qv' = -(r/D)(qr' - ql')/2


class Config(CartConfig):
    """``plant: {name: caster_cart, ...}``; defaults are the thesis values of 6.4.5."""

    M: float = Field(2.0, gt=0, description="mass [kg]")
    Th11: float = Field(5.0, gt=0, description="inertia tensor element [kg m^2]")
    Th22: float = Field(6.0, gt=0)
    S1: float = Field(0.3, description="mass-centre offset along the axle at qv = 0 [m]")
    S2: float = Field(0.4, description="mass-centre offset along x2 at qv = 0 [m]")
    M_hat: float = Field(2.5, gt=0)
    Th11_hat: float = Field(7.0, gt=0)
    Th22_hat: float = Field(8.0, gt=0)
    S1_hat: float = 0.0
    S2_hat: float = 0.0
    b_hat: float = Field(0.05, ge=0)
    R_hat: float = Field(1.5, gt=0)
    K_hat: float = Field(0.02, gt=0)
    kappa2: float = Field(1.0, gt=0, description="least-squares weight of the x1 error (6.49)")
    kappa3: float = Field(1.0, gt=0, description="least-squares weight of the x2 error (6.49)")
    dynamic_weights: bool = Field(False, description="kappa2 = kappa2 sin^2 qv, kappa3 = kappa3 cos^2 qv")


def cart_matrices(M, I_c, a, b, v, omega):
    """``M_c`` and ``c`` of ``M_c (v', omega')^T = (F, tau)^T + c`` (module docstring)."""
    M_c = jnp.stack([jnp.stack([M, -M * b]), jnp.stack([-M * b, I_c + M * (a * a + b * b)])])
    return M_c, jnp.stack([M * a * omega * omega, -M * a * omega * v])


@dataclass(frozen=True)
class CasterCart(DrivenCart):
    pose0: tuple = (0.0, 0.0, 0.0)
    dynamic_weights: bool = False

    output_names = ("qv", "R1", "R2")
    units = {"t": "s", "qv": "rad", "R1": "m", "R2": "m", "U_r": "V", "U_l": "V"}

    def _speeds(self, w, p):
        J = dc_drive.drive_jacobian(p["r"], p["D"], YAW)
        return J, J @ w

    def torques(self, s, qdd, p, hat: str = ""):
        """Wheel torques ``T = J^T (M_c J q'' - c)`` of the exact cart (``hat=""``) or the model (``"_hat"``)."""
        J, (v, om) = self._speeds(s[3:5], p)
        M_c, c = cart_matrices(p["M" + hat], p["Th11" + hat] + p["Th22" + hat], -p["S2" + hat], p["S1" + hat], v, om)
        return J.T @ (M_c @ (J @ qdd) - c)

    def inertia(self, s, p, hat: str = ""):
        """``A = J^T M_c J`` (the velocity-free part of :meth:`torques`)."""
        J, _ = self._speeds(s[3:5], p)
        M_c, _ = cart_matrices(p["M" + hat], p["Th11" + hat] + p["Th22" + hat], -p["S2" + hat], p["S1" + hat], 0.0, 0.0)
        return dc_drive.wheel_inertia(M_c, J)

    def wheel_accelerations(self, s, p):
        w, Qe = s[3:5], s[5:7]
        bias = -self.torques(s, jnp.zeros_like(w), p)  # J^T c
        return dc_drive.wheel_accelerations(self.inertia(s, p), bias, Qe, w, p)

    def dynamics(self, s, u, p):
        qv, w, Qe = s[0], s[3:5], s[5:7]
        _, (v, om) = self._speeds(w, p)
        qdd = self.wheel_accelerations(s, p)
        return jnp.concatenate(
            [jnp.stack([om, v * jnp.sin(qv), -v * jnp.cos(qv)]), qdd, dc_drive.coil_rate(Qe, w, u, p)]
        )

    def outputs(self, s, p):
        qv = s[0]
        _, (v, om) = self._speeds(s[3:5], p)
        return jnp.stack([s[0:3], jnp.stack([om, v * jnp.sin(qv), -v * jnp.cos(qv)])], axis=-1)

    def response(self, s, sdot, p):
        """(6.41): ``xi''`` from the wheel accelerations in ``sdot``."""
        qv = s[0]
        J, (v, om) = self._speeds(s[3:5], p)
        acc, om_d = J @ sdot[3:5]
        sn, c = jnp.sin(qv), jnp.cos(qv)
        return jnp.stack([om_d, acc * sn + v * c * om, -acc * c + v * sn * om])

    def weights(self, qv, p):
        sn2, c2 = jnp.sin(qv) ** 2, jnp.cos(qv) ** 2
        if self.dynamic_weights:
            return p["kappa2"] * sn2, p["kappa3"] * c2
        return p["kappa2"], p["kappa3"]

    def allocate(self, s, X2, p):
        """(6.56)-(6.58): least-squares wheel accelerations for ``xi'' = (qv'', R1'', R2'')``."""
        qv, r, D = s[0], p["r"], p["D"]
        _, (v, om) = self._speeds(s[3:5], p)
        k2, k3 = self.weights(qv, p)
        sn, c = jnp.sin(qv), jnp.cos(qv)
        q_minus = -(2.0 * D / r) * X2[0]
        q_plus = 2.0 * (k2 * sn * X2[1] - k3 * c * X2[2] + (k3 - k2) * v * om * sn * c) / (r * (k2 * sn**2 + k3 * c**2))
        return jnp.stack([0.5 * (q_plus + q_minus), 0.5 * (q_plus - q_minus)])

    def control_d(self, s, qdd, p):
        """The model's torques (mass centre on the axle midpoint) and the voltage of (6.37)."""
        return dc_drive.steady_voltage(self.torques(s, qdd, p, "_hat"), qdd, s[3:5], p)


def build(cfg: Config):
    return build_cart(CasterCart, cfg, dynamic_weights=cfg.dynamic_weights)
