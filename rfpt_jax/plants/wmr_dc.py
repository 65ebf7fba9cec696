"""Wheeled mobile robot driven by two DC motors, with an order-reduced RFPT controller (thesis 6.2,
(6.4)-(6.13)).

State ``(x, y, theta, qr', ql', Qe_r, Qe_l)``: the pose of the axle centre, the wheel speeds
[rad/s] and the motors' electromagnetic torques [N m]; inputs the voltages ``(U_r, U_l)``;
controlled outputs ``X = (x, y, theta)`` (three outputs, two inputs: underactuated).

**Exact plant**:

* kinematics (6.4)/(6.5): ``x' = r/2 (qr' + ql') cos th``, ``y' = r/2 (qr' + ql') sin th``,
  ``th' = r/(2D) (qr' - ql')``;
* cart (6.9): ``M r^2/2 (qr'' + ql'') = T_r + T_l``, ``I r^2/(2 D^2) (qr'' - ql'') = T_r - T_l``;
* motors (6.10), literal gear placement, **load sign corrected** (the printed ``+T/nu``
  makes the effective inertia ``Th nu - M r^2/(2 nu)`` negative):
  ``Th nu q'' = Qe - T/nu - b nu q'``, ``Qe' = (-R Qe - K^2 nu q' + K U) / L``.
  With the wheel torques of (6.9) this is the 2x2 system ``(Th nu 1 + A/nu) q'' = Qe - b nu q'``,
  ``A = [[a + c, a - c], [a - c, a + c]]``, ``a = M r^2/4``, ``c = I r^2/(4 D^2)``: positive
  definite (tested). The coil time constant is ``L/R = 0.5 s``: the plant is of 3rd order from
  ``U`` to the pose.

**Controller** (order reduction): (6.6) PID on ``X`` gives ``X''_Des``; (6.7)
least squares over the wheel accelerations (the solution does not depend on ``kappa``):
``s = qr'' + ql'' = (2/r)(cos th x'' + sin th y'')`` (the centripetal terms cancel),
``d = qr'' - ql'' = (2D/r) th''`` (:meth:`allocate`); the RFPT map (6.12) deforms these wheel
accelerations (the engine's allocation feature: deformation space = wheel accelerations, the
realized ones are ``allocate`` of the realized ``X''``, exactly); then (6.9) with the model ``M^,
I^`` gives the torques, the motor's mechanical equation ``Qe_Des``, and (6.11) the voltage
``U = (R/K) Qe_Des + K nu q'`` (the steady state of the electrical equation, ``Qe' = 0``).
The thesis states only ``M, I`` as approximate (``M^ = 25``, ``I^ = 15``); motor parameters
are exact in the model unless set (``R_hat``, ``L`` does not enter, ``K_hat``).

Because ``U`` acts on ``Qe'`` only, the realized ``q''`` of a cycle does not react to that
cycle's ``U`` (the map works through the coil lag, which is what the order reduction means).

**Not reproduced** (claim of Figs 6.28-6.34): with the printed ``B_c = -1, K_c = 1e8,
A_c = 5e-9`` the adaptive loop diverges in this discrete-time reading (1 ms Euler, response =
realized ``q''(t_n)``): the map is an integrator on ``h`` (per-cycle gain ``A K = 0.5``) acting
through the coil integrator, a loop near ``sqrt(0.5 * 3e-3) / dt ~ 39 rad/s`` whose damping
(``R/L = 2/s``: ``zeta ~ 0.03``) is less than the phase of the one-cycle delays; with small ``A_c``
the slow map integrator destabilises the ``Lam = 1/s`` kinematic loop instead (period ~3 s).
The non-adaptive order-reduced controller tracks (RMS errors ~0.06 m, 0.05 m, 0.05 rad).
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


class Config(CartConfig):
    """``plant: {name: wmr_dc, ...}``; defaults are the thesis values (load sign: ours)."""

    M: float = Field(20.0, gt=0)
    I: float = Field(10.0, gt=0)
    M_hat: float = Field(25.0, gt=0)
    I_hat: float = Field(15.0, gt=0)


def wheel_torque_matrix(M, I, r, D):
    """``T = A q''`` from (6.9)."""
    J = dc_drive.drive_jacobian(r, D, 1.0)
    return dc_drive.wheel_inertia(jnp.diag(jnp.stack([M, I])), J)


@dataclass(frozen=True)
class WmrDC(DrivenCart):
    pose0: tuple = (0.0, 0.0, 0.0)

    output_names = ("x", "y", "theta")
    units = {"t": "s", "x": "m", "y": "m", "theta": "rad", "U_r": "V", "U_l": "V"}

    def effective_inertia(self, p):
        """``Th nu 1 + A/nu`` (positive definite with the corrected load sign)."""
        return dc_drive.effective_inertia(wheel_torque_matrix(p["M"], p["I"], p["r"], p["D"]), p)

    def wheel_accelerations(self, s, p):
        w, Qe = s[3:5], s[5:7]
        A = wheel_torque_matrix(p["M"], p["I"], p["r"], p["D"])
        return dc_drive.wheel_accelerations(A, jnp.zeros_like(w), Qe, w, p)

    def dynamics(self, s, u, p):
        th, w, Qe = s[2], s[3:5], s[5:7]
        v = 0.5 * p["r"] * (w[0] + w[1])
        om = 0.5 * p["r"] / p["D"] * (w[0] - w[1])
        qdd = self.wheel_accelerations(s, p)
        Qd = dc_drive.coil_rate(Qe, w, u, p)
        return jnp.concatenate([jnp.stack([v * jnp.cos(th), v * jnp.sin(th), om]), qdd, Qd])

    def outputs(self, s, p):
        th, w = s[2], s[3:5]
        v = 0.5 * p["r"] * (w[0] + w[1])
        om = 0.5 * p["r"] / p["D"] * (w[0] - w[1])
        vel = jnp.stack([v * jnp.cos(th), v * jnp.sin(th), om])
        return jnp.stack([s[0:3], vel], axis=-1)

    def response(self, s, sdot, p):
        """(6.5): ``X''`` from the wheel accelerations in ``sdot``."""
        th, w, qdd = s[2], s[3:5], sdot[3:5]
        r, D = p["r"], p["D"]
        vs, acc = 0.5 * r * (w[0] + w[1]), 0.5 * r * (qdd[0] + qdd[1])
        om = 0.5 * r / D * (w[0] - w[1])
        c, sn = jnp.cos(th), jnp.sin(th)
        return jnp.stack([acc * c - vs * sn * om, acc * sn + vs * c * om, 0.5 * r / D * (qdd[0] - qdd[1])])

    def allocate(self, s, X2, p):
        """(6.7): least-squares wheel accelerations for ``X'' = (x'', y'', th'')`` (any kappa)."""
        th, r, D = s[2], p["r"], p["D"]
        ssum = (2.0 / r) * (jnp.cos(th) * X2[0] + jnp.sin(th) * X2[1])
        diff = (2.0 * D / r) * X2[2]
        return jnp.stack([0.5 * (ssum + diff), 0.5 * (ssum - diff)])

    def control_d(self, s, qdd, p):
        """(6.9) with ``M^, I^``, the motor's mechanical equation, and (6.11)."""
        T = wheel_torque_matrix(p["M_hat"], p["I_hat"], p["r"], p["D"]) @ qdd
        return dc_drive.steady_voltage(T, qdd, s[3:5], p)


def build(cfg: Config):
    return build_cart(WmrDC, cfg)
