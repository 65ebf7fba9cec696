"""Sweeps in memory: :func:`sweep_in_memory` runs a :class:`~rfpt_jax.config.plan.SweepPlan` (or another
grid over its base values) and returns grid-shaped arrays, without a result file."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Optional

import numpy as np

from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve
from rfpt_jax.config.grid import Grid
from rfpt_jax.config.schema import as_plan
from rfpt_jax.sweep.continuation import FileLayout, file_layout
from rfpt_jax.sweep.curves import compute_curves
from rfpt_jax.sweep.driver import sweep_to_arrays


@dataclass(frozen=True)
class SweepResult:
    """Grid axes (in order) and the result arrays of an in-memory sweep.

    ``fields``: output name (``regime``, ``lyapunov``, ``period``, ...; closed loops add
    ``tracking_rms`` and the rest) -> array of the grid's shape plus trailing dimensions. The
    :mod:`rfpt_jax.plot` functions take it as they take a result file. ``curves``, ``cascades``:
    what the plan's ``curves:`` requests made (:mod:`rfpt_jax.sweep.curves`), as a result file's
    ``load_result(path).curves`` holds them.
    """

    axes: dict[str, np.ndarray]
    fields: dict[str, np.ndarray]
    codes: dict[int, str] = field(default_factory=lambda: dict(REGIME_NAMES))
    source: str = "sweep"
    curves: tuple[ContinuedCurve, ...] = ()
    cascades: tuple[Cascade, ...] = ()

    @property
    def special_points(self) -> list[dict]:
        """The special points of every curve, as dicts (:meth:`SpecialPoint.as_dict
        <rfpt_jax.bifurcation.types.SpecialPoint.as_dict>`), as ``load_result(path).special_points``."""
        return [sp.as_dict() for c in self.curves for sp in c.special]

    @property
    def regime(self) -> np.ndarray:
        """The regime codes (:class:`~rfpt_jax.analysis.classify.Regime`) of every grid point."""
        return self.fields["regime"]

    def counts(self) -> dict[str, int]:
        """Points per regime name."""
        return {name: int(np.sum(self.regime == code)) for code, name in self.codes.items()}


def sweep_in_memory(
    plan,
    axes: Optional[Mapping[str, np.ndarray]] = None,
    *,
    base: Optional[Mapping[str, float]] = None,
    chunk: Optional[int] = None,
    dtype=None,
    n_devices: Optional[int] = None,
    curves: bool = True,
) -> SweepResult:
    """Sweep ``plan`` (from :func:`rfpt_jax.load_config`, or a config path) in memory.

    ``axes``: another grid (name -> values) over the plan's base values, default the plan's grid
    (with its continuation axis, if any); ``base``: parameter values replacing the plan's.
    ``chunk``, ``dtype``: default the plan's ``run.chunk`` and ``run.dtype``. The plan's
    ``curves:`` requests are computed too, from the same base values (``result.curves``,
    ``result.special_points``); ``curves=False`` skips them. A plan with curves and no grid
    computes the curves alone (``result.fields`` is empty). Example::

        plan = rj.load_config("configs/affine.yaml")
        result = rj.sweep_in_memory(plan, {"A_c": np.linspace(0.1, 2.0, 50)}, base={"K_c": -6.0})
        result.regime.shape        # (50,)
    """
    plan = as_plan(plan)
    if axes is None and base is None:
        layout = file_layout(plan)
    else:
        grid = Grid(plan.axes if axes is None else dict(axes), {**plan.base, **dict(base or {})})
        layout = FileLayout(plan.problem, grid, grid.axes, 1)
    chunk = max(1, (chunk or plan.chunk) // layout.per_point)
    fields = {}
    if not (plan.curves and curves and not layout.file_axes):  # curves: and no grid: the curves alone
        fields = sweep_to_arrays(
            layout.problem, layout.grid, chunk=chunk, dtype=np.dtype(dtype or plan.dtype), n_devices=n_devices
        )
    made = compute_curves(plan, layout.grid.base) if curves else []
    return SweepResult(
        {k: np.asarray(v, np.float64) for k, v in layout.file_axes.items()},
        fields,
        curves=tuple(c for r in made for c in r.curves),
        cascades=tuple(c for r in made for c in r.cascades),
    )
