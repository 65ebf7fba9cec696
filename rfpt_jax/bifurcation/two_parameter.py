"""Two-parameter curves of LP, PD and NS points of ``p``-cycles (minimally augmented systems).

A curve of codimension-1 points in the parameter plane ``(a, b)`` (``along = (a, b)``) is the zero
set of ``H(u) = (cycle residuals, g)`` with unknowns ``u = (x_0, ..., x_{m-1}, [kappa], a, b)``: the
``m`` multiple-shooting starts of the cycle (:class:`rfpt_jax.bifurcation.cycles.CycleSystem`),
for NS the cosine ``kappa`` of the rotation angle, and the two parameters. ``g`` comes from a
bordered linear system (Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*,
ch. 3-4; Kuznetsov, *Elements of Applied Bifurcation Theory*, sec. 10.3 and 10.4; MatContM's
curves of maps), with ``M`` the monodromy matrix (``D_x F^p``):

* ``LP``: ``A = M - I``; ``PD``: ``A = M + I``; the scalar ``g`` solves
  ``[[A, b], [c^T, 0]] [v; g] = [0; 1]`` and vanishes exactly where ``A`` is singular;
* ``NS``: ``A = M^2 - 2 kappa M + I`` (singular with a two-dimensional kernel where ``M`` has the
  pair ``exp(+-i theta)``, ``kappa = cos theta``); the 2x2 ``G`` solves
  ``[[A, B], [C^T, 0]] [V; G] = [0; I_2]``, and two of its four entries (chosen at the start as
  the best-conditioned pair) are the equations.

The borders ``b, c`` (``B, C``) are the singular vectors of ``A`` at the start. Every derivative
is by :func:`jax.jacfwd` through the map and the linear solves. The curve itself is followed by
:func:`rfpt_jax.bifurcation.arclength.continue_curve`; its test functions for codimension-2
points are in :mod:`rfpt_jax.bifurcation.codim2`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any, Mapping, NamedTuple, Optional

import numpy as np

from rfpt_jax.bifurcation.arclength import ArclengthSettings, continue_curve, first_tangent, locate_event
from rfpt_jax.bifurcation.branch import padded_size
from rfpt_jax.bifurcation.codim2 import CurveTests, label_for, normal_form_test
from rfpt_jax.bifurcation.cycles import TESTS, CycleArgs, CycleSystem, cycle_system
from rfpt_jax.bifurcation.points import describe, sorted_multipliers
from rfpt_jax.bifurcation.types import END_REASONS, ContinuedCurve, SpecialPoint
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

CURVE_KINDS = ("LP", "PD", "NS")
#: unordered pairs of entries of the flattened 2x2 ``G`` of an NS curve (its equation candidates)
G_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


class CurveArgs(NamedTuple):
    """Data of one curve (traced, so ``vmap`` runs many curves at once).

    ``values``: every parameter's value in the order of the system's ``names`` (the two varied
    ones are overwritten by ``u``); ``right``, ``left``: the borders ``c`` and ``b`` (shape
    ``(dim, k)``, ``k = 1`` for LP/PD, 2 for NS); ``pick``: the two entries of the flattened ``G``
    used as equations (NS; ignored otherwise).
    """

    values: Any
    right: Any
    left: Any
    pick: Any


class Bordered(NamedTuple):
    """The solution of the bordered system at a point: ``G`` (``(k, k)``), the right and left
    (approximate) null vectors ``V``, ``W`` of ``A`` (``(dim, k)``) and ``M``."""

    G: Any
    V: Any
    W: Any
    M: Any


@dataclass(frozen=True)
class CurveSystem:
    """The ``kind`` curve (LP, PD or NS) of ``period``-cycles in the parameters
    ``(names[cycle.along], names[second])`` (static: hashable, one compilation per system)."""

    kind: str
    cycle: CycleSystem
    second: int
    period: int

    @property
    def steps(self) -> int:
        """Map steps per shooting segment."""
        return self.period // self.cycle.segments

    @property
    def dim(self) -> int:
        return self.cycle.dim

    @property
    def states(self) -> int:
        """Unknowns of the cycle (the multiple-shooting starts)."""
        return self.cycle.segments * self.cycle.dim

    @property
    def extra(self) -> int:
        """Unknowns besides the cycle and the parameters (``kappa`` for NS)."""
        return 1 if self.kind == "NS" else 0

    @property
    def size(self) -> int:
        """Unknowns ``N + 1`` of the defining system."""
        return self.states + self.extra + 2

    @property
    def border_rank(self) -> int:
        return 2 if self.kind == "NS" else 1

    @property
    def along(self) -> tuple[str, str]:
        return self.cycle.names[self.cycle.along], self.cycle.names[self.second]

    def split(self, u):
        """The cycle system's unknowns ``(x_0, ..., x_{m-1}, a)`` of ``u``."""
        return jnp.concatenate([u[: self.states], u[-2:-1]])

    def cycle_values(self, u, values) -> CycleArgs:
        """The cycle system's data at ``u`` (``b`` set from ``u``)."""
        return CycleArgs(values.at[self.second].set(u[-1]), self.steps)

    def cycle_args(self, values) -> CycleArgs:
        """The cycle system's data for the one-parameter search (``b`` as in ``values``)."""
        return CycleArgs(values, self.steps)

    def kappa(self, u):
        return u[self.states] if self.kind == "NS" else jnp.zeros((), u.dtype)

    def monodromy(self, u, values):
        """``D_x F^p`` at the cycle of ``u``."""
        return self.cycle.monodromy(self.split(u), self.cycle_values(u, values))

    def matrix(self, M, kappa):
        """``A``: ``M - I`` (LP), ``M + I`` (PD), ``M^2 - 2 kappa M + I`` (NS)."""
        identity = jnp.eye(self.dim, dtype=M.dtype)
        if self.kind == "LP":
            return M - identity
        if self.kind == "PD":
            return M + identity
        return M @ M - 2.0 * kappa * M + identity

    def bordered(self, u, args: CurveArgs) -> Bordered:
        """Solve the bordered system and its transpose at ``u``."""
        M = self.monodromy(u, args.values)
        A = self.matrix(M, self.kappa(u))
        k = self.border_rank
        full = jnp.block([[A, args.left], [args.right.T, jnp.zeros((k, k), A.dtype)]])
        rhs = jnp.concatenate([jnp.zeros((self.dim, k), A.dtype), jnp.eye(k, dtype=A.dtype)])
        solution = jnp.linalg.solve(full, rhs)
        adjoint = jnp.linalg.solve(full.T, rhs)
        return Bordered(solution[self.dim :], solution[: self.dim], adjoint[: self.dim], M)

    def equations(self, u, args: CurveArgs):
        """The bifurcation equations: ``g`` (LP, PD) or the two picked entries of ``G`` (NS)."""
        G = self.bordered(u, args).G
        if self.kind == "NS":
            return G.ravel()[args.pick]
        return G.ravel()

    def residual(self, u, args: CurveArgs):
        """``H(u)``: the cycle residuals, then the bifurcation equations."""
        cycle = self.cycle.residual(self.split(u), self.cycle_values(u, args.values))
        return jnp.concatenate([cycle, self.equations(u, args)])

    def all_entries(self, u, args: CurveArgs):
        """Every entry of ``G`` (NS: used to choose the picked pair)."""
        return self.bordered(u, args).G.ravel()


