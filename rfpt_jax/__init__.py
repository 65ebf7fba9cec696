"""rfpt-jax: vectorised parameter sweeps of Robust Fixed Point Transformation controllers.

The public API (``import rfpt_jax as rj``)::

    plan = rj.load_config("configs/affine.yaml", ["controller.Lam=0.5"])  # a SweepPlan
    result = rj.sweep_in_memory(plan)           # arrays: result.axes, result.fields["regime"]
    summary = rj.sweep_to_file(plan, "sweeps/affine.h5", force=True)
    stored = rj.load_result("sweeps/affine.h5")
    ds = rj.open_dataset("sweeps/affine.h5")    # xarray.Dataset with CF attributes
    fig = rj.plot.regime_map("sweeps/affine.h5")  # or rj.plot.regime_map(result)

* configs: :func:`load_config` / :func:`parse_config` -> :class:`SweepPlan` (problem, grid, base
  values, output, hash; :class:`ConfigError` lists every problem, :class:`UserCodeError` (a
  :class:`ConfigError`) names the line of a user's plant module that is wrong);
* sweeps: :func:`sweep_in_memory`, :func:`sweep_to_file`, :func:`continuation` (orbit
  diagrams), and the lower-level :class:`Grid` / :func:`sweep_to_arrays` for any problem;
* results: :func:`load_result`, :class:`Regime` and :data:`REGIME_NAMES`; closed-loop time
  series: :func:`compute_trace` / :func:`trace_run` (computed), :func:`read_trace` (stored),
  summarised by :func:`tracking_rms`, :func:`divergence_time`, :func:`trace_summary`, :func:`rms`,
  :func:`second_difference_rms`;
* controller blocks used on their own: :func:`fractional_coefficients` (the fractional
  kinematic block), :class:`PolynomialDifferentiator` and :func:`chained_differences`;
* figures: :mod:`rfpt_jax.plot`;
* users' plants: :class:`PlantConfig`, and for mechanical plants :class:`MechanicalConfig`,
  :class:`MechanicalPlant`, :func:`build_mechanical` (see ``examples/duffing.py``).

Layers, lowest first (each imports only those below it): :mod:`~rfpt_jax.constraints`,
:mod:`~rfpt_jax.version`, :mod:`~rfpt_jax.lazy` (JAX imported on first use) and :mod:`~rfpt_jax.shipped`
(the shipped configs and examples); :mod:`~rfpt_jax.analysis` (classification, diagnostics, refinement
algorithm); :mod:`~rfpt_jax.bifurcation` (continuation of fixed points and cycles of any map
``F(x, p)``: curves, special points, normal forms, cascades); :mod:`~rfpt_jax.controllers` (maps, sigmoids, tuning, kinematics); :mod:`~rfpt_jax.plants`
(interface and models); :mod:`~rfpt_jax.engine` (one grid point: open-loop orbit, closed loop);
:mod:`~rfpt_jax.io` (result files); :mod:`~rfpt_jax.config` (YAML schema and resolution);
:mod:`~rfpt_jax.sweep` (grids, devices, runner); :mod:`~rfpt_jax.plot`; :mod:`~rfpt_jax.cli`.

Names are imported on first use, so ``import rfpt_jax`` is cheap and reading or plotting a file
never imports JAX; nor does validating a config (JAX is imported when a problem is first traced). Importing the package enables float64 in JAX (``jax_enable_x64``): the
thesis's gains span ``|K_c| ~ 1e9`` with ``A_c ~ 1e-10``, where float32 is not enough; float32 runs
are selected per sweep with ``run.dtype: float32``.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import TYPE_CHECKING

from rfpt_jax.version import package_version

# float64 by default without importing JAX here: JAX reads JAX_ENABLE_X64 when it is first
# imported (a JAX imported earlier is switched directly).
if "jax" in sys.modules:
    sys.modules["jax"].config.update("jax_enable_x64", True)
else:
    os.environ["JAX_ENABLE_X64"] = "1"

__version__ = package_version()

#: public name -> module that defines it
_API = {
    "Regime": "rfpt_jax.analysis.classify",
    "REGIME_NAMES": "rfpt_jax.analysis.classify",
    "rms": "rfpt_jax.analysis.tracking",
    "tracking_rms": "rfpt_jax.analysis.tracking",
    "divergence_time": "rfpt_jax.analysis.tracking",
    "trace_summary": "rfpt_jax.analysis.tracking",
    "second_difference_rms": "rfpt_jax.analysis.tracking",
    "ConfigError": "rfpt_jax.config.errors",
    "UserCodeError": "rfpt_jax.config.errors",
    "load_config": "rfpt_jax.config.schema",
    "parse_config": "rfpt_jax.config.schema",
    "SweepPlan": "rfpt_jax.config.plan",
    "Grid": "rfpt_jax.config.grid",
    "sweep_in_memory": "rfpt_jax.sweep.in_memory",
    "SweepResult": "rfpt_jax.sweep.in_memory",
    "sweep_to_file": "rfpt_jax.sweep.runner",
    "SweepSummary": "rfpt_jax.sweep.runner",
    "SweepRefused": "rfpt_jax.io.existing",
    "Interrupted": "rfpt_jax.sweep.runner",
    "sweep_to_arrays": "rfpt_jax.sweep.driver",
    "continuation": "rfpt_jax.sweep.continuation",
    "compute_trace": "rfpt_jax.sweep.traces",
    "trace_run": "rfpt_jax.sweep.traces",
    "load_result": "rfpt_jax.io.storage",
    "open_dataset": "rfpt_jax.io.dataset",
    "read_trace": "rfpt_jax.io.traces",
    "fractional_coefficients": "rfpt_jax.controllers.kinematics",
    "PolynomialDifferentiator": "rfpt_jax.controllers.differentiator",
    "chained_differences": "rfpt_jax.controllers.differentiator",
    "PlantConfig": "rfpt_jax.plants.base",
    "MechanicalConfig": "rfpt_jax.plants.base",
    "MechanicalPlant": "rfpt_jax.plants.base",
    "build_mechanical": "rfpt_jax.plants.base",
    "explore": "rfpt_jax.explore",
}
_MODULES = ("plot", "plants", "analysis", "controllers", "engine", "io", "config", "sweep")

__all__ = sorted([*_API, *_MODULES, "__version__"])


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
    elif name in _MODULES:
        value = importlib.import_module(f"rfpt_jax.{name}")
    else:
        raise AttributeError(f"module 'rfpt_jax' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return __all__


if TYPE_CHECKING:  # pragma: no cover
    from rfpt_jax import analysis, config, controllers, engine, io, plants, plot, sweep  # noqa: F401
    from rfpt_jax.analysis.classify import REGIME_NAMES, Regime  # noqa: F401
    from rfpt_jax.analysis.tracking import (  # noqa: F401
        divergence_time,
        rms,
        second_difference_rms,
        trace_summary,
        tracking_rms,
    )
    from rfpt_jax.config.errors import ConfigError, UserCodeError  # noqa: F401
    from rfpt_jax.config.grid import Grid  # noqa: F401
    from rfpt_jax.config.plan import SweepPlan  # noqa: F401
    from rfpt_jax.config.schema import load_config, parse_config  # noqa: F401
    from rfpt_jax.controllers.differentiator import PolynomialDifferentiator, chained_differences  # noqa: F401
    from rfpt_jax.controllers.kinematics import fractional_coefficients  # noqa: F401
    from rfpt_jax.io.dataset import open_dataset  # noqa: F401
    from rfpt_jax.io.existing import SweepRefused  # noqa: F401
    from rfpt_jax.io.storage import load_result  # noqa: F401
    from rfpt_jax.io.traces import read_trace  # noqa: F401
    from rfpt_jax.plants.base import (  # noqa: F401
        MechanicalConfig,
        MechanicalPlant,
        PlantConfig,
        build_mechanical,
    )
    from rfpt_jax.sweep.continuation import continuation  # noqa: F401
    from rfpt_jax.sweep.driver import sweep_to_arrays  # noqa: F401
    from rfpt_jax.sweep.in_memory import SweepResult, sweep_in_memory  # noqa: F401
    from rfpt_jax.sweep.runner import Interrupted, SweepSummary, sweep_to_file  # noqa: F401
    from rfpt_jax.sweep.traces import compute_trace, trace_run  # noqa: F401
