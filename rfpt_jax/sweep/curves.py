"""The ``curves:`` requests of a plan turned into continuation-engine calls (:mod:`rfpt_jax.bifurcation`).

Each request (:class:`~rfpt_jax.config.curves.CurveRequest`) runs on the problem's map
``problem.iterate(x, params) -> x'`` with the plan's base values, overridden by the request's
``from``; its start state is ``from.x``, else the state reached after ``run.steps`` steps from
``problem.start(params)``. Its bounds are its own (never the grid's), so a request's result does
not depend on the grid, the chunking or the devices, and a rerun is bit-identical.

* ``fixed_points``: the branch of ``period``-cycles through the start, both ways, to the bounds;
* ``cascade``: the period doublings from that cycle (:class:`~rfpt_jax.bifurcation.types.Cascade`);
* ``LP``, ``PD``, ``NS``: the cycle continued along ``along[0]`` to the nearest such point, then the
  curve of those points in both ``along`` parameters, both ways
  (:func:`~rfpt_jax.bifurcation.two_parameter.two_parameter_curves`). Without such a point in
  reach the result is a curve with no points, ends ``not_found``.

A request that cannot go on is a result with its end reasons, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping, NamedTuple, Optional, Sequence

import numpy as np

from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve, SpecialPoint
from rfpt_jax.config.curves import CurveRequest
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
else:
    jax = lazy_module("jax")


@dataclass(frozen=True)
class CurveResult:
    """What one request made: its ``curves`` (a cascade's branches among them) and ``cascades``."""

    request: int
    curves: tuple[ContinuedCurve, ...]
    cascades: tuple[Cascade, ...] = ()

    @property
    def special_points(self) -> list[SpecialPoint]:
        return [sp for c in self.curves for sp in c.special]

    @property
    def stored(self):
        """What the result file stores (:func:`rfpt_jax.io.curves.write_request`): the cascade, or the curves."""
        return self.cascades[0] if self.cascades else self.curves


class Engine(NamedTuple):
    """The engine calls a request becomes (defaults: :func:`default_engine`; tests pass fakes).

    ``branch(F, x0, params, along, bounds, period, settings) -> tuple[ContinuedCurve, ...]``;
    ``cascade(F, x0, params, along, bounds, period, depth, settings) -> Cascade``;
    ``curve(F, x0, params, kind, along, bounds, period, settings) -> tuple[ContinuedCurve, ...]``
    (the ``kind`` curve nearest the start, ``along`` two parameters). ``F(x, params)`` is the
    map; ``bounds`` maps each varied parameter to ``(lo, hi)``.
    """

    branch: Callable[..., tuple[ContinuedCurve, ...]]
    cascade: Callable[..., Cascade]
    curve: Callable[..., tuple[ContinuedCurve, ...]]


class Settings(NamedTuple):
    """The numerical settings of a request (``max_steps``, ``ds``, ``ds_max``, ``tol``)."""

    max_steps: int
    ds: float
    ds_max: float
    tol: float


def default_engine() -> Engine:
    """The continuation engine of :mod:`rfpt_jax.bifurcation`."""
    from rfpt_jax.bifurcation.branch import continue_cycles
    from rfpt_jax.bifurcation.cascade import cascade as follow_cascade
    from rfpt_jax.bifurcation.two_parameter import two_parameter_curves

    def branch(F, x0, params, along, bounds, period, settings):
        return (continue_cycles(F, x0, params, along, bounds[along], period, engine_settings(settings)),)

    def cascade(F, x0, params, along, bounds, period, depth, settings):
        return follow_cascade(F, x0, params, along, bounds[along], depth, period, engine_settings(settings))

    def curve(F, x0, params, kind, along, bounds, period, settings):
        arclength = engine_settings(settings).arclength
        return tuple(two_parameter_curves(F, kind, along, params, x0, period=period, bounds=bounds, settings=arclength))

    return Engine(branch, cascade, curve)


def engine_settings(settings: Settings):
    """A request's numerical settings as the engine's
    :class:`~rfpt_jax.bifurcation.branch.ContinuationSettings`."""
    from rfpt_jax.bifurcation.arclength import ArclengthSettings
    from rfpt_jax.bifurcation.branch import ContinuationSettings

    arclength = ArclengthSettings(
        ds0=settings.ds, ds_max=settings.ds_max, newton_tol=settings.tol, max_steps=settings.max_steps
    )
    return ContinuationSettings(arclength=arclength)


def request_params(req: CurveRequest, base: Mapping[str, float]) -> dict[str, float]:
    """The parameter values a request starts from: ``base`` overridden by its ``from``."""
    return {**{k: float(v) for k, v in base.items()}, **req.start}


def settle(problem, params: Mapping[str, float], steps: int) -> np.ndarray:
    """The state after ``steps`` steps of ``problem.iterate`` from ``problem.start(params)``."""
    import jax.numpy as jnp

    p = {k: jnp.asarray(v, jnp.float64) for k, v in params.items()}

    @jax.jit
    def run(p):
        x0 = jnp.asarray(problem.start(p), jnp.float64)
        return jax.lax.fori_loop(0, steps, lambda i, x: problem.iterate(x, p), x0)

    return np.asarray(run(p), np.float64)


def compute_request(
    problem, base: Mapping[str, float], req: CurveRequest, index: int, steps: int, engine: Engine
) -> CurveResult:
    """Run request ``req`` (entry ``index`` of ``curves:``) on ``problem``'s map."""
    params = request_params(req, base)
    x0 = np.asarray(req.state, np.float64) if req.state is not None else settle(problem, params, steps)
    bounds = {k: (float(lo), float(hi)) for k, (lo, hi) in req.bounds.items()}
    settings = Settings(req.max_steps, req.ds, req.ds_max, req.tol)
    F = problem.iterate
    if req.type == "fixed_points":
        return CurveResult(
            index, _tagged(engine.branch(F, x0, params, req.along[0], bounds, req.period, settings), index)
        )
    if req.type == "cascade":
        cascade = engine.cascade(F, x0, params, req.along[0], bounds, req.period, req.cascade_depth, settings)
        branches = _tagged(cascade.branches, index)
        return CurveResult(index, branches, (_retag(cascade, index, branches),))
    curves = engine.curve(F, x0, params, req.type, tuple(req.along), bounds, req.period, settings)
    return CurveResult(index, _tagged(curves, index))


def _tagged(curves: Sequence[ContinuedCurve], index: int) -> tuple[ContinuedCurve, ...]:
    """``curves`` marked as made by request ``index`` (their special points too)."""
    import dataclasses

    return tuple(dataclasses.replace(c, request=index) for c in curves)


def _retag(cascade: Cascade, index: int, branches: tuple[ContinuedCurve, ...]) -> Cascade:
    import dataclasses

    return dataclasses.replace(cascade, request=index, branches=branches)


def compute_curves(
    plan,
    base: Optional[Mapping[str, float]] = None,
    *,
    skip: Sequence[int] = (),
    on_result: Optional[Callable[[CurveResult], Any]] = None,
    engine: Optional[Engine] = None,
) -> list[CurveResult]:
    """Every request of ``plan.curves`` not in ``skip``, in order; ``on_result`` is called with
    each as soon as it is done (the runner writes it then, so ``--resume`` keeps it)."""
    engine = engine or default_engine()
    base = plan.base if base is None else base
    out = []
    for index, req in enumerate(plan.curves):
        if index in skip:
            continue
        result = compute_request(plan.problem, base, req, index, plan.steps, engine)
        if on_result is not None:
            on_result(result)
        out.append(result)
    return out
