"""The resolved plan of a sweep: everything a validated config decides, built once.

:func:`rfpt_jax.config.schema.load_config` returns a :class:`SweepPlan` (built by
:func:`rfpt_jax.config.schema.build_plan`; this module holds the data only and imports nothing of
the schema); the sweep runner, the in-memory sweep, notebooks and the explorer read it and never
go back to the config. Example::

    import rfpt_jax as rj

    plan = rj.load_config("configs/affine.yaml", ["controller.Lam=0.5"])
    plan.problem        # what one grid point computes (open-loop map or closed loop)
    plan.grid.axes      # {"A_c": array([...]), "K_c": array([...])}, in the order written
    plan.base           # every parameter's value where it is not a grid axis
    result = rj.sweep_in_memory(plan)  # no file: result.fields["regime"] has the grid's shape
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Optional

import numpy as np
from pydantic import BaseModel

from rfpt_jax.config.curves import CurveRequest
from rfpt_jax.config.grid import Grid

if TYPE_CHECKING:  # pragma: no cover
    from rfpt_jax.config.userhooks import UserModule


@dataclass(frozen=True)
class Refinement:
    """``refine:``: ``levels`` levels of boundary refinement, each ``factor`` times finer."""

    factor: int
    levels: int


@dataclass(frozen=True)
class ContinuationAxis:
    """``run.continuation``: follow the attractor along grid axis ``axis`` (descending if ``reverse``)."""

    axis: str
    reverse: bool = False


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """A validated config, resolved once into what a sweep needs.

    Attributes:
        name: the sweep's name (the config file's stem unless ``name:`` is set).
        config: the validated config (:class:`~rfpt_jax.config.schema.SweepConfig`), plant
            section with its defaults filled in; it is what the result file stores.
        plant: the plant object.
        problem: what one grid point computes, ``problem.point(params) -> dict of outputs``
            (:class:`~rfpt_jax.engine.iteration.MapIteration` for open-loop response maps,
            :class:`~rfpt_jax.engine.closedloop.ClosedLoop` for closed-loop plants).
        grid: the :class:`~rfpt_jax.config.grid.Grid` of the ``grid:`` section over :attr:`base`.
        log_axes: which axes are ``logspace`` ranges (refinement interpolates them geometrically).
        output: the result file (``output:`` or ``output.path``, default ``sweeps/<name>.h5``).
        fields: the stored fields of a lean output (name -> storage dtype, ``None``: as computed),
            or ``None`` for every field (``output.fields``).
        config_hash: SHA-256 of the config without the layout keys (``--resume`` compares it).
        config_yaml: the config as stored in the result file.
        dtype: ``float64`` or ``float32`` (``run.dtype``).
        chunk: points per vmapped chunk (``run.chunk``).
        devices: CPU devices asked for (``run.devices``; ``None``: one per core).
        steps: steps (open loop) or control cycles (closed loop) per point.
        traces: the ``traces:`` entries (closed loop: points whose time series are stored).
        refine: the boundary refinement, or ``None``.
        continuation: the continuation axis, or ``None`` (independent points).
        warnings: reasons why a float32 sweep may disagree with float64 (empty if none).
        curves: the ``curves:`` requests (:class:`~rfpt_jax.config.curves.CurveRequest`), computed
            after the grid into the same result file (:mod:`rfpt_jax.sweep.curves`).
        user_module: the user's module the plant comes from (``plant.module``), or ``None``
            (its hooks are checked by :func:`rfpt_jax.config.userhooks.check_plan`).
    """

    name: str
    config: BaseModel
    plant: Any
    problem: Any
    grid: Grid
    log_axes: Mapping[str, bool]
    output: Path
    fields: Optional[Mapping[str, Optional[str]]]
    config_hash: str
    config_yaml: str
    dtype: np.dtype
    chunk: int
    devices: Optional[int]
    steps: int
    traces: tuple[Mapping[str, float], ...]
    refine: Optional[Refinement]
    continuation: Optional[ContinuationAxis]
    warnings: tuple[str, ...]
    curves: tuple[CurveRequest, ...] = ()
    user_module: Optional["UserModule"] = None

    @property
    def axes(self) -> dict[str, np.ndarray]:
        """The grid axes in the order written; their cartesian product is the grid."""
        return self.grid.axes

    @property
    def base(self) -> dict[str, float]:
        """Every parameter's value at a point (the grid axes override theirs)."""
        return self.grid.base
