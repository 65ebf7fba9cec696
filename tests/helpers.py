"""Small helpers shared by the tests."""

import numpy as np

from rfpt_jax.config.schema import parse_config
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays

THESIS_41 = {
    "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0},
    "controller": {"variant": "siso", "sigmoid": "rational", "K_c": -6.0, "B_c": 1.0, "A_c": 0.2, "Lam": 0.9},
    "run": {"steps": 4000, "tail": 1000},
}


def deep_update(base, upd):
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for k, v in upd.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_update(out[k], v)
        else:
            out[k] = v
    return out


def sweep(raw, dtype=np.float64, **kw):
    """Resolve a raw config dict and sweep it in memory; returns (resolved, arrays)."""
    resolved = parse_config(raw)
    grid = Grid(resolved.axes, resolved.base)
    return resolved, sweep_to_arrays(resolved.problem, grid, dtype=dtype, **kw)
