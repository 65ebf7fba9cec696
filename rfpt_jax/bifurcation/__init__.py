"""Bifurcation analysis by continuation: fixed points and cycles of maps ``x' = F(x, p)``
followed in one and two parameters with JAX derivatives (see the user guide's bifurcation page).

Results are the NumPy containers of :mod:`rfpt_jax.bifurcation.types`. Modules, lowest first:
:mod:`~rfpt_jax.bifurcation.arclength` (pseudo-arclength continuation of any ``H(u) = 0``, event
location), :mod:`~rfpt_jax.bifurcation.cycles` (the ``p``-cycle defining system and its test
functions), :mod:`~rfpt_jax.bifurcation.normal_forms`, :mod:`~rfpt_jax.bifurcation.smoothness`,
:mod:`~rfpt_jax.bifurcation.points` (what a located point is), :mod:`~rfpt_jax.bifurcation.confirm`
(brute force), :mod:`~rfpt_jax.bifurcation.branch` (one-parameter API),
:mod:`~rfpt_jax.bifurcation.cascade`, :mod:`~rfpt_jax.bifurcation.codim2` (codimension-2 test
functions and labels) and :mod:`~rfpt_jax.bifurcation.two_parameter` (LP/PD/NS curves in two
parameters). Names are imported on first use (JAX is not imported with
this package).
"""

from __future__ import annotations

import importlib
from typing import Any

_API = {
    "continue_cycles": "rfpt_jax.bifurcation.branch",
    "continue_cycles_batch": "rfpt_jax.bifurcation.branch",
    "find_cycle": "rfpt_jax.bifurcation.branch",
    "switch_at_flip": "rfpt_jax.bifurcation.branch",
    "ContinuationSettings": "rfpt_jax.bifurcation.branch",
    "FoundCycle": "rfpt_jax.bifurcation.branch",
    "cascade": "rfpt_jax.bifurcation.cascade",
    "two_parameter_curves": "rfpt_jax.bifurcation.two_parameter",
    "attractor_period": "rfpt_jax.bifurcation.confirm",
    "ArclengthSettings": "rfpt_jax.bifurcation.arclength",
    "continue_curve": "rfpt_jax.bifurcation.arclength",
    "locate_event": "rfpt_jax.bifurcation.arclength",
}

__all__ = sorted(_API)


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
