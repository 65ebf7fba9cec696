"""Brusselator with input coupling (dilution) in a CSTR (thesis 3.2.4-3.2.6).

State ``(A, B, X, Y, W_A, W_B)``: concentrations [mole/L] and the held inflows [L/s] (zero-order
hold, ``W_A' = W_B' = 0`` within a cycle, stored by ``hold`` at the start of each cycle: the
output derivatives ``X', Y'`` depend on the inflows through the dilution). Inflows of reagents
with inlet concentrations ``rho_A, rho_B``; the egress ``W = W_A + W_B`` keeps ``V`` constant. **Plant** (3.16)::

    A' = -k1 A + (rho_A - A) W_A / V - A W_B / V
    B' = -k2 B X + (rho_B - B) W_B / V - B W_A / V
    X' = k1 A - k2 B X + k3 X^2 Y - k4 X - X W / V
    Y' = k2 B X - k3 X^2 Y - Y W / V

exact ``k = 1``, model ``k~ = (0.8, 0.9, 0.7, 0.6)``. ``X', Y'`` contain only ``W_A + W_B``: 2nd-order
control of ``(X'', Y'')`` ("response": the directional derivative of ``(X', Y')`` with ``W`` held).

**Inverse model** (in place of the garbled (3.17)-(3.23)): with ``S = W_A + W_B``,
``X'' = cX + aX . W + X S^2 / V^2`` and ``Y'' = cY + aY . W + Y S^2 / V^2`` (``c, a``: value and
gradient at ``W = 0``, taken by forward-mode differentiation of the model, which is exactly the
our ``aX, bX, cX, ...``); ``Y X'' - X Y''`` is affine in ``W`` and gives
``W_B = p - q W_A``; substituted into ``Y''``: ``a2 W_A^2 + a1 W_A + a0 = 0``, the ``+`` root.
Fallbacks (n.g.): a negative discriminant is clamped at 0 (``discriminant`` reports it);
``|a2|`` tiny uses the linear root; then both inflows are cut below 0.

Open, our choices: ``V = 1 L``, ``rho_A = rho_B = 10 mole/L`` (about 10x the working
concentrations); initial ``A = B = 0``, ``X = 0.5``, ``Y = 0.2``, inflows 0 before ``t = 0``
(``W0``). The kinematic block sees ``X', Y'`` with the inflows of the previous cycle (what a
sensor sees before the new inflow acts), so a jump of the inflows shifts the error derivative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import Field

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import build_plant
from rfpt_jax.plants.brusselator import ChemicalPlant, RateConstants, reaction_rates

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


class Config(RateConstants):
    """``plant: {name: brusselator_cstr, ...}``; thesis rate constants and initial state; V, rho: ours."""

    V: float = Field(1.0, gt=0, description="reactor volume [L] (n.g.)")
    rho_A: float = Field(10.0, gt=0, description="inlet concentration of A [mole/L] (n.g.)")
    rho_B: float = Field(10.0, gt=0, description="inlet concentration of B [mole/L] (n.g.)")
    x0: list[float] = Field([0.0, 0.0, 0.5, 0.2], min_length=4, max_length=4, description="initial (A, B, X, Y)")
    W0: list[float] = Field([0.0, 0.0], min_length=2, max_length=2, description="inflows held before t = 0 [L/s]")


def _tiny(x):
    return jnp.sqrt(jnp.finfo(x.dtype).tiny)


@dataclass(frozen=True)
class BrusselatorCSTR(ChemicalPlant):
    x0: tuple = (0.0, 0.0, 0.5, 0.2)
    W0: tuple = (0.0, 0.0)

    n_x = 6
    out_idx = (2, 3)
    output_names = ("X", "Y")
    input_names = ("W_A", "W_B")
    units = {"t": "s", "X": "mol/L", "Y": "mol/L", "W_A": "L/s", "W_B": "L/s"}

    def initial_state(self, p, dtype):
        return jnp.asarray(tuple(self.x0) + tuple(self.W0), dtype)

    def _derivs(self, x, p, k):
        A, B, X, Y, WA, WB = x
        dA, dB, dX, dY = reaction_rates(A, B, X, Y, k)
        V, S = p["V"], WA + WB
        return jnp.stack(
            [
                dA + ((p["rho_A"] - A) * WA - A * WB) / V,
                dB + ((p["rho_B"] - B) * WB - B * WA) / V,
                dX - X * S / V,
                dY - Y * S / V,
                0.0 * WA,
                0.0 * WB,
            ]
        )

    def rates(self, x, p, k):
        return self._derivs(x, p, k)[2:4]

    def model_dynamics(self, x, u, p, k):
        return self._derivs(self.hold(x, u, p), p, k)

    def dynamics(self, x, u, p):
        """(3.16) with the held inflows of the state (``u`` was stored by ``hold``)."""
        return self.nonneg(x, self._derivs(x, p, self.exact_k(p)))

    def model_state(self, x, u, p):
        return self.hold(x, u, p)

    def hold(self, x, u, p):
        return x.at[4:6].set(u)

    def _quadratic(self, x, r, p):
        """Coefficients of the inverse: ``(q, pp, a2, a1, a0)``."""
        f = lambda W: self.model_response(x, W, p)  # noqa: E731
        W0 = jnp.zeros(2, x.dtype)
        c, (dfW) = jax.jvp(f, (W0,), (jnp.array([1.0, 0.0], x.dtype),))
        _, dfB = jax.jvp(f, (W0,), (jnp.array([0.0, 1.0], x.dtype),))
        X, Y, V2 = x[2], x[3], p["V"] ** 2
        # the gradient at W = 0 of the quadratic part X S^2/V^2 is 0, so dfW, dfB are aX/aY, bX/bY
        a_hat, b_hat, c_hat = Y * dfW[0] - X * dfW[1], Y * dfB[0] - X * dfB[1], Y * c[0] - X * c[1]
        b_safe = jnp.where(jnp.abs(b_hat) > _tiny(x), b_hat, _tiny(x))
        q = a_hat / b_safe
        pp = (Y * r[0] - X * r[1] - c_hat) / b_safe
        a2 = Y * (1.0 - q) ** 2 / V2
        a1 = 2.0 * Y * (1.0 - q) * pp / V2 + dfW[1] - q * dfB[1]
        a0 = Y * pp * pp / V2 + dfB[1] * pp + c[1] - r[1]
        return q, pp, a2, a1, a0

    def discriminant(self, x, r, p):
        """``a1^2 - 4 a2 a0`` of the quadratic for ``W_A`` (negative: no real inflow)."""
        _, _, a2, a1, a0 = self._quadratic(x, r, p)
        return a1 * a1 - 4.0 * a2 * a0

    def control(self, x, r, p):
        q, pp, a2, a1, a0 = self._quadratic(x, r, p)
        disc = jnp.maximum(a1 * a1 - 4.0 * a2 * a0, 0.0)
        quad = jnp.abs(a2) > 1e-12 * (jnp.abs(a1) + 1.0)
        WA = jnp.where(
            quad,
            (-a1 + jnp.sqrt(disc)) / (2.0 * jnp.where(quad, a2, 1.0)),
            -a0 / jnp.where(jnp.abs(a1) > _tiny(x), a1, _tiny(x)),
        )
        WB = pp - q * WA
        return jnp.maximum(jnp.stack([WA, WB]), 0.0)


def build(cfg: Config):
    return build_plant(BrusselatorCSTR, cfg, x0=tuple(cfg.x0), W0=tuple(cfg.W0))
