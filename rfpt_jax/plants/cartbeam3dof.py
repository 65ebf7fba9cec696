"""3-DoF cart, beam and hamper, fully actuated, RFPT-based MRAC (thesis 3.1.3-3.1.4).

Coordinates: beam rotation ``q1`` [rad], hamper rotation ``q2`` [rad] (its mass centre on its
axle), cart ``q3`` [m]; inputs ``Q1, Q2`` [N m], ``Q3`` [N]; all three controlled.

**Dynamics** (3.6) (the text cites (4.1); the matrix is the same)::

    [[m L^2 + Th, Th, m L c], [Th, Th, 0], [m L c, 0, m + M]] q'' + [-m L g s, 0, -m L s q1'^2] = Q

(``s, c = sin q1, cos q1``). Actual ``M = 30``, ``m = 10``, ``L = 2``, ``Th = 20``, ``g = 10``;
**reference model** (same form) ``M^ = 60``, ``m^ = 20``, ``L^ = 2.5``, ``Th^ = 50``, ``g^ = 8``,
used as the controller's inverse model ``Q = M^(q) r + bias^(q, q')`` (the MRAC reading),
so ``df/dr = M(q)^-1 M^(q)`` (eigenvalues about 3.23, 2.5, 1.93 at ``q1 = 0``).

**Noisy observation** (3.1.3: "zero mean", distribution and level not given): the controller
sees ``f + noise * N(0, 1)`` per component and cycle (``observe_noise``), drawn with the key
``fold_in(fold_in(key(run.seed), grid index), cycle)``: independent of chunking and resuming.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import MechanicalConfig, MechanicalPlant, build_mechanical

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


class Config(MechanicalConfig):
    """``plant: {name: cartbeam3dof, ...}``; defaults are the thesis values (noise level: ours)."""

    N_Q = 3
    M: float = Field(30.0, gt=0, description="cart mass [kg]")
    m: float = Field(10.0, gt=0, description="hamper mass [kg]")
    L: float = Field(2.0, gt=0, description="beam length [m]")
    Theta: float = Field(20.0, gt=0, description="hamper inertia [kg m^2]")
    g: float = 10.0
    M_ref: float = Field(60.0, gt=0)
    m_ref: float = Field(20.0, gt=0)
    L_ref: float = Field(2.5, gt=0)
    Theta_ref: float = Field(50.0, gt=0)
    g_ref: float = 8.0
    noise: float = Field(0.0, ge=0, description="std of the observation noise on q'' [rad/s^2, m/s^2]")


def _mass_and_bias(q, qd, M, m, L, Th, g):
    """Mass matrix and the velocity/gravity terms of (3.6)."""
    s, c = jnp.sin(q[0]), jnp.cos(q[0])
    mLc = m * L * c
    Mq = jnp.stack(
        [jnp.stack([m * L * L + Th, Th, mLc]), jnp.stack([Th, Th, 0.0 * c]), jnp.stack([mLc, 0.0 * c, m + M + 0.0 * c])]
    )
    bias = jnp.stack([-m * L * g * s, 0.0 * s, -m * L * s * qd[0] * qd[0]])
    return Mq, bias


@dataclass(frozen=True)
class CartBeam3DoF(MechanicalPlant):
    q0: tuple = (0.0, 0.0, 0.0)
    qd0: tuple = (0.0, 0.0, 0.0)

    n_q = 3
    controlled = (0, 1, 2)
    coordinate_names = ("q1", "q2", "q3")
    input_names = ("Q1", "Q2", "Q3")
    units = {"t": "s", "q1": "rad", "q2": "rad", "q3": "m", "Q1": "N m", "Q2": "N m", "Q3": "N"}

    def mass_matrix(self, q, p):
        return _mass_and_bias(q, jnp.zeros(3, q.dtype), p["M"], p["m"], p["L"], p["Theta"], p["g"])[0]

    def accelerations(self, q, qd, u, p):
        """(3.6) solved for ``q''`` (actual parameters)."""
        Mq, bias = _mass_and_bias(q, qd, p["M"], p["m"], p["L"], p["Theta"], p["g"])
        return jnp.linalg.solve(Mq, u - bias)

    def inverse_model(self, q, qd, r, p):
        """Reference model: (3.6) with the ``*_ref`` parameters at the required accelerations ``r``."""
        Mq, bias = _mass_and_bias(q, qd, p["M_ref"], p["m_ref"], p["L_ref"], p["Theta_ref"], p["g_ref"])
        return Mq @ r + bias

    def observe_noise(self, f, x, key, p):
        """The observed response: ``f + noise * N(0, 1)`` (drawn in float32 and cast, so float32 and
        float64 runs see the same noise)."""
        return f + p["noise"] * jax.random.normal(key, f.shape, jnp.float32).astype(f.dtype)


def build(cfg: Config):
    return build_mechanical(CartBeam3DoF, cfg)
