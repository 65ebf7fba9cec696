"""TORA-like 2-DoF underactuated plant with an RFPT-based MRAC controller (thesis 4.1.1, 5.1.3).

Coordinates: beam ``q1`` [rad] (the actively driven axle with internal dynamics), dial ``q2``
[rad], cart ``q3`` [m]; inputs ``Q1, Q2`` [N m]; ``Q3 = 0``; controlled outputs ``q2, q3``.

**Exact plant**: the full (4.1) with ``Q3 = 0`` (not the reduced (4.3), whose second row omits
``Theta tan(q1) q1'^2``)::

    [[m L^2 + Th, Th, m L c], [Th, Th, 0], [m L c, 0, m + M]] q'' + [-m L g s, 0, -m L s q1'^2] = [Q1, Q2, 0]

(``s, c = sin q1, cos q1``: the plant's ``shared`` terms, computed once per control cycle). The
system is solved in closed form: row 2 gives ``q1'' + q2'' = Q2/Th``; rows 1 and 3 then form a
2x2 system with determinant ``m L^2 (M + m sin^2 q1) > 0``. The mass matrix is positive
definite for every ``q1`` (its determinant is ``Th m L^2 (M + m sin^2 q1)``); the *reduced*
model (4.3) is singular at ``cos q1 = 0``, so states with ``|q1| >= q1_limit`` count as divergence.
Row 3 is the conservation of horizontal momentum: ``m L sin q1 + (m + M) q3 = const + const t``.

**Reference model** (4.4), used as the controller's inverse model (the MRAC reading):
``Q2 = Th_ref q2''``, ``Q1 = -(M_ref + m_ref) q3''`` (printed mixing of a torque and a force kept).

Parameters (thesis): ``m = 20``, ``M = 30``, ``L = 2``, ``Theta = 20``, ``m_ref = 15``,
``M_ref = 25``, ``Theta_ref = 16``, ``q1(0) = 0``. ``g`` is not given: **we use 9.81**.
At ``q1 = 0`` the response Jacobian ``df/dr`` has eigenvalues about 1.43 and 0.37 (both positive,
so ``B_c K_c < 0`` is the convergent sign choice).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import MechanicalConfig, MechanicalPlant, build_mechanical

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class Config(MechanicalConfig):
    """``plant: {name: tora, ...}``; defaults are the thesis values (g: our choice)."""

    N_Q = 3
    m: float = Field(20.0, gt=0, description="dial mass [kg]")
    M: float = Field(30.0, gt=0, description="cart mass [kg]")
    L: float = Field(2.0, gt=0, description="beam length [m]")
    Theta: float = Field(20.0, gt=0, description="dial inertia [kg m^2]")
    g: float = Field(9.81, ge=0, description="gravity [m/s^2] (not given in the thesis)")
    m_ref: float = Field(15.0, gt=0)
    M_ref: float = Field(25.0, gt=0)
    Theta_ref: float = Field(16.0, gt=0)
    q1_limit: float = Field(1.4, gt=0, lt=1.5707963, description="|q1| at or above this counts as divergence")


@dataclass(frozen=True)
class Tora(MechanicalPlant):
    q0: tuple = (0.0, 0.0, 0.0)
    qd0: tuple = (0.0, 0.0, 0.0)

    n_q = 3
    controlled = (1, 2)
    coordinate_names = ("q1", "q2", "q3")
    input_names = ("Q1", "Q2")
    units = {"t": "s", "q1": "rad", "q2": "rad", "q3": "m", "Q1": "N m", "Q2": "N m"}

    def mass_matrix(self, q, p):
        """(4.1) inertia matrix ``(3, 3)``."""
        m, L, Th = p["m"], p["L"], p["Theta"]
        c = jnp.cos(q[0])
        z = jnp.zeros_like(c)
        return jnp.stack(
            [
                jnp.stack([m * L * L + Th + z, Th + z, m * L * c]),
                jnp.stack([Th + z, Th + z, z]),
                jnp.stack([m * L * c, z, m + p["M"] + z]),
            ]
        )

    def shared(self, x, p):
        """``sin q1``, ``cos q1``: every acceleration needs them (the engine computes them once
        per cycle, :meth:`rfpt_jax.engine.closedloop.ClosedLoop.shared_terms`; the determinant's inverse
        is cheaper to recompute per acceleration than to re-evaluate ``sin`` for it)."""
        return jnp.sin(x[0]), jnp.cos(x[0])

    def accelerations(self, q, qd, u, p, shared=None):
        """(4.1) solved for ``q''`` with ``Q = (u[0], u[1], 0)``; ``shared``: :meth:`shared` of the state."""
        m, M, L, Th, g = p["m"], p["M"], p["L"], p["Theta"], p["g"]
        s, c = self.shared(q, p) if shared is None else shared  # shared reads x[0] = q[0] = q1
        mL = m * L
        inv_det = 1.0 / (mL * L * (M + m * s * s))
        b1 = u[0] + mL * g * s
        b2 = u[1]
        b3 = mL * s * qd[0] * qd[0]
        d12 = b1 - b2  # row1 - row2: m L^2 q1'' + m L c q3'' = b1 - b2
        a1 = ((m + M) * d12 - mL * c * b3) * inv_det
        a3 = (mL * L * b3 - mL * c * d12) * inv_det
        a2 = b2 / Th - a1
        return jnp.stack([a1, a2, a3])

    def inverse_model(self, q, qd, r, p):
        """Reference model (4.4) at the required response ``r = (q2'', q3'')``: ``(Q1, Q2)``."""
        return jnp.stack([-(p["M_ref"] + p["m_ref"]) * r[1], p["Theta_ref"] * r[0]])

    def valid(self, q, qd, p):
        return jnp.abs(q[0]) < p["q1_limit"]


def build(cfg: Config):
    return build_mechanical(Tora, cfg)
