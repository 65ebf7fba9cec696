"""Helpers for the closed-loop tests: shipped configs with overrides, single points, traces."""

from pathlib import Path

import jax
import numpy as np

from rfpt_jax.config.schema import load_config
from rfpt_jax.sweep.traces import compute_trace

REPO = Path(__file__).resolve().parents[1]


def resolved(config: str, *overrides: str):
    return load_config(REPO / config, list(overrides))


def point(res, **params):
    """Diagnostics of one parameter set (base values updated by ``params``) as floats/arrays."""
    p = dict(res.base, **params)
    out = jax.jit(res.problem.point)(p)
    return {k: np.asarray(v) for k, v in out.items()}


def trace(res, **params):
    return compute_trace(res.problem, dict(res.base, **params))
