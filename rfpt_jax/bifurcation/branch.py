"""One-parameter continuation of fixed points and ``p``-cycles of a map ``x' = F(x, p)``: the
public API (:func:`continue_cycles`, :func:`continue_cycles_batch`, :func:`find_cycle`,
:func:`switch_at_flip`), returning :class:`~rfpt_jax.bifurcation.types.ContinuedCurve`.

A map is any ``F(x, p) -> x'`` with ``x`` a 1-D JAX array and ``p`` a dict of scalars, written
with ``jax.numpy`` (traced; forward-mode differentiable). ``F`` is a static argument: compiled
code is reused for the same function object and new parameter *values*.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, NamedTuple, Optional, Sequence, Union

import numpy as np

from rfpt_jax.bifurcation.arclength import (
    ArclengthSettings,
    continue_curve,
    correct_on_plane,
    locate_branch_point,
    locate_event,
)
from rfpt_jax.bifurcation.confirm import attractor_period, iterate_orbit
from rfpt_jax.bifurcation.cycles import TESTS, CycleSystem, Map, cycle_system
from rfpt_jax.bifurcation.points import critical_pair, describe, sorted_multipliers
from rfpt_jax.bifurcation.types import END_REASONS, ContinuedCurve, SpecialPoint
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

Bounds = Union[Sequence[float], Mapping[str, Sequence[float]]]

#: test functions that change sign with the orientation of the tangent (LP, BP)
_ODD_TESTS = np.array([True, True, False, False])


@dataclass(frozen=True)
class ContinuationSettings:
    """Settings of one-parameter cycle continuation (hashable).

    ``arclength``: step control and corrector (:class:`ArclengthSettings`); ``max_segments``:
    multiple-shooting segments of a ``p``-cycle (see :mod:`rfpt_jax.bifurcation.cycles`);
    ``events``: which of ``LP``, ``BP``, ``PD``, ``NS`` to locate; ``locate_tol``: the bracket
    length (relative to ``1 + |u|``) where event location stops (events land on the curve to
    about ``1e-13``, far inside the 1e-10 promised); ``smooth_delta``: relative offset of the
    one-sided derivatives (:mod:`rfpt_jax.bifurcation.smoothness`).
    """

    arclength: ArclengthSettings = field(default_factory=ArclengthSettings)
    max_segments: int = 32
    events: tuple[str, ...] = TESTS
    locate_tol: float = 1e-13
    smooth_delta: float = 1e-4


class FoundCycle(NamedTuple):
    """A cycle found from an attractor: ``x`` a point of it, ``period``, whether Newton converged,
    its multipliers."""

    x: np.ndarray
    period: int
    converged: bool
    multipliers: np.ndarray


# ---------------------------------------------------------------- compiled pieces (one per system)

#: step sizes passed traced, so that rescaled steps (cascade levels) reuse compiled code
_TRACED_STEPS = ("ds0", "ds_min", "ds_max")


def _static_part(arclength: ArclengthSettings) -> ArclengthSettings:
    return arclength._replace(ds0=0.0, ds_min=0.0, ds_max=0.0)


def _step_sizes(arclength: ArclengthSettings) -> np.ndarray:
    return np.array([getattr(arclength, name) for name in _TRACED_STEPS], float)


@functools.lru_cache(maxsize=None)
def _compiled(system: CycleSystem, arclength: ArclengthSettings):
    """Jitted pieces of ``system`` (``arclength`` without its step sizes, which come traced)."""

    def path(u_start, args, lower, upper, t0, steps):
        settings = arclength._replace(ds0=steps[0], ds_min=steps[1], ds_max=steps[2])
        return continue_curve(
            system.residual, u_start, args, settings=settings, lower=lower, upper=upper, t0=t0, tests=system.tests
        )

    def fixed_newton(u_start, args):
        normal = jnp.zeros_like(u_start).at[-1].set(1.0)
        return correct_on_plane(system.residual, u_start, normal, args, arclength)

    def locate(u_a, u_b, args, index, tol):
        return locate_event(system.residual, system.tests, index, u_a, u_b, args, settings=arclength, tol=tol)

    def locate_bp(u_a, u_b, args, index, tol):
        found = locate(u_a, u_b, args, index, tol)
        return locate_branch_point(system.residual, found.u, args, settings=arclength)

    both = jax.vmap(path, in_axes=(None, None, None, None, 0, None))
    return {
        "batch": jax.jit(jax.vmap(both, in_axes=(0, 0, 0, 0, None, None))),
        "one_way": jax.jit(path),
        "start": jax.jit(jax.vmap(system.start, in_axes=(0, 0, 0, None))),
        "start_along": jax.jit(system.start),
        "monodromy": jax.jit(jax.vmap(system.monodromy)),
        "newton": jax.jit(fixed_newton),
        "locate": jax.jit(jax.vmap(locate, in_axes=(0, 0, 0, 0, None))),
        "locate_bp": jax.jit(jax.vmap(locate_bp, in_axes=(0, 0, 0, 0, None))),
    }


def _pieces(system: CycleSystem, settings: ContinuationSettings):
    return _compiled(system, _static_part(settings.arclength))


def _compiled_for(system: CycleSystem):
    """Pieces that do not depend on the settings (the monodromy)."""
    return _compiled(system, _static_part(ArclengthSettings()))


# ---------------------------------------------------------------- inputs


def _names_values(params: Mapping[str, float], along: str) -> tuple[tuple[str, ...], np.ndarray]:
    names = tuple(params)
    if along not in names:
        raise ValueError(f"along: {along!r} is not a parameter of the map (parameters: {', '.join(names)})")
    return names, np.array([float(np.asarray(params[n]).reshape(-1)[0]) for n in names], float)


def parameter_bounds(bounds: Bounds, along: str) -> tuple[float, float]:
    pair = bounds[along] if isinstance(bounds, Mapping) else bounds
    lo, hi = (float(v) for v in pair)
    if not lo < hi:
        raise ValueError(f"bounds: {along} needs [lo, hi] with lo < hi, got [{lo}, {hi}]")
    return lo, hi


def _box(
    system: CycleSystem, lo: float, hi: float, state: Optional[Sequence[float]] = None
) -> tuple[np.ndarray, np.ndarray]:
    lower = np.full(system.size, -np.inf if state is None else float(state[0]))
    upper = np.full(system.size, np.inf if state is None else float(state[1]))
    lower[-1], upper[-1] = lo, hi
    return lower, upper


def _axis_vector(size: int, sign: float) -> np.ndarray:
    v = np.zeros(size)
    v[-1] = sign
    return v


# ---------------------------------------------------------------- assembling results


class _Joined(NamedTuple):
    u: np.ndarray  # (n, N+1)
    tests: np.ndarray  # (n, K)
    ends: tuple[str, str]


def _join(backward, forward) -> _Joined:
    """One curve from the backward and the forward path of the same start (host arrays)."""
    nb, nf = int(backward.count), int(forward.count)
    u_b = np.asarray(backward.u)[1:nb][::-1]
    tests_b = np.asarray(backward.tests)[1:nb][::-1] * np.where(_ODD_TESTS, -1.0, 1.0)
    u = np.concatenate([u_b, np.asarray(forward.u)[:nf]])
    tests = np.concatenate([tests_b, np.asarray(forward.tests)[:nf]])
    return _Joined(u, tests, (END_REASONS[int(backward.end)], END_REASONS[int(forward.end)]))


def _single(path) -> _Joined:
    n = int(path.count)
    return _Joined(np.asarray(path.u)[:n], np.asarray(path.tests)[:n], ("switched", END_REASONS[int(path.end)]))


def _sign_changes(tests: np.ndarray, column: int) -> np.ndarray:
    """Steps ``i`` where test ``column`` changes sign between ``i`` and ``i + 1``."""
    values = tests[:, column]
    positive = values > 0
    finite = np.isfinite(values)
    return np.nonzero((positive[1:] != positive[:-1]) & finite[1:] & finite[:-1])[0]


def padded_size(n: int) -> int:
    """The power of two at or above ``n``: batch sizes padded to it share compiled programs."""
    return 1 << max(0, (n - 1).bit_length())


def _monodromies(system: CycleSystem, period: int, us: np.ndarray, values: np.ndarray, least: int = 8) -> np.ndarray:
    """``D_x F^period`` at each row of ``us`` (with its row of ``values``), padded to a power of two
    (at least ``least``) so that few batch shapes are compiled."""
    n = len(us)
    size = max(least, padded_size(n))
    pad = lambda a: np.concatenate([a, np.repeat(a[-1:], size - n, 0)])  # noqa: E731
    args = system.args(pad(values), period)
    return np.asarray(_compiled_for(system)["monodromy"](jnp.asarray(pad(us)), args))[:n]


def _locate_group(
    system: CycleSystem,
    period: int,
    settings: ContinuationSettings,
    joined: Sequence[_Joined],
    values: np.ndarray,
    where: list[tuple[int, int, str]],
    piece: str,
    found: list[list[tuple[int, SpecialPoint]]],
) -> None:
    """Locate the events ``where`` (curve, step, label) in one vmapped call, describe them and
    add the confirmed ones to ``found``."""
    size = max(8, padded_size(len(where)))
    picks = where + [where[-1]] * (size - len(where))
    u_a = np.stack([joined[c].u[i] for c, i, _ in picks])
    u_b = np.stack([joined[c].u[i + 1] for c, i, _ in picks])
    v = np.stack([values[c] for c, _, _ in picks])
    columns = np.array([TESTS.index(label) for _, _, label in picks])
    located = _pieces(system, settings)[piece](u_a, u_b, system.args(v, period), columns, settings.locate_tol)
    u_located, converged = np.asarray(located.u), np.asarray(located.converged)
    M = _monodromies(system, period, u_located, v)
    for label in sorted({w[2] for w in where}):
        ks = [k for k, w in enumerate(where) if w[2] == label and converged[k]]
        if not ks:
            continue
        described = describe(system, period, label, u_located[ks], v[ks], M[ks], settings.smooth_delta)
        for k, point in zip(ks, described):
            if point is None:
                continue
            c, i, _ = where[k]
            near_a = np.linalg.norm(u_located[k] - u_a[k]) <= np.linalg.norm(u_located[k] - u_b[k])
            found[c].append((i, dataclasses.replace(point, curve=c, index=i if near_a else i + 1)))


def _special_points(
    system: CycleSystem, period: int, settings: ContinuationSettings, joined: Sequence[_Joined], values: np.ndarray
) -> list[list[SpecialPoint]]:
    """Locate and describe every event on every curve (one vmapped location for all)."""
    labels = [label for label in settings.events if not (label == "NS" and system.dim < 2)]
    where = [
        (c, i, label)
        for label in labels
        for c, curve in enumerate(joined)
        for i in _sign_changes(curve.tests, TESTS.index(label))
    ]
    found: list[list[tuple[int, SpecialPoint]]] = [[] for _ in joined]
    for group, piece in (
        ([w for w in where if w[2] != "BP"], "locate"),
        ([w for w in where if w[2] == "BP"], "locate_bp"),
    ):
        if group:
            _locate_group(system, period, settings, joined, values, group, piece, found)
    return [[p for _, p in sorted(points, key=lambda item: (item[0], item[1].label))] for points in found]


def _curves(
    system: CycleSystem, period: int, settings: ContinuationSettings, joined: Sequence[_Joined], values: np.ndarray
) -> list[ContinuedCurve]:
    specials = _special_points(system, period, settings, joined, values)
    along = system.names[system.along]
    fixed_names = [n for n in system.names if n != along]
    all_M = np.zeros((0, system.dim, system.dim))
    if any(len(j.u) for j in joined):
        all_u = np.concatenate([j.u for j in joined])
        all_values = np.concatenate([np.repeat(values[c][None], len(j.u), 0) for c, j in enumerate(joined)])
        all_M = _monodromies(system, period, all_u, all_values, 2 * settings.arclength.max_steps + 2)
    offsets = np.cumsum([0] + [len(j.u) for j in joined])
    curves: list[ContinuedCurve] = []
    for c, j in enumerate(joined):
        multipliers = (
            sorted_multipliers(all_M[offsets[c] : offsets[c + 1]]) if len(j.u) else np.zeros((0, system.dim), complex)
        )
        curves.append(
            ContinuedCurve(
                type="fixed_points",
                period=period,
                along=(along,),
                params={along: j.u[:, -1].copy()},
                x=j.u[:, : system.dim].copy(),
                multipliers=multipliers,
                stable=np.all(np.abs(multipliers) < 1.0, axis=-1),
                ends=j.ends,
                special=tuple(specials[c]),
                fixed={name: float(values[c][system.names.index(name)]) for name in fixed_names},
            )
        )
    return curves


# ---------------------------------------------------------------- public API


def continue_cycles_batch(
    F: Map,
    x0,
    params: Mapping[str, Any],
    along: str,
    bounds: Bounds,
    period: int = 1,
    settings: ContinuationSettings = ContinuationSettings(),
    state_bounds: Optional[Sequence[float]] = None,
) -> list[ContinuedCurve]:
    """:func:`continue_cycles` for many starts in one vmapped call: ``x0`` of shape ``(B, dim)``,
    each entry of ``params`` a scalar or an array of ``B`` values (so seeds and curves at other
    fixed parameters go together). Returns one curve per start, in order (``special[i].curve``
    is the curve's position)."""
    x0 = np.atleast_2d(np.asarray(x0, float))
    count, dim = x0.shape
    names, _ = _names_values(params, along)
    values = np.stack([np.broadcast_to(np.asarray(params[n], float), (count,)) for n in names], axis=1)
    lo, hi = parameter_bounds(bounds, along)
    system = cycle_system(F, names, along, period, dim, settings.max_segments)
    pieces = _pieces(system, settings)
    args = system.args(values, period)
    u_start, _ = pieces["start"](jnp.asarray(x0), args, jnp.asarray(values[:, system.along]), None)
    lower, upper = _box(system, lo, hi, state_bounds)
    directions = np.stack([_axis_vector(system.size, -1.0), _axis_vector(system.size, 1.0)])
    paths = pieces["batch"](
        u_start,
        args,
        jnp.asarray(np.tile(lower, (count, 1))),
        jnp.asarray(np.tile(upper, (count, 1))),
        jnp.asarray(directions),
        jnp.asarray(_step_sizes(settings.arclength)),
    )
    host = jax.tree_util.tree_map(np.asarray, paths)
    joined = [
        _join(
            jax.tree_util.tree_map(lambda leaf, c=c: leaf[c, 0], host),
            jax.tree_util.tree_map(lambda leaf, c=c: leaf[c, 1], host),
        )
        for c in range(count)
    ]
    return _curves(system, period, settings, joined, values)


def continue_cycles(
    F: Map,
    x0,
    params: Mapping[str, Any],
    along: str,
    bounds: Bounds,
    period: int = 1,
    settings: ContinuationSettings = ContinuationSettings(),
    state_bounds: Optional[Sequence[float]] = None,
) -> ContinuedCurve:
    """Follow the ``period``-cycle of ``F`` through (near) ``x0`` at ``params`` as ``params[along]``
    varies, in both directions until ``bounds`` (``(lo, hi)`` or ``{along: (lo, hi)}``; optionally
    ``state_bounds = (lo, hi)`` on every state component), with its
    multipliers, stability and special points (LP, BP, PD, NS located to about 1e-13, confirmed by
    the multipliers, with normal-form coefficients or one-sided derivatives).

    ``x0`` need not lie on the cycle: the orbit from it gives the starting guess and the first
    corrector step puts it on the branch (start from an attractor with :func:`find_cycle`). The
    steps run from the low end of ``along`` to the high end (on a branch without folds);
    ``ends`` gives the reason at each; a NaN from ``F`` ends the curve, it never raises.

    Example::

        def logistic(x, p):
            return p["r"] * x * (1 - x)

        curve = continue_cycles(logistic, [0.6], {"r": 2.5}, "r", (2.0, 3.3))
        [(s.label, s.params["r"], s.coefficient) for s in curve.special]  # [("PD", 3.0, 9.0)]
    """
    params_b = {name: np.atleast_1d(np.asarray(value, float))[:1] for name, value in params.items()}
    x0_b = np.atleast_2d(np.asarray(x0, float))
    return continue_cycles_batch(F, x0_b, params_b, along, bounds, period, settings, state_bounds)[0]


def switch_at_flip(
    F: Map,
    point: SpecialPoint,
    along: str,
    bounds: Bounds,
    settings: ContinuationSettings = ContinuationSettings(),
    step: Optional[float] = None,
) -> ContinuedCurve:
    """The branch of ``2p``-cycles born at the flip ``point`` of a ``p``-cycle (branch switching):
    the doubled cycle starts at ``x* + h q_j`` along the critical eigenvector ``q`` carried around
    the cycle (``q_{j+p} = -q_j``; the new branch's tangent at the flip, orthogonal to the old
    branch) and is continued one way (its first end is ``switched``). ``step``: the offset ``h``
    (default the first step ``ds0``)."""
    names, values = _names_values(point.params, along)
    dim = int(np.asarray(point.x).shape[0])
    lo, hi = parameter_bounds(bounds, along)
    single = cycle_system(F, names, along, point.period, dim, settings.max_segments)
    u_point, _ = _pieces(single, settings)["start_along"](
        jnp.asarray(point.x), single.args(values, point.period), point.params[along], None
    )
    M = _monodromies(single, point.period, np.asarray(u_point)[None], values[None])[0]
    q, _, _ = critical_pair(M, -1.0)
    period = 2 * point.period
    doubled = cycle_system(F, names, along, period, dim, settings.max_segments)
    pieces = _pieces(doubled, settings)
    args = doubled.args(values, period)
    u_flip, tangent = pieces["start_along"](jnp.asarray(point.x), args, point.params[along], jnp.asarray(q))
    tangent = np.asarray(tangent) / np.linalg.norm(np.asarray(tangent))
    h = settings.arclength.ds0 if step is None else step
    lower, upper = _box(doubled, lo, hi)
    path = pieces["one_way"](
        jnp.asarray(np.asarray(u_flip) + h * tangent),
        args,
        jnp.asarray(lower),
        jnp.asarray(upper),
        jnp.asarray(tangent),
        jnp.asarray(_step_sizes(settings.arclength)),
    )
    return _curves(doubled, period, settings, [_single(jax.tree_util.tree_map(np.asarray, path))], values[None])[0]


def find_cycle(
    F: Map,
    x0,
    params: Mapping[str, Any],
    period: Optional[int] = None,
    *,
    transient: int = 2000,
    max_period: int = 64,
    settings: ContinuationSettings = ContinuationSettings(),
) -> FoundCycle:
    """The attracting cycle reached from ``x0``: iterate ``transient`` steps, read the period
    (brute force, :func:`rfpt_jax.bifurcation.confirm.attractor_period`; or take ``period``), then
    Newton's method on ``F^period(x) = x`` at fixed parameters. ``converged`` is False (never an
    exception) where no period up to ``max_period`` is seen or Newton fails."""
    x0 = np.asarray(x0, float)
    names = tuple(params)
    values = np.array([float(params[n]) for n in names])
    end = iterate_orbit(F, x0, params, transient, 1)[-1]
    if period is None:
        period = attractor_period(F, end, params, transient=0, max_period=max_period)
    if period <= 0 or not np.all(np.isfinite(end)):
        return FoundCycle(end, max(period, 0), False, np.full(x0.shape[0], np.nan, complex))
    system = cycle_system(F, names, names[0], period, x0.shape[0], settings.max_segments)
    pieces = _pieces(system, settings)
    args = system.args(values, period)
    u_start, _ = pieces["start_along"](jnp.asarray(end), args, values[0], None)
    corrected = pieces["newton"](u_start, args)
    u = np.asarray(corrected.u)
    M = _monodromies(system, period, u[None], values[None])[0]
    return FoundCycle(u[: x0.shape[0]], period, bool(corrected.converged), sorted_multipliers(M))
