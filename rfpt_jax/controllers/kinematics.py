"""The kinematic block: nominal trajectories and the PID-type error prescription.

**Error prescription** (thesis (3.4), (6.6), (6.17), (6.20)). With the tracking
error ``e = y_N - y`` of a controlled output whose ``rho``-th derivative is the controlled
response (``rho = 2`` for mechanical systems: the response is an acceleration) and
``e^(-1) := Int_0^t e``, the prescription ``(Lam + d/dt)^n e^(rho - n) = 0`` gives the desired
response

    y^(rho)_Des = y^(rho)_N + sum_{j=0}^{n-1} C(n, j) Lam^(n-j) e^(rho - n + j)

Forms (``kinematics.form``): ``pid``: ``n = rho + 1`` (for ``rho = 2`` this is
``q''_N + 3 Lam^2 e + 3 Lam e' + Lam^3 Int e``, (3.4) and the TORA rule of 4.1.1.1); ``pd``:
``n = rho`` (``q''_N + 2 Lam e' + Lam^2 e``, section 4.3); ``p``: ``n = 1``
(``y^(rho)_N + Lam e^(rho-1)``). ``kinematics.order`` sets any ``1 <= n <= rho + 1`` directly.

**Per-output orders**: a plant may control outputs of different response orders ``rho_i``
(plant attribute ``orders``; e.g. the aeroplane's ``u''`` and ``w'`` (6.3), ``rho = (2, 1)``), and
``kinematics.order`` may be a list ``[n_1, ..., n_m]`` (one prescription order per output): output
``i`` follows ``(Lam + d/dt)^(n_i) e_i^(rho_i - n_i) = 0``. A form gives ``n_i`` from ``rho_i``
(``pid``: ``rho_i + 1``), so the thesis's (6.3) (``u``: ``(Lam + d/dt)^3 Int e``, ``w``:
``(Lam + d/dt)^2 Int e``) is ``form: pid`` or ``order: [3, 2]``.

**Nominal trajectories** (one spec per controlled output): the sum of a constant set-point, sines
``a sin(omega t + phi)`` and a clamped cubic spline through knots (zero slope at both end knots,
held constant outside them), optionally multiplied by the smooth start
``w(t) = 1 - exp(-t/tau) (1 + t/tau + (t/tau)^2 / 2)`` (``w = w' = w'' = 0`` at ``t = 0``).
This is our reading of "a nominal trajectory converging from zero to a third order spline
function of time" (thesis 4.1.1.2; the knots are not given).
All derivatives are analytic (no nested autodiff, no repeated transcendental functions).

**Fractional-order D term** (3.26; ``kinematics.form: fractional``, ``rho = 2``):
the PID prescription with ``3 Lam e'`` replaced by ``3 Lam^(2 - alpha) D^alpha e``, the
Grünwald-Letnikov sum ``D^alpha e_n ~ dt^-alpha sum_{j<J} c_j e_{n-j}`` over the errors of the last
``J`` control cycles (``e_{n-j} = 0`` before ``t = 0``), ``c_j = (-1)^j binom(alpha, j)``: the
truncated series of ``(1 - z^-1)^alpha`` (thesis: ``alpha = 0.8``, ``J = 6``:
1, -0.8, -0.08, -0.032, -0.0176, -0.011264). ``alpha = 1``, ``J = 2`` is the backward difference.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb
from typing import TYPE_CHECKING, Optional, Sequence, Union

import numpy as np

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

FORMS = ("pid", "pd", "p", "fractional")


def fractional_coefficients(alpha: float, terms: int) -> list[float]:
    """``c_j = (-1)^j binom(alpha, j)``, ``j < terms``: ``c_0 = 1``, ``c_j = c_{j-1} (j - 1 - alpha) / j``."""
    c = [1.0]
    for j in range(1, terms):
        c.append(c[-1] * (j - 1 - alpha) / j)
    return c


def prescription_order(form: str, rho: int, order: Optional[int] = None) -> int:
    """``n`` of ``(Lam + d/dt)^n e^(rho - n) = 0`` for a form name (or an explicit order)."""
    if order is not None:
        if not 1 <= order <= rho + 1:
            raise ValueError(f"kinematics.order must be in 1..{rho + 1} for a response of derivative order {rho}")
        return int(order)
    if form == "fractional" and rho != 2:
        raise ValueError("the fractional form (3.26) is defined for responses of derivative order 2")
    return {"pid": rho + 1, "pd": rho, "p": 1, "fractional": rho + 1}[form]


def prescription_orders(
    form: str, rhos: Sequence[int], order: Union[int, Sequence[int], None] = None
) -> tuple[int, ...]:
    """Per-output ``n_i`` (see :func:`prescription_order`) for response orders ``rhos``; ``order``:
    one ``n`` for every output, or a list with one entry per output."""
    if order is None or isinstance(order, int):
        return tuple(prescription_order(form, rho, order) for rho in rhos)
    if len(order) != len(rhos):
        raise ValueError(f"kinematics.order has {len(order)} entries but the plant controls {len(rhos)} outputs")
    return tuple(prescription_order(form, rho, n) for rho, n in zip(rhos, order))


def binomial_gains(n: int, Lam):
    """``[C(n, j) Lam^(n-j) for j = 0..n-1]`` (the coefficients of (3.4)/(6.6)/(6.17))."""
    return [comb(n, j) * Lam ** (n - j) for j in range(n)]


def desired_response(errors, nominal_top, Lam, n: Union[int, Sequence[int]], rhos: Optional[Sequence[int]] = None):
    """Desired response ``y^(rho_i)_Des`` of the prescription of order ``n`` (or ``n_i`` per output).

    **Arguments:** ``errors``: ``(n_out, rho + 1)``, column ``k`` is ``e^(k-1)`` (column 0 the
    error integral; output ``i`` uses columns ``0 .. rho_i``); ``nominal_top``: ``(n_out,)`` the
    nominal ``y^(rho_i)_N``; ``Lam > 0`` [1/s]; ``rhos``: per-output response orders (default all
    ``rho = errors.shape[-1] - 1``).
    """
    n_out = errors.shape[-2]
    rhos = (errors.shape[-1] - 1,) * n_out if rhos is None else tuple(rhos)
    ns = (n,) * n_out if isinstance(n, int) else tuple(n)
    if len(set(zip(ns, rhos))) == 1:  # one prescription for every output: vectorised
        out = nominal_top
        for j, c in enumerate(binomial_gains(ns[0], Lam)):
            out = out + c * errors[..., rhos[0] - ns[0] + j + 1]
        return out
    rows = []
    for i, (ni, rho) in enumerate(zip(ns, rhos)):
        out = nominal_top[..., i]
        for j, c in enumerate(binomial_gains(ni, Lam)):
            out = out + c * errors[..., i, rho - ni + j + 1]
        rows.append(out)
    return jnp.stack(rows, axis=-1)


# ---------------------------------------------------------------------------------------------
# Nominal trajectories


def clamped_cubic_spline(t, y) -> tuple[tuple[float, ...], ...]:
    """Coefficients ``(y_i, b_i, c_i, d_i)`` per interval of the cubic through ``(t_i, y_i)`` with
    zero end slopes: ``s = y_i + b_i u + c_i u^2 + d_i u^3``, ``u = t - t_i``."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    h = np.diff(t)
    N = len(t)
    A = np.zeros((N, N))
    rhs = np.zeros(N)
    slope = np.diff(y) / h
    A[0, 0], A[0, 1], rhs[0] = 2 * h[0], h[0], 6 * slope[0]
    A[-1, -2], A[-1, -1], rhs[-1] = h[-1], 2 * h[-1], -6 * slope[-1]
    for i in range(1, N - 1):
        A[i, i - 1], A[i, i], A[i, i + 1] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        rhs[i] = 6 * (slope[i] - slope[i - 1])
    Mom = np.linalg.solve(A, rhs)
    b = slope - h * (2 * Mom[:-1] + Mom[1:]) / 6
    return tuple(
        (float(y[i]), float(b[i]), float(Mom[i] / 2), float((Mom[i + 1] - Mom[i]) / (6 * h[i]))) for i in range(N - 1)
    )