def curve_system(
    kind: str, F, names: tuple[str, ...], along: tuple[str, str], period: int, dim: int, max_segments: int = 32
) -> CurveSystem:
    """The :class:`CurveSystem` of ``kind`` curves of ``period``-cycles of ``F`` in ``along``."""
    if kind not in CURVE_KINDS:
        raise ValueError(f"curve kind {kind!r}; allowed: {', '.join(CURVE_KINDS)}")
    if len(along) != 2 or along[0] == along[1] or not set(along) <= set(names):
        raise ValueError(f"along {along!r}: two different parameters of {', '.join(names)}")
    cycle = cycle_system(F, tuple(names), along[0], period, dim, max_segments)
    return CurveSystem(kind, cycle, tuple(names).index(along[1]), period)


def borders(system: CurveSystem, u, values):
    """Borders at ``u``: the right and left singular vectors of ``A`` of its smallest singular
    values (``(dim, k)`` each), so that the bordered matrix is well conditioned near ``u``."""
    M = system.monodromy(u, values)
    A = system.matrix(M, system.kappa(u))
    left, _, right_h = jnp.linalg.svd(A)
    k = system.border_rank
    return right_h[-k:].T, left[:, -k:]


def _first_sign_change(column, count):
    """Index ``i`` of the first sign change between rows ``i`` and ``i + 1`` of ``column`` among
    the first ``count`` rows, and whether there is one."""
    rows = column.shape[0]
    valid = jnp.arange(rows - 1) + 1 < count
    change = valid & (jnp.sign(column[:-1]) != jnp.sign(column[1:])) & jnp.isfinite(column[:-1] * column[1:])
    return jnp.argmax(change), jnp.any(change)


