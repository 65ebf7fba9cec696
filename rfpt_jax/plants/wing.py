"""Aeroelastic wing section: plunge ``h``, pitch ``alpha``, trailing-edge flap ``beta`` (thesis
6.1.1, (6.1), (6.2)).

Coordinates ``q = (h [m], alpha [rad], beta [rad])``; input ``u`` [rad], the flap servo command;
controlled output ``beta`` (only ``beta, beta', beta''`` are measurable).

**Exact plant** (6.1), with ``M`` multiplying the *second* derivatives (the printed first
derivatives are a typo)::

    M q'' + C(U) q' + K(U, alpha) q = (0, 0, k_bs) u

    M = [[m_h + m_a + m_b, m_a x_a b + m_b x_b + m_b r_b, m_b r_b],
         [.,  I_a + I_b + m_b r_b^2 + 2 x_b m_b r_b,      I_b + x_b m_b r_b],
         [.,  .,                                          I_b]]           (symmetric)
    C = [[c_h + rho b S Cla U, (1/2 - a) b rho b S Cla U, 0],
         [-rho b^2 S Cma U,    c_a - (1/2 - a) b rho b^2 S Cma U, 0],
         [0, 0, c_bs]]
    K = [[k_h, rho b S Cla U^2, rho b S Clb U^2],
         [0,   k_a(alpha) - rho b^2 S Cma U^2, -rho b^2 S Cmb U^2],
         [0,   0, k_bs]]

**Printed values that give absurd dynamics, and our reading** (our reconstruction):
``k_a(alpha) = 25.55 - 103.19 alpha + 543.24 alpha^2`` (printed "25.55103.19 alpha": a lost minus),
``I_b = 1e-5`` (printed 1e5) and ``c_bs = 4.182e-4`` (printed 4.182e4): with the printed values
the servo's natural frequency would be ``sqrt(k_bs / I_b) ~ 3e-4 rad/s`` and its time constant
``I_b / c_bs`` hours; with ours the flap servo has ``sqrt(k_bs/I_b) = 27.7 rad/s`` and damping
ratio 0.75. Then the linearised open loop is stable at ``U = 10 m/s`` (largest real part
-0.03/s) and flutters at ``U = 14.1 m/s`` (+0.99/s); ``M`` is positive definite (tested).

**Controller model** (6.2): the flap row alone, ``I~ beta'' + c~ beta' + k~ beta = k~ u``:
``u = (I~ r + c~ beta' + k~ beta) / k~`` with ``I~ = I_b_ratio I_b``, ``c~ = c_ratio c_bs``,
``k~ = k_ratio k_bs``. Plain RFPT (adaptive case): ratios 0.8, 0.8, 1 (``df/dr = [M^-1]_33 I~ =
0.800``); MRAC reference model: 2, 1.1, 1 (``df/dr = 2.0`` in the acceleration space).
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
    """``plant: {name: wing, ...}``; defaults are the corrected thesis values (see the module)."""

    N_Q = 3
    m_h: float = Field(6.516, gt=0)
    m_a: float = Field(6.7, gt=0)
    m_b: float = Field(0.537, gt=0)
    x_a: float = 0.21
    x_b: float = 0.233
    r_b: float = 0.0
    a: float = 0.673
    b: float = Field(0.1905, gt=0)
    I_a: float = Field(0.126, gt=0)
    I_b: float = Field(1e-5, gt=0, description="flap inertia (printed 1e5, read 1e-5)")
    c_h: float = Field(27.43, ge=0)
    c_a: float = Field(0.215, ge=0)
    c_bs: float = Field(4.182e-4, ge=0, description="flap servo damping (printed 4.182e4, read 4.182e-4)")
    k_h: float = Field(2844.0, gt=0)
    k_bs: float = Field(7.6608e-3, gt=0)
    k_a0: float = 25.55
    k_a1: float = -103.19
    k_a2: float = 543.24
    rho: float = Field(1.225, ge=0)
    Cla: float = 6.757
    Cma: float = 1.17
    Clb: float = 3.774
    Cmb: float = 2.1
    S: float = Field(0.5945, gt=0)
    U: float = Field(14.1, ge=0, description="free stream velocity [m/s]")
    I_b_ratio: float = Field(0.8, gt=0, description="model flap inertia / I_b (MRAC reference: 2)")
    c_ratio: float = Field(0.8, ge=0, description="model servo damping / c_bs (MRAC reference: 1.1)")
    k_ratio: float = Field(1.0, gt=0, description="model servo stiffness / k_bs")
    h_limit: float = Field(0.5, gt=0, description="|h| above this counts as divergence [m]")
    alpha_limit: float = Field(1.0, gt=0, description="|alpha| above this counts as divergence [rad]")


@dataclass(frozen=True)
class Wing(MechanicalPlant):
    q0: tuple = (0.0, 0.0, 0.0)
    qd0: tuple = (0.0, 0.0, 0.0)

    n_q = 3
    controlled = (2,)
    coordinate_names = ("h", "alpha", "beta")
    input_names = ("u",)
    units = {"t": "s", "h": "m", "alpha": "rad", "beta": "rad", "u": "rad"}

    def mass_matrix(self, q, p):
        """(6.1) inertia matrix (symmetric)."""
        mb, rb, xb, b = p["m_b"], p["r_b"], p["x_b"], p["b"]
        m12 = p["m_a"] * p["x_a"] * b + mb * xb + mb * rb
        m13 = mb * rb
        m22 = p["I_a"] + p["I_b"] + mb * rb * rb + 2.0 * xb * mb * rb
        m23 = p["I_b"] + xb * mb * rb
        z = 0.0 * q[0]
        return jnp.stack(
            [
                jnp.stack([p["m_h"] + p["m_a"] + mb + z, m12 + z, m13 + z]),
                jnp.stack([m12 + z, m22 + z, m23 + z]),
                jnp.stack([m13 + z, m23 + z, p["I_b"] + z]),
            ]
        )

    def forces(self, q, qd, u, p):
        """``B u - C q' - K(alpha) q`` of (6.1)."""
        U, b = p["U"], p["b"]
        rbS = p["rho"] * b * p["S"]
        half_a = (0.5 - p["a"]) * b
        ka = p["k_a0"] + p["k_a1"] * q[1] + p["k_a2"] * q[1] * q[1]
        c_lift = rbS * p["Cla"] * U
        c_mom = rbS * b * p["Cma"] * U
        f1 = -((p["c_h"] + c_lift) * qd[0] + half_a * c_lift * qd[1]) - (
            p["k_h"] * q[0] + c_lift * U * q[1] + rbS * p["Clb"] * U * U * q[2]
        )
        f2 = -(-c_mom * qd[0] + (p["c_a"] - half_a * c_mom) * qd[1]) - (
            (ka - c_mom * U) * q[1] - rbS * b * p["Cmb"] * U * U * q[2]
        )
        f3 = p["k_bs"] * u[0] - p["c_bs"] * qd[2] - p["k_bs"] * q[2]
        return jnp.stack([f1, f2, f3])

    def accelerations(self, q, qd, u, p):
        """(6.1) solved for ``q''``."""
        return jnp.linalg.solve(self.mass_matrix(q, p), self.forces(q, qd, u, p))

    def inverse_model(self, q, qd, r, p):
        """Flap row of (6.2) at ``beta'' = r``: ``u = (I~ r + c~ beta' + k~ beta) / k~``."""
        k = p["k_ratio"] * p["k_bs"]
        return jnp.stack([(p["I_b_ratio"] * p["I_b"] * r[0] + p["c_ratio"] * p["c_bs"] * qd[2] + k * q[2]) / k])

    def valid(self, q, qd, p):
        return (jnp.abs(q[0]) < p["h_limit"]) & (jnp.abs(q[1]) < p["alpha_limit"])


def build(cfg: Config):
    return build_mechanical(Wing, cfg)
