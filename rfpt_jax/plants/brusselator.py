"""Brusselator with decoupled dosing, 2nd-order control (thesis 3.2.3).

State ``(A, B, X, Y)`` [mole/L]; inputs the dosing rates ``u_A, u_B >= 0`` [mole/(L s)];
controlled outputs ``X, Y``. **Exact plant** (3.8) (the text cites "(3.10)"), ``k1..k4 = 1``::

    X' = k1 A - k2 B X + k3 X^2 Y - k4 X      Y' = k2 B X - k3 X^2 Y
    A' = -k1 A + u_A                          B' = -k2 B X + u_B

``u`` enters only ``A', B'``, so ``X, Y`` are of relative degree 2: the controlled response is
``(X'', Y'')``, computed along the state derivative (``response``: the directional derivative of
``(X', Y')``). **Model**: the same with ``k~ = (0.8, 0.9, 0.7, 0.6)``; ``(X'', Y'')`` is affine in
``u`` (``X'' = k1 u_A - k2 X u_B + cX``, ``Y'' = k2 X u_B + cY``), its inverse is solved
exactly and then **truncated**: ``u < 0 -> 0`` (3.2.3 "completed with truncations for the negative
values"). Concentrations: a derivative that would make a zero concentration negative is set to 0
and Euler substeps are projected onto ``>= 0`` (our choice). ``df/dr ~ [[1.25, 0.139], [0, 1.111]]``
(unclipped): ``B_c = -1`` with ``K_c > 0``.

:class:`ChemicalPlant` holds what both Brusselators share (outputs and response of a
relative-degree-2 chemical plant given ``rates(x, p)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import Plant, PlantConfig, build_plant

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

K_EXACT = (1.0, 1.0, 1.0, 1.0)
K_MODEL = (0.8, 0.9, 0.7, 0.6)


def reaction_rates(A, B, X, Y, k):
    """Reaction terms of ``(A', B', X', Y')`` of (3.8)/(3.16) without inflows, ``k = (k1..k4)``."""
    k1, k2, k3, k4 = k
    r1, r2, r3 = k1 * A, k2 * B * X, k3 * X * X * Y
    return -r1, -r2, r1 - r2 + r3 - k4 * X, r2 - r3


@dataclass(frozen=True)
class ChemicalPlant(Plant):
    """Mixin for a relative-degree-2 chemical plant: subclasses give ``rates(x, p, k)`` (the
    first derivatives of the outputs as functions of the state) and ``out_idx`` (the state
    indices of the outputs)."""

    order = 2
    n_conc = 4  # leading state components that are concentrations (>= 0)

    @property
    def n_out(self) -> int:
        return len(self.output_names)  # type: ignore[attr-defined]

    @property
    def n_u(self) -> int:
        return len(self.input_names)  # type: ignore[attr-defined]

    def initial_state(self, p, dtype):
        return jnp.asarray(self.x0, dtype)

    def exact_k(self, p):
        return tuple(p[f"k{i}"] for i in range(1, 5))

    def model_k(self, p):
        return tuple(p[f"k{i}_model"] for i in range(1, 5))

    def outputs(self, x, p):
        y = jnp.stack([x[i] for i in self.out_idx])
        return jnp.stack([y, self.rates(x, p, self.exact_k(p))], axis=-1)

    def response(self, x, xdot, p):
        """``(X'', Y'')`` along ``x' = xdot`` (held inputs constant)."""
        return jax.jvp(lambda x_: self.rates(x_, p, self.exact_k(p)), (x,), (xdot,))[1]

    def model_response(self, x, u, p):
        """``(X'', Y'')`` of the controller's model at state ``x`` and input ``u``."""
        k = self.model_k(p)
        x = self.model_state(x, u, p)
        xdot = self.model_dynamics(x, u, p, k)
        return jax.jvp(lambda x_: self.rates(x_, p, k), (x,), (xdot,))[1]

    def model_state(self, x, u, p):
        """The state the controller's model starts from at input ``u`` (a held-input plant: after its ``hold``)."""
        return x

    def nonneg(self, x, xdot):
        """A concentration at 0 does not decrease (our choice)."""
        c, cd = x[: self.n_conc], xdot[: self.n_conc]
        return xdot.at[: self.n_conc].set(jnp.where((c <= 0) & (cd < 0), 0.0, cd))

    def project(self, x, p):
        return x.at[: self.n_conc].set(jnp.maximum(x[: self.n_conc], 0.0))

    def is_valid(self, x, p):
        return jnp.asarray(True)


class RateConstants(PlantConfig):
    """Exact and model rate constants of the Brusselator reactions (thesis 3.2.3: ``k = 1``,
    ``k~ = (0.8, 0.9, 0.7, 0.6)``), shared by both Brusselator plants."""

    k1: float = 1.0
    k2: float = 1.0
    k3: float = 1.0
    k4: float = 1.0
    k1_model: float = 0.8
    k2_model: float = 0.9
    k3_model: float = 0.7
    k4_model: float = 0.6


class Config(RateConstants):
    """``plant: {name: brusselator, ...}``; defaults: thesis rate constants, our initial state."""

    x0: list[float] = Field(
        [1.0, 1.0, 1.0, 1.0],
        min_length=4,
        max_length=4,
        description="initial (A, B, X, Y) [mole/L] (n.g.; default: the equilibrium at u = (1, 1))",
    )


@dataclass(frozen=True)
class BrusselatorDosing(ChemicalPlant):
    x0: tuple = (1.0, 1.0, 1.0, 1.0)

    n_x = 4
    out_idx = (2, 3)
    output_names = ("X", "Y")
    input_names = ("u_A", "u_B")
    units = {"t": "s", "X": "mol/L", "Y": "mol/L", "u_A": "mol/(L s)", "u_B": "mol/(L s)"}

    def rates(self, x, p, k):
        A, B, X, Y = x
        return jnp.stack(reaction_rates(A, B, X, Y, k)[2:])

    def model_dynamics(self, x, u, p, k):
        A, B, X, Y = x
        dA, dB, dX, dY = reaction_rates(A, B, X, Y, k)
        return jnp.stack([dA + u[0], dB + u[1], dX, dY])

    def dynamics(self, x, u, p):
        return self.nonneg(x, self.model_dynamics(x, u, p, self.exact_k(p)))

    def control(self, x, r, p):
        """Inverse of the model's ``(X'', Y'')`` (affine in ``u``), then ``u >= 0``."""
        f = lambda u: self.model_response(x, u, p)  # noqa: E731
        u_zero = jnp.zeros(2, x.dtype)
        J = jax.jacfwd(f)(u_zero)  # [[k1, -k2 X], [0, k2 X]]
        return jnp.maximum(jnp.linalg.solve(J, r - f(u_zero)), 0.0)


def build(cfg: Config):
    return build_plant(BrusselatorDosing, cfg, x0=tuple(cfg.x0))
