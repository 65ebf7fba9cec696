"""Van der Pol oscillator with a tanh spring, 1 DoF (thesis 4.3).

**Exact** (4.7): ``m q'' + k tanh(q/w) + b (q^2 - d) q' = F`` with ``k = 1``, ``b = 2``,
``m = 5``, ``w = 5``, ``d = 2``.
**Approximate model** (4.8): ``m_hat q'' + k_hat q + b_hat q' = F`` with ``m_hat = 1``,
``b_hat = 20``, ``k_hat = 10``; its inverse ``F = m_hat r + k_hat q + b_hat q'`` computes the
control from the required acceleration ``r``. ``df/dr = m_hat/m = 0.2``.
Initial state: not given; default ``q(0) = 0``, ``q'(0) = 0`` (set ``q0``/``qd0``).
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
    """``plant: {name: vanderpol, ...}``; defaults are the thesis values."""

    N_Q = 1
    m: float = Field(5.0, gt=0)
    k: float = Field(1.0, ge=0)
    b: float = Field(2.0, ge=0)
    w: float = Field(5.0, gt=0)
    d: float = 2.0
    m_hat: float = Field(1.0, gt=0)
    k_hat: float = 10.0
    b_hat: float = 20.0


@dataclass(frozen=True)
class VanDerPol(MechanicalPlant):
    q0: tuple = (0.0,)
    qd0: tuple = (0.0,)

    n_q = 1
    controlled = (0,)
    coordinate_names = ("q",)
    input_names = ("F",)
    units = {"t": "s", "q": "1", "F": "1"}  # the thesis gives no units

    def mass_matrix(self, q, p):
        return jnp.reshape(p["m"] + 0.0 * q[0], (1, 1))

    def accelerations(self, q, qd, u, p):
        """(4.7) solved for ``q''``."""
        return (u - p["k"] * jnp.tanh(q / p["w"]) - p["b"] * (q * q - p["d"]) * qd) / p["m"]

    def inverse_model(self, q, qd, r, p):
        """Inverse of (4.8): ``F = m_hat r + k_hat q + b_hat q'``."""
        return p["m_hat"] * r + p["k_hat"] * q + p["b_hat"] * qd


def build(cfg: Config):
    return build_mechanical(VanDerPol, cfg)
