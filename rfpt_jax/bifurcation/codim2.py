"""Codimension-2 points on LP, PD and NS curves: test functions and labels.

Test functions ``tests(u, tangent, jac, args)`` of a :class:`~rfpt_jax.bifurcation.two_parameter.CurveSystem`
(the signature of :func:`rfpt_jax.bifurcation.arclength.continue_curve`); a point lies where one
changes sign between two steps. ``M`` is the monodromy matrix, ``v``, ``w`` the right and left null
vectors of the bordered system (normalised by the borders), ``(.)`` the bialternate product.

* LP curve (multiplier +1): ``CP`` the fold coefficient ``a``; ``R1`` ``<w, v>`` (a Jordan block
  at +1, double multiplier 1); ``LPPD`` ``det(M + I)``; ``LPNS`` ``det(M (.) M - I)`` (vanishes where
  ``mu_i mu_j = 1``: a pair on the unit circle, or in two dimensions the second multiplier at 1).
* PD curve (multiplier -1): ``GPD`` the flip coefficient ``c``; ``R2`` ``<w, v>`` (double -1);
  ``LPPD`` ``det(M - I)``; ``PDNS`` ``det(M (.) M - I)``.
* NS curve (pair ``exp(+-i theta)``, ``kappa = cos theta``): ``CH`` the NS coefficient ``d``
  (where ``|kappa| < 1``); ``R1`` ``kappa - 1``; ``R2`` ``kappa + 1``; ``R3`` ``kappa + 1/2``; ``R4``
  ``kappa``; ``LPNS`` ``det(M - I)``; ``PDNS`` ``det(M + I)``.

A sign change is a candidate; :func:`label_for` confirms it from the multipliers at the located
point (a test can vanish at a point that is not the label's: ``det(M (.) M - I)`` at a neutral
saddle, ``det(M - I)`` at R1 on an NS curve) and gives the label, or ``None``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional

import numpy as np

from rfpt_jax.bifurcation.cycles import bialternate_square
from rfpt_jax.bifurcation.normal_forms import flip_coefficient, fold_coefficient, neimark_sacker_coefficient
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

TEST_NAMES = {
    "LP": ("CP", "R1", "LPPD", "LPNS"),
    "PD": ("GPD", "R2", "LPPD", "PDNS"),
    "NS": ("CH", "R1", "R2", "R3", "R4", "LPNS", "PDNS"),
}

#: how close to +-1 (or to the unit circle) a multiplier of a located point must be to count
MULTIPLIER_TOL = 1e-5


def _neutral_pairs(M):
    """``det(M (.) M - I)``; 1 in one dimension (no pair)."""
    if M.shape[0] < 2:
        return jnp.ones((), M.dtype)
    square = bialternate_square(M)
    return jnp.linalg.det(square - jnp.eye(square.shape[0], dtype=M.dtype))


@dataclass(frozen=True)
class CurveTests:
    """The test functions of ``system``'s curve, in the order of ``TEST_NAMES[system.kind]``
    (hashable: a static argument of the jitted drivers).

    ``coefficient(system, u, bordered, args)``: the curve's normal-form coefficient (``a``, ``c``
    or ``d``) at ``u`` given the :class:`~rfpt_jax.bifurcation.two_parameter.Bordered` solution
    there."""

    system: Any
    coefficient: Callable[..., Any]

    @property
    def names(self) -> tuple[str, ...]:
        return TEST_NAMES[self.system.kind]

    def __call__(self, u, tangent, jac, args):
        system = self.system
        solved = system.bordered(u, args)
        M = solved.M
        identity = jnp.eye(system.dim, dtype=M.dtype)
        c = self.coefficient(system, u, solved, args)
        if system.kind == "NS":
            kappa = system.kappa(u)
            ch = jnp.where(jnp.abs(kappa) < 1.0, c, jnp.nan)
            values = [ch, kappa - 1.0, kappa + 1.0, kappa + 0.5, kappa, jnp.linalg.det(M - identity)]
            values.append(jnp.linalg.det(M + identity))
            return jnp.stack(values)
        jordan = jnp.vdot(solved.W[:, 0], solved.V[:, 0])
        if system.dim < 2:
            jordan = jnp.ones((), M.dtype)
        other = M + identity if system.kind == "LP" else M - identity
        return jnp.stack([c, jordan, jnp.linalg.det(other), _neutral_pairs(M)])


def _pair_vector(R, lam):
    """An eigenvector of the 2x2 ``R`` for its eigenvalue ``lam`` (the better of two formulas)."""
    first = jnp.stack([R[0, 1] + 0j, lam - R[0, 0]])
    second = jnp.stack([lam - R[1, 1], R[1, 0] + 0j])
    return jnp.where(jnp.linalg.norm(first) >= jnp.linalg.norm(second), first, second)


def normal_form_test(system, u, bordered, args):
    """The curve's normal-form coefficient test at ``u`` (engine functions of
    :mod:`rfpt_jax.bifurcation.normal_forms` on ``G = F^p`` at the cycle's first point):

    * LP: ``a <w, q>``, PD: ``c <w, q>`` with ``q = v / |v|`` and ``w`` the bordered left null
      vector (no division by ``<w, q>``, which vanishes at R1/R2);
    * NS: ``d`` with the eigenvectors of ``exp(+-i theta)`` taken from the two-dimensional
      kernels ``V``, ``W`` of the bordered system (``theta = arccos kappa``).
    """
    G = system.cycle.cycle_map(system.split(u), system.cycle_values(u, args.values))
    x = u[: system.dim]
    V, W, M = bordered.V, bordered.W, bordered.M
    if system.kind != "NS":
        q = V[:, 0] / jnp.linalg.norm(V[:, 0])
        coefficient = fold_coefficient if system.kind == "LP" else flip_coefficient
        return coefficient(G, x, q, W[:, 0])
    kappa = jnp.clip(system.kappa(u), -1.0, 1.0)
    lam = kappa + 1j * jnp.sqrt(1.0 - kappa * kappa)
    right = jnp.linalg.solve(V.T @ V, V.T @ M @ V)
    left = jnp.linalg.solve(W.T @ W, W.T @ M.T @ W)
    q = V @ _pair_vector(right, lam)
    q = q / jnp.linalg.norm(q)
    p = W @ _pair_vector(left, jnp.conj(lam))
    p = p / jnp.conj(jnp.vdot(p, q))
    return neimark_sacker_coefficient(G, x, q, p, jnp.angle(lam))


def _near(multipliers, target, count: int = 1) -> bool:
    return int(np.sum(np.abs(multipliers - target) < MULTIPLIER_TOL)) >= count


def _circle_pair(multipliers) -> bool:
    on_circle = np.abs(np.abs(multipliers) - 1.0) < MULTIPLIER_TOL
    return bool(np.any(on_circle & (np.abs(multipliers.imag) > MULTIPLIER_TOL)))


def _double(multipliers, target) -> bool:
    """A double multiplier at ``target`` (two within ``sqrt(MULTIPLIER_TOL)``: a Jordan block
    splits its eigenvalues by the square root of the rounding)."""
    return int(np.sum(np.abs(multipliers - target) < np.sqrt(MULTIPLIER_TOL))) >= 2


def label_for(kind: str, test: str, multipliers) -> Optional[str]:
    """The label of a located zero of ``test`` on a ``kind`` curve, confirmed by the point's
    ``multipliers``; ``None`` where they do not show it (e.g. a neutral saddle)."""
    mu = np.asarray(multipliers, complex)
    if test in ("CP", "GPD"):
        target = 1.0 if test == "CP" else -1.0
        return None if _double(mu, target) else test  # <w, q> = 0 there: R1 or R2
    if test in ("CH", "R3", "R4"):
        return test
    if test == "R1":
        return "R1" if _double(mu, 1.0) else None
    if test == "R2":
        return "R2" if _double(mu, -1.0) else None
    if test == "LPPD":
        return "LPPD" if _near(mu, 1.0) and _near(mu, -1.0) else None
    if test in ("LPNS", "PDNS"):
        if kind == "NS":
            target = 1.0 if test == "LPNS" else -1.0
            if _double(mu, target):
                return None  # R1/R2, found by kappa
            return test if _near(mu, target) else None
        target = 1.0 if kind == "LP" else -1.0
        if _circle_pair(mu):
            return "LPNS" if kind == "LP" else "PDNS"
        return ("R1" if kind == "LP" else "R2") if _double(mu, target) else None
    raise ValueError(f"unknown test {test!r}")