def nearest_event(cycle: CycleSystem, test: int, u_start, values: CycleArgs, lower, upper, settings: ArclengthSettings):
    """The event ``cycle.tests(...)[test]`` nearest to ``u_start`` in the continued parameter: the
    cycle is continued both ways from ``u_start`` (vmapped over the two senses) and the first sign
    change each way is located. Returns the cycle unknowns there and whether one was found
    (pure; vmappable)."""
    settings = settings._replace(direction=1)
    senses = jnp.asarray([1.0, -1.0], u_start.dtype)

    def one_way(sense):
        t0 = jnp.zeros_like(u_start).at[-1].set(sense)
        path = continue_curve(
            cycle.residual, u_start, values, settings=settings, lower=lower, upper=upper, t0=t0, tests=cycle.tests
        )
        i, any_change = _first_sign_change(path.tests[:, test], path.count)
        event = locate_event(cycle.residual, cycle.tests, test, path.u[i], path.u[i + 1], values, settings=settings)
        ok = any_change & event.converged
        return event.u, ok, jnp.where(ok, jnp.abs(event.u[-1] - u_start[-1]), jnp.inf)

    u, ok, distance = jax.vmap(one_way)(senses)
    nearer = jnp.argmin(distance)
    return u[nearer], ok[nearer]


def start_args(system: CurveSystem, u, values) -> CurveArgs:
    """The curve's data at its start ``u``: borders there and, for NS, the pair of entries of
    ``G`` whose equations give the best-conditioned Jacobian (largest smallest singular value)."""
    right, left = borders(system, u, values)
    args = CurveArgs(values, right, left, jnp.zeros(2, jnp.int32))
    if system.kind != "NS":
        return args

    def every_entry(v):
        cycle = system.cycle.residual(system.split(v), system.cycle_values(v, values))
        return jnp.concatenate([cycle, system.all_entries(v, args)])

    jac = jax.jacfwd(every_entry)(u)
    pairs = jnp.asarray(G_PAIRS, jnp.int32)

    def conditioning(pair):
        rows = jnp.concatenate([jac[: system.states], jac[system.states + pair]])
        return jnp.linalg.svd(rows, compute_uv=False)[-1]

    best = jnp.argmax(jax.vmap(conditioning)(pairs))
    return args._replace(pick=pairs[best])


def follow_both_ways(system: CurveSystem, tests, u, args: CurveArgs, lower, upper, settings: ArclengthSettings):
    """The curve through ``u`` followed both ways: an :class:`ArclengthPath` with a leading axis
    of two (0: along the SVD null vector of ``dH/du``, 1: against it). Pure; vmappable."""
    tangent = first_tangent(system.residual, u, args)
    settings = settings._replace(direction=1)

    def run(t0):
        return continue_curve(system.residual, u, args, settings=settings, lower=lower, upper=upper, t0=t0, tests=tests)

    return jax.vmap(run)(jnp.stack([tangent, -tangent]))


@partial(jax.jit, static_argnums=(0, 1, 5))
def _events_batch(system: CurveSystem, test: int, x0, values, bounds, settings: ArclengthSettings):
    """From each ``x0``, the cycle's nearest event ``test`` along ``a`` (:func:`nearest_event`)
    and the monodromy matrix there."""
    lower, upper = bounds
    cycle = system.cycle

    def one(x, v):
        args = system.cycle_args(v)
        u_start, _ = cycle.start(x, args, v[cycle.along])
        event, found = nearest_event(cycle, test, u_start, args, lower, upper, settings)
        return event, found, cycle.monodromy(event, args)

    return jax.vmap(one)(x0, values)


