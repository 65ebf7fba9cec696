"""Results of the continuation engine: continued curves and their special points.

These are plain NumPy containers (no JAX), shared by the engine (:mod:`rfpt_jax.bifurcation`),
the result files (the ``curves`` group) and the figures, so that reading or plotting a file never
needs JAX. A *map* is any ``F(x, p) -> x'`` with ``x`` a 1-D array and ``p`` a mapping of
parameter names to scalars; a ``p``-cycle is a fixed point of ``F^p``.

Labels (:data:`LABELS`): codimension 1, found along a one-parameter branch: ``LP`` (fold, a
multiplier +1), ``PD`` (flip, a multiplier -1), ``NS`` (Neimark-Sacker, a complex pair on the unit
circle), ``BP`` (branch point); codimension 2, found along a two-parameter curve: ``CP`` (cusp),
``GPD`` (generalised flip), ``CH`` (Chenciner), ``R1``..``R4`` (strong resonances 1:1 .. 1:4),
``LPPD`` (fold-flip), ``LPNS`` (fold-Neimark-Sacker), ``PDNS`` (flip-Neimark-Sacker), ``NSNS``
(double Neimark-Sacker).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

import numpy as np

CODIM1 = ("LP", "PD", "NS", "BP")
CODIM2 = ("CP", "GPD", "CH", "R1", "R2", "R3", "R4", "LPPD", "LPNS", "PDNS", "NSNS")
LABELS = CODIM1 + CODIM2

#: request types of the ``curves:`` config section
CURVE_TYPES = ("fixed_points", "cascade", "LP", "PD", "NS")

#: why a curve ended (stored per end; a curve that cannot go on is a result, not an error);
#: ``not_found``: an LP/PD/NS curve whose start reached no point of that kind (the curve is empty)
END_REASONS = (
    "bounds",
    "max_steps",
    "newton_failed",
    "step_too_small",
    "nonfinite",
    "closed",
    "switched",
    "not_found",
)


@dataclass(frozen=True)
class SpecialPoint:
    """A located special point of a curve.

    ``params``: the value of every parameter of the map at the point (not only those varied);
    ``x``: a point of the cycle (shape ``(dim,)``); ``multipliers``: the eigenvalues of the
    ``period``-th iterate's Jacobian there (complex, shape ``(dim,)``); ``coefficient``: the
    normal-form coefficient of the point's bifurcation (convention: the user guide's bifurcation
    page), ``None`` where it has none or where the map is not smooth there; ``smooth``: whether
    the map is smooth enough at the point for that normal form; ``one_sided``: for a non-smooth
    point, the one-sided derivatives found (names -> values), else ``None``; ``curve`` and
    ``index``: the curve's position in its result and the point's nearest step on it.
    """

    label: str
    period: int
    params: Mapping[str, float]
    x: np.ndarray
    multipliers: np.ndarray
    coefficient: Optional[float] = None
    smooth: bool = True
    one_sided: Optional[Mapping[str, Any]] = None
    curve: int = -1
    index: int = -1

    def as_dict(self) -> dict[str, Any]:
        """The documented dict form of ``rj.load_result(path).special_points``: ``label``,
        ``period``, ``x``, ``multipliers``, ``coefficient``, ``smooth``, ``one_sided``, ``curve``,
        ``index`` and one key per parameter."""
        coefficient = None if self.coefficient is None or math.isnan(self.coefficient) else float(self.coefficient)
        out: dict[str, Any] = {
            "label": self.label,
            "period": int(self.period),
            "x": np.asarray(self.x, float),
            "multipliers": np.asarray(self.multipliers, complex),
            "coefficient": coefficient,
            "smooth": bool(self.smooth),
            "one_sided": None if self.one_sided is None else dict(self.one_sided),
            "curve": int(self.curve),
            "index": int(self.index),
        }
        out.update({k: float(v) for k, v in self.params.items()})
        return out


@dataclass(frozen=True)
class ContinuedCurve:
    """One continued curve, its steps in order along the curve.

    ``type``: one of :data:`CURVE_TYPES` (a cascade is stored as its branches, each of type
    ``fixed_points`` with its ``period``); ``along``: the varied parameters (one for a branch, two
    for an LP/PD/NS curve); ``params``: every varied parameter's value per step (shape ``(n,)``);
    ``x``: a point of the cycle per step (``(n, dim)``); ``multipliers``: per step (``(n, dim)``,
    complex); ``stable``: all multipliers inside the unit circle (``(n,)``); ``ends``: why the
    curve ended at its first and its last step (:data:`END_REASONS`); ``request``: the index of
    the ``curves:`` request that made it (-1 outside a config).
    """

    type: str
    period: int
    along: tuple[str, ...]
    params: Mapping[str, np.ndarray]
    x: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    ends: tuple[str, str]
    special: tuple[SpecialPoint, ...] = ()
    request: int = -1
    fixed: Mapping[str, float] = field(default_factory=dict)  # the parameters held fixed

    def __len__(self) -> int:
        return int(self.x.shape[0])


@dataclass(frozen=True)
class Cascade:
    """A period-doubling cascade: ``flips[k]`` is the parameter of the flip of the ``2^k``-cycle
    (``a_1 < a_2 < ...`` in the order met), ``deltas[k] = (a_{k+1} - a_k) / (a_{k+2} - a_{k+1})``
    (Feigenbaum ratio estimates, ``len(flips) - 2`` of them), ``accumulation`` the extrapolated
    limit (NaN with fewer than three flips), ``branches`` the continued cycles."""

    along: str
    flips: np.ndarray
    deltas: np.ndarray
    accumulation: float
    branches: tuple[ContinuedCurve, ...]
    request: int = -1
