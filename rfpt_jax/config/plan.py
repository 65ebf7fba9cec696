"""The resolved plan of a sweep: everything a validated config decides, built once.

:func:`rfpt_jax.config.schema.load_config` returns a :class:`SweepPlan`; the sweep runner, the
in-memory sweep, notebooks and the explorer read it and never go back to the config. Example::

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
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping, Optional

import numpy as np

from rfpt_jax.analysis.precision import float32_warnings
from rfpt_jax.config import closedloop as clc
from rfpt_jax.config.grid import Grid
from rfpt_jax.engine.iteration import MapIteration
from rfpt_jax.plants.registry import is_closed_loop

if TYPE_CHECKING:  # pragma: no cover
    from rfpt_jax.config.curves import CurveRequest
    from rfpt_jax.config.schema import SweepConfig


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
    """

    name: str
    config: "SweepConfig"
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
    curves: tuple["CurveRequest", ...] = ()

    @property
    def axes(self) -> dict[str, np.ndarray]:
        """The grid axes in the order written; their cartesian product is the grid."""
        return self.grid.axes

    @property
    def base(self) -> dict[str, float]:
        """Every parameter's value at a point (the grid axes override theirs)."""
        return self.grid.base


def open_loop_problem(cfg: "SweepConfig", plant, base: Mapping[str, float]) -> MapIteration:
    """The open-loop iteration of response map ``plant`` under the controller and run sections."""
    c, r = cfg.controller, cfg.run
    tol, sol_tol = cfg.tolerances()
    noisy = "noise" in plant.param_names and (base.get("noise", 0.0) > 0 or "noise" in cfg.grid)
    return MapIteration(
        plant=plant,
        variant=c.variant,
        sigmoid=c.sigmoid,
        steps=r.steps,
        tail=r.tail,
        store_tail=r.store_tail,
        bound=r.bound,
        max_period=cfg.classify.max_period,
        tol=tol,
        sol_tol=sol_tol,
        lyap_tol=cfg.classify.lyap_tol,
        noisy=noisy,
        seed=r.seed,
        early_exit=64 if r.early_exit else 0,
        zero_one=r.zero_one,
        convergence_rate=r.convergence_rate,
    )


def _values(name: str, axes: Mapping[str, np.ndarray], base: Mapping[str, float]):
    return axes[name] if name in axes else base.get(name, 0.0)


def build_plan(cfg: "SweepConfig", plant, base: dict[str, float]) -> SweepPlan:
    """Resolve validated config ``cfg`` (its plant section already filled in) for ``plant``."""
    problem = clc.build_problem(cfg, plant) if is_closed_loop(plant) else open_loop_problem(cfg, plant, base)
    grid = Grid(cfg.axes(), base)
    run = cfg.run
    warnings = float32_warnings(
        run.dtype,
        cfg.controller.variant,
        cfg.tolerances()[0],
        _values("K_c", grid.axes, base),
        _values("r_nom", grid.axes, base),
    )
    return SweepPlan(
        name=cfg.name,
        config=cfg,
        plant=plant,
        problem=problem,
        grid=grid,
        log_axes=MappingProxyType(cfg.log_axes()),
        output=Path(cfg.output_path() or Path("sweeps") / f"{cfg.name}.h5"),
        fields=None if cfg.output_fields() is None else MappingProxyType(dict(cfg.output_fields() or {})),
        config_hash=cfg.hash(),
        config_yaml=cfg.to_yaml(),
        dtype=np.dtype(run.dtype),
        chunk=run.chunk,
        devices=run.devices,
        steps=problem.steps,
        traces=tuple(MappingProxyType(dict(t)) for t in cfg.traces),
        refine=None if cfg.refine is None else Refinement(cfg.refine.factor, cfg.refine.levels),
        continuation=None if run.continuation is None else ContinuationAxis(run.continuation, run.continuation_reverse),
        warnings=tuple(warnings),
        curves=tuple(cfg.curves),
    )