def _smooth_start_polys(count: int) -> list[np.ndarray]:
    """``w^(i)(t) = P_i(x) exp(-x) / tau^i`` (``x = t/tau``, i >= 1): ``P_1 = x^2/2``,
    ``P_{i+1} = P_i' - P_i`` (coefficients, lowest degree first)."""
    polys = [np.array([0.0, 0.0, 0.5])]
    for _ in range(count - 1):
        p = polys[-1]
        dp = np.append(p[1:] * np.arange(1, len(p)), 0.0)
        polys.append(dp - p)
    return polys


@dataclass(frozen=True)
class NominalSpec:
    """Nominal of one output (static structure; see the module docstring)."""

    constant: float = 0.0
    sines: tuple[tuple[float, float, float], ...] = ()  # (amplitude, omega [1/s], phase [rad])
    knots: tuple[float, ...] = ()
    spline: tuple[tuple[float, ...], ...] = ()  # per interval (y_i, b_i, c_i, d_i)
    tau: Optional[float] = None

    @classmethod
    def make(cls, constant=0.0, sines=(), knots=(), values=(), tau=None) -> "NominalSpec":
        spline = clamped_cubic_spline(knots, values) if len(knots) else ()
        return cls(
            float(constant),
            tuple(tuple(map(float, s)) for s in sines),  # type: ignore[misc]
            tuple(map(float, knots)),
            spline,
            None if tau is None else float(tau),
        )

    def derivatives(self, t, count: int):
        """``[y_N, y_N', ..., y_N^(count)]`` at time ``t`` (a list of scalars)."""
        base = [jnp.full_like(t, self.constant)] + [jnp.zeros_like(t)] * count
        for a, om, ph in self.sines:
            for k in range(count + 1):  # d^k sin(w t + p) = w^k sin(w t + p + k pi/2)
                base[k] = base[k] + a * om**k * jnp.sin(om * t + ph + k * np.pi / 2)
        if self.spline:
            base = [b + s for b, s in zip(base, self._spline(t, count))]
        if self.tau is None:
            return base
        return self._blend(t, base, count)

    def _spline(self, t, count):
        kn = jnp.asarray(self.knots, t.dtype)
        coef = jnp.asarray(self.spline, t.dtype)
        i = jnp.clip(jnp.searchsorted(kn, t, side="right") - 1, 0, len(self.spline) - 1)
        inside = (t >= kn[0]) & (t <= kn[-1])
        u = jnp.clip(t, kn[0], kn[-1]) - kn[i]
        y0, b, c, d = coef[i, 0], coef[i, 1], coef[i, 2], coef[i, 3]
        vals = [y0 + u * (b + u * (c + u * d)), b + u * (2 * c + 3 * d * u), 2 * c + 6 * d * u, 6 * d]
        vals += [jnp.zeros_like(t)] * max(0, count - 3)
        return [vals[0]] + [jnp.where(inside, v, 0.0) for v in vals[1 : count + 1]]

    def _blend(self, t, s, count):
        """Leibniz rule for ``(w s)^(k)`` with the analytic derivatives of the smooth start."""
        x = t / self.tau
        ex = jnp.exp(-x)
        w = [1.0 - ex * (1.0 + x + 0.5 * x * x)]
        for i, poly in enumerate(_smooth_start_polys(count), start=1):
            w.append(jnp.polyval(jnp.asarray(poly[::-1], t.dtype), x) * ex / self.tau**i)
        return [sum(comb(k, i) * w[i] * s[k - i] for i in range(k + 1)) for k in range(count + 1)]


@dataclass(frozen=True)
class Nominal:
    """Nominal trajectories of all controlled outputs."""

    specs: tuple[NominalSpec, ...]

    def derivatives(self, t, count: int):
        """``(n_out, count + 1)``: row ``i`` is ``[y_N, ..., y_N^(count)]`` of output ``i`` at ``t``."""
        return jnp.stack([jnp.stack(s.derivatives(t, count)) for s in self.specs])