@partial(jax.jit, static_argnums=(0, 1, 5))
def _curves_batch(system: CurveSystem, tests, u_start, values, bounds, settings: ArclengthSettings):
    lower, upper = bounds

    def one(u, v):
        args = start_args(system, u, v)
        paths = follow_both_ways(system, tests, u, args, lower, upper, settings)
        M = jax.vmap(jax.vmap(lambda w: system.monodromy(w, v)))(paths.u)
        return args, paths, M

    return jax.vmap(one)(u_start, values)


@partial(jax.jit, static_argnums=(0, 1, 6))
def _locate_batch(system: CurveSystem, tests, which, u_a, u_b, args: CurveArgs, settings: ArclengthSettings):
    """Zeros of the tests ``which[e]`` between ``u_a[e]`` and ``u_b[e]`` (one compilation for
    every test: the index is data), and the monodromy matrices there."""

    def residual(u, selected):
        return system.residual(u, selected[0])

    def chosen(u, tangent, jac, selected):
        return tests(u, tangent, jac, selected[0])[selected[1]][None]

    def one(a, b, g, k):
        event = locate_event(residual, chosen, 0, a, b, (g, k), settings=settings)
        return event, system.monodromy(event.u, g.values)

    return jax.vmap(one)(u_a, u_b, args, which)


def _bound_vectors(size: int, tail: tuple[str, ...], bounds: Mapping[str, tuple[float, float]], dtype):
    """``lower``, ``upper`` on ``u`` (``size`` components; the last ones are the parameters ``tail``)."""
    lower = np.full(size, -np.inf)
    upper = np.full(size, np.inf)
    for offset, name in enumerate(tail):
        lo, hi = bounds.get(name, (-np.inf, np.inf))
        lower[size - len(tail) + offset], upper[size - len(tail) + offset] = lo, hi
    return jnp.asarray(lower, dtype), jnp.asarray(upper, dtype)


def _kappa_at(multipliers) -> float:
    """``cos theta`` of the complex multiplier nearest the unit circle (NaN if none is complex)."""
    complex_ = multipliers[np.abs(multipliers.imag) > 1e-12]
    if complex_.size == 0:
        return float("nan")
    nearest = complex_[np.argmin(np.abs(np.abs(complex_) - 1.0))]
    return float(nearest.real / abs(nearest))


