"""Orbit diagrams with continuation: follow an attractor along one parameter axis.

The ordinary sweep starts every grid point from the plant's initial input (``plant.r0``), so each
point shows the attractor whose basin contains that start. In *continuation* mode one axis (say
``A_c``) is scanned with ``lax.scan`` in order, and each value starts from the final input of the
previous value, as ChaosTools' ``orbitdiagram`` does when no initial state is given. This follows
one attractor until it disappears, and running the axis up and down (``reverse``) reveals
hysteresis (coexisting attractors). The scan is vmapped over all the other grid points, which go
through the usual chunked, sharded sweep driver. A value whose orbit diverges hands the *initial*
input (``plant.r0``) to the next value rather than its frozen state, so one blow-up does not end
the branch. The carried input is nudged by ``kick * (1 + |r|)`` (default ``1e-4``): the solution
``r*`` of the RFPT maps does not move with ``A_c`` or ``K_c`` (``G(r*) = r*`` exactly in floating
point), so without the nudge a branch sitting on ``r*`` would stay there after ``r*`` loses
stability, and the final approach (monotone or precursor) would not be seen.

Config: ``run.continuation: A_c`` (a grid axis; not ``r0``) and ``run.continuation_reverse``.
In the result file the continuation axis is stored as the *last* grid axis (each outer point then
fills one contiguous run of the flattened grid).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import jax
import jax.numpy as jnp
import numpy as np

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays


@dataclass(frozen=True)
class Continuation:
    """A sweep problem whose ``point(params)`` runs ``problem`` over ``axis = values`` in order,
    carrying the final input; outputs gain a leading ``len(values)`` dimension (in the order of
    ``values`` also when ``reverse``)."""

    problem: Any  # an open-loop problem (rfpt_jax.engine.iteration.OrbitProblem)
    axis: str
    values: tuple[float, ...]
    reverse: bool = False
    kick: float = 1e-4

    def point(self, params) -> dict[str, jax.Array]:
        vals = jnp.asarray(self.values, self.problem.param_dtype(params))
        if self.reverse:
            vals = vals[::-1]

        def start(v):
            return self.problem.start({**params, self.axis: v})

        def body(r, v):
            p = {**params, self.axis: v}
            out, r_end = self.problem.point_from(p, r)
            restart = out["regime"] == Regime.DIVERGENT
            nudged = r_end + self.kick * (1.0 + jnp.abs(r_end))
            return jnp.where(restart, start(v), nudged), out

        _, outs = jax.lax.scan(body, start(vals[0]), vals)
        if self.reverse:
            outs = jax.tree_util.tree_map(lambda a: a[::-1], outs)
        return outs


def continuation(
    problem, base: dict, axis: str, values, others: Optional[dict] = None, *, reverse: bool = False, **sweep_kw
) -> dict[str, np.ndarray]:
    """Continuation along ``axis`` over ``values`` (ascending, or descending with ``reverse``),
    vmapped over the grid of ``others`` (axes dict, may be empty).

    Returns arrays of shape ``others shape + (len(values),) + trailing``, the same layout as
    ``sweep_to_arrays(problem, Grid({**others, axis: values}, base))`` of the independent mode.
    Example (thesis 4.1, follow the attractor up and down in ``A_c``)::

        up = continuation(problem, base, "A_c", np.linspace(0.5, 3, 500))
        down = continuation(problem, base, "A_c", np.linspace(0.5, 3, 500), reverse=True)
    """
    values = tuple(float(v) for v in np.asarray(values, np.float64))
    wrapped = Continuation(problem, axis, values, reverse)
    return sweep_to_arrays(wrapped, Grid(dict(others or {}), base), **sweep_kw)


@dataclass(frozen=True)
class FileLayout:
    """What the runner computes for a plan: ``problem`` over ``grid``; each point of ``grid``
    fills ``per_point`` consecutive flat entries of the file grid given by ``file_axes``."""

    problem: Any
    grid: Grid
    file_axes: dict
    per_point: int


def file_layout(plan) -> FileLayout:
    """Independent points of a :class:`~rfpt_jax.config.plan.SweepPlan`, or, with a continuation
    axis, one continuation line per point of the other axes (the axis stored last)."""
    axes = plan.grid.axes
    if plan.continuation is None:
        return FileLayout(plan.problem, plan.grid, axes, 1)
    axis = plan.continuation.axis
    others = {k: v for k, v in axes.items() if k != axis}
    values = tuple(float(v) for v in axes[axis])
    wrapped = Continuation(plan.problem, axis, values, plan.continuation.reverse)
    return FileLayout(wrapped, Grid(others, plan.base), {**others, axis: axes[axis]}, len(values))
