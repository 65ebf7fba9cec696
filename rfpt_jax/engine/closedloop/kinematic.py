"""The kinematic block of the loop: the desired response ``r_Des`` from the measured outputs, the
nominal motion and the error integral (the prescription of :mod:`rfpt_jax.controllers.kinematics`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

from rfpt_jax.controllers.kinematics import Nominal, desired_response, fractional_coefficients
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


def per_output(M, cols):
    """``M[i, cols[i]]`` for each row ``i`` (static columns)."""
    if len(set(cols)) == 1:
        return M[:, cols[0]]
    return jnp.stack([M[i, c] for i, c in enumerate(cols)])


@dataclass(frozen=True)
class KinematicBlock:
    """Static structure of the prescription ``(Lam + d/dt)^n e^(rho - n) = 0`` per output.

    ``order``: the plant's ``rho`` (columns of its outputs); ``rhos``, ``ns``: per-output response
    and prescription orders; ``gains``: explicit gains of ``[Int e, e, ..., e^(rho-1)]`` (replace
    ``Lam``); ``frac_terms > 0``: the fractional D term of (3.26) with order ``frac_alpha``.
    """

    nominal: Nominal
    order: int
    rhos: tuple[int, ...]
    ns: tuple[int, ...]
    gains: Optional[tuple[float, ...]]
    feedforward: bool
    frac_alpha: float
    frac_terms: int
    dt: float

    def uses_integral(self) -> tuple[bool, ...]:
        """Per output: the error integral enters the prescription (PID-type or an integral gain)."""
        n_out = len(self.rhos)
        if self.gains is not None:
            return (self.gains[0] != 0,) * n_out
        if self.frac_terms:
            return (True,) * n_out
        return tuple(n == rho + 1 for n, rho in zip(self.ns, self.rhos))

    def initial_history(self, n_out: int, dtype):
        """Past measured errors of the fractional D term ``(n_out, terms - 1)``, else ``()``."""
        return jnp.zeros((n_out, self.frac_terms - 1), dtype) if self.frac_terms else ()

    def desired(self, Y, e_int, t, p, e_hist=()):
        """Measured outputs ``(n_out, rho)``, nominal derivatives ``(n_out, rho + 1)`` and the
        desired response ``r_Des`` at ``t`` from the measured outputs ``Y``."""
        Y = Y[:, : self.order]
        YN = self.nominal.derivatives(t, self.order)
        errors = jnp.concatenate([e_int[:, None], YN[:, : self.order] - Y], axis=1)
        top = per_output(YN, self.rhos)  # y^(rho_i)_N
        top = top if self.feedforward else jnp.zeros_like(top)
        if self.gains is not None:  # explicit gains of [Int e, e, e', ...] (kinematics.gains)
            return Y, YN, top + errors @ jnp.asarray(self.gains, errors.dtype)
        if self.frac_terms:  # (3.26): 3 Lam^(2-alpha) D^alpha e in place of 3 Lam e'
            c = jnp.asarray(fractional_coefficients(self.frac_alpha, self.frac_terms), Y.dtype)
            e = errors[:, 1]
            D = (c[0] * e + e_hist @ c[1:]) / self.dt**self.frac_alpha
            Lam = p["Lam"]
            return Y, YN, top + Lam**3 * e_int + 3 * Lam**2 * e + 3 * Lam ** (2 - self.frac_alpha) * D
        return Y, YN, desired_response(errors, top, p["Lam"], self.ns, self.rhos)

    def next_integral(self, e_int, Y, YN):
        """``Int e += dt (y_N - y)`` where the integral is used; else it stays 0 (no neutral mode)."""
        used = self.uses_integral()
        if all(used):
            return e_int + self.dt * (YN[:, 0] - Y[:, 0])
        if any(used):
            return jnp.where(jnp.asarray(used), e_int + self.dt * (YN[:, 0] - Y[:, 0]), 0.0)
        return jnp.zeros_like(e_int)

    def next_history(self, e_hist, Y, YN):
        """Shift the fractional term's error history by this cycle's error."""
        if not self.frac_terms:
            return e_hist
        return jnp.concatenate([(YN[:, 0] - Y[:, 0])[:, None], e_hist[:, :-1]], axis=1)