def two_parameter_curves(
    F,
    kind: str,
    along: tuple[str, str],
    params: Mapping[str, Any],
    x0,
    *,
    period: int = 1,
    bounds: Optional[Mapping[str, tuple[float, float]]] = None,
    settings: ArclengthSettings = ArclengthSettings(),
    max_segments: int = 32,
    coefficient=None,
    special: bool = True,
) -> list[ContinuedCurve]:
    """``kind`` curves (``LP``, ``PD`` or ``NS``) of ``period``-cycles of ``F`` in the plane
    ``along = (a, b)``, one per start, all in one vmapped call.

    **Arguments:**

    - ``F(x, p) -> x'``: the map (``x`` of shape ``(dim,)``, ``p`` a mapping of names to scalars).
    - ``params``: every parameter's value; a 1-D array gives one curve per entry (all arrays the
      same length ``n``; scalars are shared).
    - ``x0``: a point near the cycle at the start, ``(dim,)`` or ``(n, dim)``.
    - ``bounds``: ``{name: (lo, hi)}`` on ``a`` and ``b`` (and the search along ``a``).
    - ``settings``: step control for the search and the curves (``max_steps`` per direction).
    - ``coefficient``: the normal-form coefficient test of :class:`CurveTests` (default
      :func:`normal_form_test`).
    - ``special``: locate codimension-2 points (``False``: the curve alone, without the test
      functions and their normal-form derivatives: less to compile and to run).

    From each start the cycle is first continued along ``a`` to the nearest event of ``kind``
    (both ways); from there the curve is followed in ``(a, b)`` both ways until a bound, the step
    limit or a failure (its ``ends``). Codimension-2 points on it are located
    (:mod:`rfpt_jax.bifurcation.codim2`) and stored in ``special``. A start with no such event in
    reach gives a curve with no points and ends ``("not_found", "not_found")``.
    """
    names = tuple(params)
    columns = {k: np.atleast_1d(np.asarray(v, float)) for k, v in params.items()}
    n = max(c.shape[0] for c in columns.values())
    values = jnp.asarray(np.stack([np.broadcast_to(columns[k], (n,)) for k in names], axis=1))
    x0 = np.asarray(x0, float)
    dim = x0.shape[-1]
    x0 = jnp.asarray(np.broadcast_to(x0, (n, dim)))
    system = curve_system(kind, F, names, along, period, dim, max_segments)
    cycle = system.cycle
    bounds = dict(bounds or {})
    tests = CurveTests(system, normal_form_test if coefficient is None else coefficient) if special else None

    cycle_bounds = _bound_vectors(cycle.size, along[:1], bounds, values.dtype)
    event_u, found, event_M = _events_batch(system, TESTS.index(kind), x0, values, cycle_bounds, settings)
    kappa = np.zeros(n)
    if kind == "NS":
        kappa = np.array([_kappa_at(m) for m in _multipliers(event_M)])
    event_u = np.asarray(event_u)
    kappa_column = [kappa[:, None]] if kind == "NS" else []
    b = np.asarray(values[:, system.second])[:, None]
    start = jnp.asarray(np.concatenate([event_u[:, :-1], *kappa_column, event_u[:, -1:], b], axis=1))
    curve_bounds = _bound_vectors(system.size, along, bounds, values.dtype)
    args, paths, M = _curves_batch(system, tests, start, values, curve_bounds, settings)
    found = np.asarray(found) & np.isfinite(kappa)
    return _assemble(system, tests, paths, M, args, found, np.asarray(values), settings)


def _multipliers(M) -> np.ndarray:
    return sorted_multipliers(np.asarray(M, float)).astype(complex)


def _pad(array, size: int):
    array = np.asarray(array)
    if array.shape[0] == size:
        return array
    return np.concatenate([array, np.repeat(array[-1:], size - array.shape[0], axis=0)])


def _empty(system: CurveSystem, values) -> ContinuedCurve:
    dim = system.dim
    return ContinuedCurve(
        type=system.kind,
        period=system.period,
        along=system.along,
        params={k: np.zeros(0) for k in system.along},
        x=np.zeros((0, dim)),
        multipliers=np.zeros((0, dim), complex),
        stable=np.zeros(0, bool),
        ends=("not_found", "not_found"),
        fixed={k: float(v) for k, v in zip(system.cycle.names, values) if k not in system.along},
    )


def _joined(paths, mu, i):
    """Curve ``i``'s points, tests and multipliers in order (the second direction reversed, then
    the first), and its two end codes (start side, end side); NumPy inputs."""
    back, forward = paths.count[i, 1], paths.count[i, 0]

    def join(x):
        return np.concatenate([x[i, 1, 1:back][::-1], x[i, 0, :forward]])

    end = paths.end[i]
    return join(paths.u), join(paths.tests), join(mu), (END_REASONS[int(end[1])], END_REASONS[int(end[0])])


