"""rfpt-jax: vectorised parameter sweeps of Robust Fixed Point Transformation controllers.

The public API (``import rfpt_jax as rj``)::

    resolved = rj.load_config("configs/affine.yaml", ["controller.Lam=0.5"])
    summary = rj.sweep_to_file(resolved, "sweeps/affine.h5", force=True)
    result = rj.load_result("sweeps/affine.h5")
    ds = rj.open_dataset("sweeps/affine.h5")          # xarray.Dataset with CF attributes
    fig = rj.plot.regime_map("sweeps/affine.h5")

Layers, lowest first (each imports only those below it): :mod:`~rfpt_jax.constraints` and
:mod:`~rfpt_jax.version`; :mod:`~rfpt_jax.analysis` (classification, diagnostics, refinement
algorithm); :mod:`~rfpt_jax.controllers` (maps, sigmoids, tuning, kinematics); :mod:`~rfpt_jax.plants`
(interface and models); :mod:`~rfpt_jax.engine` (one grid point: open-loop orbit, closed loop);
:mod:`~rfpt_jax.io` (result files); :mod:`~rfpt_jax.config` (YAML schema and resolution);
:mod:`~rfpt_jax.sweep` (grids, devices, runner); :mod:`~rfpt_jax.plot`; :mod:`~rfpt_jax.cli`.

Names are imported on first use, so ``import rfpt_jax`` is cheap and reading or plotting a file
never imports JAX. Importing the package enables float64 in JAX (``jax_enable_x64``): the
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
    "ConfigError": "rfpt_jax.config.schema",
    "load_config": "rfpt_jax.config.schema",
    "parse_config": "rfpt_jax.config.schema",
    "sweep_to_file": "rfpt_jax.sweep.runner",
    "Grid": "rfpt_jax.sweep.driver",
    "sweep_to_arrays": "rfpt_jax.sweep.driver",
    "load_result": "rfpt_jax.io.storage",
    "open_dataset": "rfpt_jax.io.dataset",
    "read_trace": "rfpt_jax.io.traces",
    "PlantConfig": "rfpt_jax.plants.base",
    "MechanicalConfig": "rfpt_jax.plants.base",
    "MechanicalPlant": "rfpt_jax.plants.base",
    "build_mechanical": "rfpt_jax.plants.base",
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
    from rfpt_jax.config.schema import ConfigError, load_config, parse_config  # noqa: F401
    from rfpt_jax.io.dataset import open_dataset  # noqa: F401
    from rfpt_jax.io.storage import load_result  # noqa: F401
    from rfpt_jax.io.traces import read_trace  # noqa: F401
    from rfpt_jax.plants.base import (  # noqa: F401
        MechanicalConfig,
        MechanicalPlant,
        PlantConfig,
        build_mechanical,
    )
    from rfpt_jax.sweep.driver import Grid, sweep_to_arrays  # noqa: F401
    from rfpt_jax.sweep.runner import sweep_to_file  # noqa: F401
