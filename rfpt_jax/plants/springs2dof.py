"""2-DoF vertically coupled nonlinear springs (thesis 3.1.1-3.1.2, 5.1.2).

Coordinates ``q1, q2`` [m] (vertical positions, gravity along ``+q``), inputs ``Q1, Q2`` [N],
both controlled (fully actuated).

**Exact plant** (3.2), cubic springs::

    m1 (q1'' - g) + k1 (q1 - L1)^3 - k2 (q2 - q1 - L2)^3 + b1 q1' = Q1
    m2 (q2'' - g) + k2 (q2 - q1 - L2)^3 + b2 q2' = Q2

with ``m1 = 20``, ``m2 = 30``, ``g = 9.81``, ``L1 = 0.4``, ``L2 = 0.8``, ``k1 = 120``, ``k2 = 200``,
``b1 = 0.6``, ``b2 = 0.4``.

**Rough model** (3.3), 5th powers, ``m1~ = m2~ = 40``, ``g~ = 11``, ``L1~ = L2~ = 0.3``,
``k1~ = k2~ = 260``, ``b1~ = b2~ = 1``; its inverse at the required accelerations ``r``::

    Q1 = m1~ (r1 - g~) + k1~ (q1 - L1~)^5 - k2~ (q2 - q1 - L2~)^5 + b1~ q1'
    Q2 = m2~ (r2 - g~) + k2~ (q2 - q1 - L2~)^5 + b2~ q2'

so ``df/dr = diag(m1~/m1, m2~/m2) = diag(2, 4/3)`` for every state.

Open in the thesis, our choices (in ``configs/springs2dof*.yaml``): ``dt = 1 ms`` Euler, PID
kinematics with ``Lam = 6/s``, a sinusoidal nominal about the static equilibrium of the exact plant
(``q1 = 2.0``, ``q2 = 3.94`` m), initial state at rest at that equilibrium, 10 s (= 10^4 cycles).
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
    """``plant: {name: springs2dof, ...}``; defaults are the thesis values (3.2), (3.3)."""

    N_Q = 2
    m1: float = Field(20.0, gt=0)
    m2: float = Field(30.0, gt=0)
    g: float = 9.81
    L1: float = 0.4
    L2: float = 0.8
    k1: float = Field(120.0, ge=0)
    k2: float = Field(200.0, ge=0)
    b1: float = Field(0.6, ge=0)
    b2: float = Field(0.4, ge=0)
    m1_hat: float = Field(40.0, gt=0)
    m2_hat: float = Field(40.0, gt=0)
    g_hat: float = 11.0
    L1_hat: float = 0.3
    L2_hat: float = 0.3
    k1_hat: float = 260.0
    k2_hat: float = 260.0
    b1_hat: float = 1.0
    b2_hat: float = 1.0


@dataclass(frozen=True)
class Springs2DoF(MechanicalPlant):
    q0: tuple = (0.0, 0.0)
    qd0: tuple = (0.0, 0.0)

    n_q = 2
    controlled = (0, 1)
    coordinate_names = ("q1", "q2")
    input_names = ("Q1", "Q2")
    units = {"t": "s", "q1": "m", "q2": "m", "Q1": "N", "Q2": "N"}

    def mass_matrix(self, q, p):
        return jnp.diag(jnp.stack([p["m1"] + 0.0 * q[0], p["m2"] + 0.0 * q[1]]))

    def accelerations(self, q, qd, u, p):
        """(3.2) solved for ``q''``."""
        s1 = (q[0] - p["L1"]) ** 3
        s2 = (q[1] - q[0] - p["L2"]) ** 3
        a1 = p["g"] + (u[0] - p["k1"] * s1 + p["k2"] * s2 - p["b1"] * qd[0]) / p["m1"]
        a2 = p["g"] + (u[1] - p["k2"] * s2 - p["b2"] * qd[1]) / p["m2"]
        return jnp.stack([a1, a2])

    def inverse_model(self, q, qd, r, p):
        """Inverse of the rough model (3.3) at the required accelerations ``r``."""
        s1 = (q[0] - p["L1_hat"]) ** 5
        s2 = (q[1] - q[0] - p["L2_hat"]) ** 5
        Q1 = p["m1_hat"] * (r[0] - p["g_hat"]) + p["k1_hat"] * s1 - p["k2_hat"] * s2 + p["b1_hat"] * qd[0]
        Q2 = p["m2_hat"] * (r[1] - p["g_hat"]) + p["k2_hat"] * s2 + p["b2_hat"] * qd[1]
        return jnp.stack([Q1, Q2])


def build(cfg: Config):
    return build_mechanical(Springs2DoF, cfg)