def _assemble(system: CurveSystem, tests, paths, M, args: CurveArgs, found, values, settings) -> list[ContinuedCurve]:
    """Host side: the curves as :class:`ContinuedCurve`, their codimension-2 points located in
    one vmapped call for every curve and test function."""
    paths = jax.tree_util.tree_map(np.asarray, paths)
    M = np.asarray(M)
    valid = np.all(np.isfinite(M), axis=(-2, -1))
    mu = np.zeros(M.shape[:-1], complex)
    mu[valid] = _multipliers(M[valid])  # one eigenvalue call for every point of every curve
    joined = {i: _joined(paths, mu, i) for i in range(len(found)) if found[i]}
    # candidates: (curve, step, test) where a test changes sign between steps
    candidates = []
    for i, item in joined.items():
        column = item[1]
        change = (np.sign(column[:-1]) != np.sign(column[1:])) & np.isfinite(column[:-1] * column[1:])
        candidates += [(i, int(j), int(k)) for j, k in zip(*np.nonzero(change))]
    located: dict[int, list] = {i: [] for i in range(len(found))}
    if candidates:
        size = padded_size(len(candidates))
        u_a = _pad([joined[i][0][j] for i, j, _ in candidates], size)
        u_b = _pad([joined[i][0][j + 1] for i, j, _ in candidates], size)
        which = _pad([k for _, _, k in candidates], size)
        curve_args = jax.tree_util.tree_map(
            lambda x: jnp.asarray(_pad(np.asarray(x)[[i for i, _, _ in candidates]], size)), args
        )
        event, event_M = _locate_batch(
            system, tests, jnp.asarray(which), jnp.asarray(u_a), jnp.asarray(u_b), curve_args, settings
        )
        u_event = np.asarray(event.u)
        ends = np.array([abs(joined[i][1][j, k]) + abs(joined[i][1][j + 1, k]) for i, j, k in candidates])
        # a zero, not a pole (a coefficient's linear solve is singular at some other points)
        ok = np.asarray(event.converged)[: len(candidates)] & (
            np.abs(np.asarray(event.value))[: len(candidates)] <= POLE_RATIO * ends
        )
        event_M = np.asarray(event_M)
        event_mu = _multipliers(event_M)
        for e, (i, j, k) in enumerate(candidates):
            if ok[e]:
                located[i].append((tests.names[k], j, u_event[e], event_mu[e], event_M[e]))
    curves = []
    for i in range(len(found)):
        if i not in joined:
            curves.append(_empty(system, values[i]))
            continue
        points, _, mu, ends = joined[i]
        special = _special_points(system, located[i], points, values[i], i)
        curves.append(
            ContinuedCurve(
                type=system.kind,
                period=system.period,
                along=system.along,
                params={system.along[0]: points[:, -2], system.along[1]: points[:, -1]},
                x=points[:, : system.dim],
                multipliers=mu,
                stable=np.all(np.abs(mu) < 1.0, axis=1),
                ends=ends,
                special=special,
                fixed={k: float(v) for k, v in zip(system.cycle.names, values[i]) if k not in system.along},
            )
        )
    return curves


#: a located sign change is a zero (not a pole) when its value is below this times the tests' sum at its two steps
POLE_RATIO = 1e-3

#: codimension-2 points defined by a normal-form coefficient (their ``smooth`` flag is checked)
COEFFICIENT_LABELS = ("CP", "GPD", "CH")

#: located points closer than this (in ``u``, relative to ``1 + |u|``) with the same label are one
SAME_POINT = 1e-6


def _special_points(system: CurveSystem, located, points, values, curve: int) -> tuple[SpecialPoint, ...]:
    """Confirmed, labelled and de-duplicated codimension-2 points of one curve, in curve order."""
    out: list[tuple[int, np.ndarray, SpecialPoint]] = []
    for name, j, u, mu, M in sorted(located, key=lambda item: item[1]):
        label = label_for(system.kind, name, mu)
        if label is None:
            continue
        if any(p.label == label and np.max(np.abs(w - u)) <= SAME_POINT * (1 + np.max(np.abs(u))) for _, w, p in out):
            continue
        nearest = j if np.linalg.norm(points[j] - u) <= np.linalg.norm(points[j + 1] - u) else j + 1
        params = {k: float(v) for k, v in zip(system.cycle.names, values)}
        params[system.along[0]], params[system.along[1]] = float(u[-2]), float(u[-1])
        smooth, one_sided = True, None
        if label in COEFFICIENT_LABELS:  # defined by the curve's normal form: is the map smooth enough for it?
            values_here = np.array([params[k] for k in system.cycle.names])
            cycle_u = np.concatenate([u[: system.states], u[-2:-1]])
            (described,) = describe(system.cycle, system.period, system.kind, cycle_u[None], values_here[None], M[None])
            if described is not None:
                smooth, one_sided = described.smooth, described.one_sided
        point = SpecialPoint(
            label, system.period, params, u[: system.dim].copy(), mu, None, smooth, one_sided, curve, nearest
        )
        out.append((j, u, point))
    return tuple(p for _, _, p in out)
