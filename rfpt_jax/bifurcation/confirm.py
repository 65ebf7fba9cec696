"""Brute-force confirmation of special points: the attractor's period from iterating the map."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

#: |x| beyond which an orbit counts as divergent
DIVERGED = 1e12


@functools.lru_cache(maxsize=None)
def _orbit_fn(F, names: tuple[str, ...], transient: int, keep: int):
    def run(x0, values):
        p = dict(zip(names, values))
        x = jax.lax.fori_loop(0, transient, lambda _, y: F(y, p), x0)

        def step(y, _):
            return F(y, p), y

        return jax.lax.scan(step, x, None, length=keep)[1]

    return jax.jit(run)


def iterate_orbit(F, x0, params: Mapping[str, Any], transient: int, keep: int) -> np.ndarray:
    """The ``keep`` points after ``transient`` steps of ``x' = F(x, params)`` from ``x0``."""
    names = tuple(params)
    values = jnp.asarray([float(params[n]) for n in names])
    return np.asarray(_orbit_fn(F, names, int(transient), int(keep))(jnp.asarray(x0, float), values))


def attractor_period(
    F, x0, params: Mapping[str, Any], *, transient: int = 20000, max_period: int = 64, tol: float = 1e-7
) -> int:
    """The period of the attractor reached from ``x0`` (brute force): the smallest ``p <= max_period``
    with ``|x_{n+p} - x_n| <= tol (1 + |x|)`` over ``2 max_period`` points after ``transient``
    steps; 0 when none (chaotic, quasi-periodic or not yet settled), -1 when the orbit diverges
    or is not finite."""
    tail = iterate_orbit(F, x0, params, transient, 2 * max_period + 1)
    if not np.all(np.isfinite(tail)) or np.max(np.abs(tail)) > DIVERGED:
        return -1
    scale = 1.0 + np.max(np.abs(tail))
    window = max_period + 1
    for p in range(1, max_period + 1):
        if np.max(np.abs(tail[p : p + window] - tail[:window])) <= tol * scale:
            return p
    return 0
