"""Continued curves built by hand from closed forms (no engine): what the files and figures of
curves are tested with.

* the logistic map ``x' = r x (1 - x)``: the fixed point ``x* = 1 - 1/r`` with multiplier
  ``2 - r``, stable for ``1 < r < 3``, a flip (PD) at ``r = 3`` (``x* = 2/3``), the branch point
  with ``x = 0`` at ``r = 1``; its period-doubling cascade ``3, 1 + sqrt 6, 3.5440903595519,
  3.5644072660954`` (flip of the 2^k-cycle), accumulating at ``3.5699456718709``;
* the Henon map ``x' = 1 - a x^2 + b y, y' = x``: its fixed point flips on the curve
  ``a = 3 (1 - b)^2 / 4`` of the (b, a) plane, with multipliers -1 and -b there;
* the affine RFPT map of thesis section 4.1 (``a = 1``, ``r* = 4``, rational sigmoid with
  ``s'(0) = 1``, ``B_c = 1``): ``G'(r*) = 1 + (r* + K_c) A_c (1 + Lam)``, so at ``K_c = -6``,
  ``Lam = 0.9`` the fixed point is stable for ``0 < A_c < 2 / 3.8`` and flips there; its flip
  curve is ``A_c = -2 / ((4 + K_c)(1 + Lam))``.
"""

import math

import numpy as np

from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve, SpecialPoint

LOGISTIC_FLIPS = np.array([3.0, 1 + math.sqrt(6), 3.5440903595519, 3.5644072660954])
LOGISTIC_ACCUMULATION = 3.5699456718709


def logistic_fixed_points(lo: float = 1.5, hi: float = 3.6, n: int = 43, request: int = 0) -> ContinuedCurve:
    """The logistic fixed-point branch over ``r`` in [lo, hi] (stable below 3), with its PD at 3."""
    r = np.linspace(lo, hi, n)
    x = (1 - 1 / r)[:, None]
    mult = (2 - r)[:, None].astype(complex)
    i = int(np.argmin(np.abs(r - 3.0)))
    pd = SpecialPoint("PD", 1, {"r": 3.0}, np.array([2 / 3]), np.array([-1.0 + 0j]), coefficient=-4.0, curve=0, index=i)
    return ContinuedCurve(
        "fixed_points", 1, ("r",), {"r": r}, x, mult, np.abs(2 - r) < 1, ("bounds", "bounds"), (pd,), request
    )


def henon_fixed_point(a: float, b: float) -> float:
    """The larger fixed point ``x = y`` of the Henon map: ``a x^2 + (1 - b) x - 1 = 0``."""
    return (-(1 - b) + math.sqrt((1 - b) ** 2 + 4 * a)) / (2 * a)


def henon_flip_curve(n: int = 21, request: int = 1) -> ContinuedCurve:
    """The fixed point's PD curve ``a = 3 (1 - b)^2 / 4`` for ``b`` in [-0.4, 0.4]."""
    b = np.linspace(-0.4, 0.4, n)
    a = 0.75 * (1 - b) ** 2
    xs = np.array([henon_fixed_point(ai, bi) for ai, bi in zip(a, b)])
    mult = np.stack([np.full(n, -1.0), -b], axis=1).astype(complex)
    return ContinuedCurve(
        "PD",
        1,
        ("b", "a"),
        {"b": b, "a": a},
        np.stack([xs, xs], axis=1),
        mult,
        np.zeros(n, bool),
        ("bounds", "max_steps"),
        (),
        request,
        {"c": 0.5},
    )


def logistic_cascade(request: int = 2) -> Cascade:
    """The logistic cascade to the 8-cycle's flip: one stable branch per period, each ending at
    its flip (``x`` a point of the cycle is not needed by the figures: the flip parameter is)."""
    branches = []
    starts = [2.9, *LOGISTIC_FLIPS[:-1]]
    for k, (lo, hi) in enumerate(zip(starts, LOGISTIC_FLIPS)):
        r = np.linspace(lo, hi, 5)
        x = np.full((5, 1), 0.5 + 0.05 * k)
        mult = np.linspace(0.5, -1.0, 5)[:, None].astype(complex)
        flip = SpecialPoint("PD", 2**k, {"r": float(hi)}, x[-1], np.array([-1.0 + 0j]), curve=k, index=4)
        stable = np.array([True, True, True, True, False])
        ends = ("bounds", "switched")
        branches.append(ContinuedCurve("fixed_points", 2**k, ("r",), {"r": r}, x, mult, stable, ends, (flip,), request))
    f = LOGISTIC_FLIPS
    deltas = (f[1:-1] - f[:-2]) / (f[2:] - f[1:-1])
    return Cascade("r", f.copy(), deltas, LOGISTIC_ACCUMULATION, tuple(branches), request)


def gridless_file(path, requests=None, config: str = "name: curves only\n"):
    """A result file with curves and no grid (root attributes and the ``curves`` group), as a
    config with ``curves:`` and no ``grid:`` gives: by default request 0 the logistic branch,
    1 the Henon flip curve, 2 the logistic cascade."""
    import h5py

    from rfpt_jax.io.curves import write_request
    from rfpt_jax.io.storage import LIBVER

    if requests is None:
        requests = [[logistic_fixed_points()], [henon_flip_curve()], logistic_cascade()]
    with h5py.File(path, "w", libver=LIBVER) as f:
        f.attrs.update({"config": config, "config_hash": "0" * 64, "complete": True})
        for i, result in enumerate(requests):
            write_request(f, i, result)
    return path


def affine_slope(A_c, K_c=-6.0, Lam=0.9, r_star=4.0):
    """``G'(r*)`` of the thesis-4.1 affine map (module docstring)."""
    return 1 + (r_star + K_c) * A_c * (1 + Lam)


def affine_branch(n: int = 40, request: int = 0) -> ContinuedCurve:
    """The fixed point ``r* = 4`` of the thesis-4.1 map along ``A_c`` in [0.05, 1.0] at
    ``K_c = -6``, ``Lam = 0.9``, with its PD at ``A_c = 2 / 3.8``."""
    A = np.linspace(0.05, 1.0, n)
    g = affine_slope(A)
    a_pd = 2 / 3.8
    i = int(np.argmin(np.abs(A - a_pd)))
    pd = SpecialPoint("PD", 1, {"A_c": a_pd, "K_c": -6.0, "Lam": 0.9}, np.array([4.0]), np.array([-1.0 + 0j]), index=i)
    fixed = {"K_c": -6.0, "Lam": 0.9}
    return ContinuedCurve(
        "fixed_points",
        1,
        ("A_c",),
        {"A_c": A},
        np.full((n, 1), 4.0),
        g[:, None].astype(complex),
        np.abs(g) < 1,
        ("bounds", "bounds"),
        (pd,),
        request,
        fixed,
    )


def affine_flip_curve(n: int = 30, request: int = 1) -> ContinuedCurve:
    """The flip curve ``A_c = -2 / ((4 + K_c) 1.9)`` of the thesis-4.1 map for ``K_c`` in [-10, -5]."""
    K = np.linspace(-10.0, -5.0, n)
    A = -2 / ((4 + K) * 1.9)
    mult = np.full((n, 1), -1.0 + 0j)
    return ContinuedCurve(
        "PD",
        1,
        ("A_c", "K_c"),
        {"A_c": A, "K_c": K},
        np.full((n, 1), 4.0),
        mult,
        np.zeros(n, bool),
        ("bounds", "bounds"),
        (),
        request,
        {"Lam": 0.9},
    )
