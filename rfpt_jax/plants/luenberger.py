"""Nonlinear oscillator with a Luenberger observer; only ``q`` is measured (thesis 5.2,
(5.3)-(5.12)).

**Exact plant** (5.3): ``q'' = -k q - b q' - c q'^2 + u`` (the drag as printed, ``c q'^2``; set
``odd_drag = 1`` for ``c q' |q'|``), ``k = 100``, ``b = 10``, ``c`` in {0, 3, 6}.
**Model** (5.4)/(5.5): ``x' = A x + B u``, ``A = [[0, 1], [-k, -b]]``, ``B = [0, 1]^T``, ``C = [1, 0]``.
**Observer** (5.10), part of the plant state ``(q, q', q^, q^')``:
``x^' = A x^ + B u + L (x - x^)`` with scalar ``L = 24``; the full difference ``x - x^`` needs
``x2 = y'`` ("one derivation"). Estimation error ``e' = (A - L I) e`` (5.11), poles (5.12)
``mu^2 + (b + 2L) mu + L (b + L) + k = 0``: ``-29 +- 8.66i``. Choice: the observer is driven
by the *applied* input ``u``.
**Controller**: the kinematic block sees the estimate (``measured``); with ``kinematics.form: pd``,
``Lam = -lambda_1 = 12`` and no nominal feed-forward (``kinematics.feedforward: false``) the
non-adaptive controller ``u = r_Des + k q^ + b q^'`` is exactly (5.7)
``u = uN + K (xN - x^)`` with ``uN = k x1N + b x2N`` (5.6), ``K1 = lambda_1^2 - k = 44``,
``K2 = -b - 2 lambda_1 = 14``. The adaptive one deforms this "response of the approximate
linear model": ``df/dr = 1``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import MechanicalConfig, Plant, build_plant

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class Config(MechanicalConfig):
    """``plant: {name: luenberger, ...}``; defaults are the thesis values (c = 3)."""

    N_Q = 1
    k: float = 100.0
    b: float = 10.0
    c: float = Field(3.0, description="drag coefficient of (5.3)")
    L_obs: float = Field(24.0, description="observer gain L of (5.10)")
    odd_drag: float = Field(0.0, ge=0, le=1, description="1: drag c q'|q'| instead of the printed c q'^2")
    xhat0: list[float] = Field([0.0, 0.0], min_length=2, max_length=2, description="initial estimate")


@dataclass(frozen=True)
class LuenbergerOscillator(Plant):
    q0: tuple = (0.0,)
    qd0: tuple = (0.0,)
    xhat0: tuple = (0.0, 0.0)

    order = 2
    n_x = 4
    n_out = 1
    n_u = 1
    output_names = ("q",)
    input_names = ("u",)
    units = {"t": "s", "q": "1", "u": "1"}  # the thesis gives no units

    def initial_state(self, p, dtype):
        return jnp.asarray(tuple(self.q0) + tuple(self.qd0) + tuple(self.xhat0), dtype)

    def outputs(self, x, p):
        return jnp.reshape(x[:2], (1, 2))

    def measured(self, x, p):
        """What the controller sees: the observer's estimate ``(q^, q^')``."""
        return jnp.reshape(x[2:4], (1, 2))

    def dynamics(self, x, u, p):
        q, qd, xh1, xh2 = x
        drag = jnp.where(p["odd_drag"] > 0.5, qd * jnp.abs(qd), qd * qd)
        qdd = -p["k"] * q - p["b"] * qd - p["c"] * drag + u[0]
        L = p["L_obs"]
        return jnp.stack([qd, qdd, xh2 + L * (q - xh1), -p["k"] * xh1 - p["b"] * xh2 + u[0] + L * (qd - xh2)])

    def response(self, x, xdot, p):
        return xdot[1:2]

    def control(self, x, r, p):
        """Inverse of the linear model at the estimated state: ``u = r + k q^ + b q^'``."""
        return r + p["k"] * x[2] + p["b"] * x[3]

    def is_valid(self, x, p):
        return jnp.asarray(True)


def build(cfg: Config):
    return build_plant(
        LuenbergerOscillator, cfg, q0=tuple(cfg.q0 or ()), qd0=tuple(cfg.qd0 or ()), xhat0=tuple(cfg.xhat0 or ())
    )
