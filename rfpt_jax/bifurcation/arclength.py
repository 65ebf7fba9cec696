"""Pseudo-arclength continuation of ``H(u) = 0``, ``H: R^{N+1} -> R^N`` (Allgower and Georg,
*Introduction to Numerical Continuation Methods*, ch. 2-3; Kuznetsov, *Elements of Applied
Bifurcation Theory*, sec. 10.2).

The engine of every curve: fixed points and cycles in one parameter, LP/PD/NS curves in two.
It knows nothing about maps: a caller hands it a defining system ``H(u, args)`` and optional
test functions, and gets back the points of the curve with the tests evaluated at each.

Contract (binding for callers):

* ``H(u, args) -> (N,)`` for ``u`` of shape ``(N+1,)``; ``args`` is any PyTree of data the system
  needs (the fixed parameters), traced, so ``vmap`` over it and over ``u_start`` is free. Derivatives
  by :func:`jax.jacfwd`; ``H`` must be traceable by forward-mode AD.
* ``tests(u, tangent, jac, args) -> (K,)``: test functions at a point of the curve (``jac`` is
  ``dH/du``, shape ``(N, N+1)``, ``tangent`` the unit tangent); an event lies between two steps
  where a component changes sign (:func:`locate_event` finds it). ``None``: no tests (``K = 0``).
* Everything is pure and fixed-size (``lax.while_loop`` with done flags): call it inside your own
  ``jax.jit`` (``H``, ``tests`` and ``settings`` are static), and ``vmap`` over ``u_start``, ``t0``,
  bounds and ``args``.
* A curve that cannot go on ends with its reason (an index into
  :data:`rfpt_jax.bifurcation.types.END_REASONS`), never with an exception; a NaN from ``H`` shrinks
  the step and, at ``ds_min``, ends the curve with ``nonfinite``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, NamedTuple, Optional

from rfpt_jax.bifurcation.types import END_REASONS
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

END_CODE = {name: i for i, name in enumerate(END_REASONS)}
RUNNING = -1

System = Callable[[Any, Any], Any]
Tests = Callable[[Any, Any, Any, Any], Any]


class ArclengthSettings(NamedTuple):
    """Step-size control and corrector of :func:`continue_curve` (hashable: a static argument).

    ``ds0``, ``ds_min``, ``ds_max``: first, smallest and largest step (Euclidean length in ``u``);
    after a step whose Newton corrector converged in at most ``fast_iterations`` iterations the
    step grows by ``grow`` (up to ``ds_max``); a failed step is retried ``shrink`` times shorter,
    and below ``ds_min`` the curve ends. A step is also rejected when the tangent turns by more
    than ``acos(min_cos)`` (guards against jumping to another branch). ``newton_tol``: the
    corrector has converged when its last correction is at most ``newton_tol * (1 + |u|_inf)``
    (the error after that correction is of the order of its square). ``max_steps``: steps after
    the start (the output holds ``max_steps + 1`` points). ``direction``: +1 or -1, the sense of the
    first tangent (see :func:`continue_curve`).
    """

    ds0: float = 1e-2
    ds_min: float = 1e-9
    ds_max: float = 1e-1
    grow: float = 1.5
    shrink: float = 0.5
    fast_iterations: int = 3
    newton_tol: float = 1e-10
    newton_max_iterations: int = 10
    min_cos: float = 0.8
    max_steps: int = 200
    direction: int = 1


class ArclengthPath(NamedTuple):
    """Output of :func:`continue_curve` (JAX arrays; a leading batch axis under ``vmap``).

    ``u``: the points, shape ``(max_steps + 1, N + 1)``, the first ``count`` valid and the rest NaN;
    ``tangent``: unit tangents there (same shape, oriented along the direction of travel);
    ``tests``: the test functions there, ``(max_steps + 1, K)``; ``count``: valid points (0 when the
    start could not be corrected onto the curve); ``end``: why the curve stopped (index into
    ``END_REASONS``). When it ends at ``bounds`` the last point is the first one found beyond a
    bound (within one step of it), so that events up to the bound are seen.
    """

    u: Any
    tangent: Any
    tests: Any
    count: Any
    end: Any


class _Corrected(NamedTuple):
    u: Any
    tangent: Any
    jac: Any
    converged: Any
    iterations: Any


def _no_tests(u, tangent, jac, args):
    return jnp.zeros((0,), u.dtype)


def _oriented_null_vector(jac, reference):
    """The unit null vector of ``jac`` (``(N, N+1)``, full rank) with ``<t, reference> > 0``:
    the solution of ``[jac; reference^T] t = e_{N+1}``, normalised."""
    n = jac.shape[0]
    augmented = jnp.vstack([jac, reference[None, :]])
    rhs = jnp.zeros(n + 1, jac.dtype).at[n].set(1.0)
    t = jnp.linalg.solve(augmented, rhs)
    return t / jnp.linalg.norm(t)


def correct(H: System, u, plane_normal, args, settings: ArclengthSettings) -> _Corrected:
    """Moore-Penrose Newton for ``H(u) = 0`` from ``u``: each correction is the least-norm one
    (orthogonal to the current approximate tangent, which is updated alongside; ``plane_normal``
    is the first). Returns the corrected point, its unit tangent (oriented along ``plane_normal``), ``dH/du``
    there, whether it converged and the number of iterations.
    """
    jac_fn = jax.jacfwd(H)
    scale = 1.0 + jnp.max(jnp.abs(u))

    def body(state):
        u, v, _, k, _ = state
        residual = H(u, args)
        jac = jac_fn(u, args)
        augmented = jnp.vstack([jac, v[None, :]])
        du = jnp.linalg.solve(augmented, jnp.concatenate([residual, jnp.zeros(1, u.dtype)]))
        dv = jnp.linalg.solve(augmented, jnp.concatenate([jac @ v, jnp.zeros(1, u.dtype)]))
        v_new = v - dv
        v_new = v_new / jnp.linalg.norm(v_new)
        u_new = u - du
        step = jnp.max(jnp.abs(du))
        finite = jnp.all(jnp.isfinite(u_new)) & jnp.all(jnp.isfinite(v_new))
        done = (step <= settings.newton_tol * scale) | ~finite
        return u_new, v_new, finite & done, k + 1, done

    def cond(state):
        return (state[3] < settings.newton_max_iterations) & ~state[4]

    v0 = plane_normal / jnp.linalg.norm(plane_normal)
    start = (u, v0, jnp.asarray(False), jnp.asarray(0), jnp.asarray(False))
    u_c, _, converged, k, _ = jax.lax.while_loop(cond, body, start)
    jac = jac_fn(u_c, args)
    tangent = _oriented_null_vector(jac, v0)
    residual_ok = jnp.all(jnp.isfinite(H(u_c, args)))
    ok = converged & residual_ok & jnp.all(jnp.isfinite(tangent))
    return _Corrected(u_c, tangent, jac, ok, k)


def first_tangent(H: System, u_start, args, t0=None, direction: int = 1):
    """The unit tangent at ``u_start``: along ``t0`` when given (projected on the null space), else the
    null vector of ``dH/du`` (by SVD) oriented so that its last component (by convention the
    continuation parameter) has the sign of ``direction``."""
    jac = jax.jacfwd(H)(u_start, args)
    if t0 is None:
        _, _, vh = jnp.linalg.svd(jac, full_matrices=True)
        t = vh[-1]
        t = jnp.where(t[-1] * direction < 0, -t, t)
        return t
    return _oriented_null_vector(jac, direction * t0)


class _Carry(NamedTuple):
    u: Any
    tangent: Any
    ds: Any
    count: Any
    end: Any
    points: Any
    tangents: Any
    tests: Any


def continue_curve(
    H: System,
    u_start,
    args=None,
    *,
    settings: ArclengthSettings = ArclengthSettings(),
    lower=None,
    upper=None,
    t0=None,
    tests: Optional[Tests] = None,
) -> ArclengthPath:
    """Follow the curve ``H(u, args) = 0`` from near ``u_start`` by pseudo-arclength continuation.

    **Arguments:**

    - ``H``: the defining system, ``(N+1,) -> (N,)`` (see the module docstring).
    - ``u_start``: a point near the curve (corrected onto it first, on the hyperplane orthogonal to the
      first tangent).
    - ``args``: data passed to ``H`` and ``tests`` (traced).
    - ``settings``: :class:`ArclengthSettings` (static).
    - ``lower``, ``upper``: bounds on the components of ``u``, shape ``(N+1,)`` (``-inf``/``inf`` for
      none); the curve ends (``bounds``) at the first point beyond one of them.
    - ``t0``: the direction to start in (projected on the tangent line); default the null vector of
      ``dH/du`` with its last component of the sign of ``settings.direction``. With ``t0`` given,
      ``settings.direction = -1`` starts against it.
    - ``tests``: test functions ``(u, tangent, jac, args) -> (K,)`` stored at every point.

    **Returns:** an :class:`ArclengthPath`. Predictor: Euler along the tangent; corrector:
    Moore-Penrose Newton; the tangent at each accepted point is the null vector of ``dH/du``
    oriented along the previous one.
    """
    test_fn = _no_tests if tests is None else tests
    u_start = jnp.asarray(u_start)
    dtype = u_start.dtype
    size = u_start.shape[0]
    lower = jnp.full(size, -jnp.inf, dtype) if lower is None else jnp.asarray(lower, dtype)
    upper = jnp.full(size, jnp.inf, dtype) if upper is None else jnp.asarray(upper, dtype)
    rows = settings.max_steps + 1

    guess_tangent = first_tangent(H, u_start, args, None if t0 is None else jnp.asarray(t0, dtype), settings.direction)
    start = correct(H, u_start, guess_tangent, args, settings)
    start_tests = test_fn(start.u, start.tangent, start.jac, args)
    n_tests = start_tests.shape[0]
    nan_points = jnp.full((rows, size), jnp.nan, dtype)
    carry = _Carry(
        u=start.u,
        tangent=start.tangent,
        ds=jnp.asarray(settings.ds0, dtype),
        count=jnp.where(start.converged, 1, 0),
        end=jnp.where(start.converged, RUNNING, END_CODE["newton_failed"]),
        points=nan_points.at[0].set(jnp.where(start.converged, start.u, jnp.nan)),
        tangents=nan_points.at[0].set(jnp.where(start.converged, start.tangent, jnp.nan)),
        tests=jnp.full((rows, n_tests), jnp.nan, dtype).at[0].set(start_tests),
    )
    start_point = start.u

    def step(c: _Carry) -> _Carry:
        predicted = c.u + c.ds * c.tangent
        new = correct(H, predicted, c.tangent, args, settings)
        turn = jnp.dot(new.tangent, c.tangent)
        travelled = jnp.linalg.norm(new.u - c.u)
        accepted = new.converged & (turn >= settings.min_cos) & (travelled <= 2.0 * c.ds)
        finite = jnp.all(jnp.isfinite(new.u))

        values = test_fn(new.u, new.tangent, new.jac, args)
        row = c.count
        outside = jnp.any(new.u < lower) | jnp.any(new.u > upper)
        closed = (row >= 3) & (jnp.linalg.norm(new.u - start_point) < c.ds) & (jnp.dot(new.tangent, c.tangent) > 0)
        full = row + 1 >= rows
        end_accepted = jnp.where(
            outside,
            END_CODE["bounds"],
            jnp.where(closed, END_CODE["closed"], jnp.where(full, END_CODE["max_steps"], RUNNING)),
        )
        grown = jnp.where(new.iterations <= settings.fast_iterations, c.ds * settings.grow, c.ds)
        shrunk = c.ds * settings.shrink
        rejected_reason = jnp.where(
            ~finite,
            END_CODE["nonfinite"],
            jnp.where(new.converged, END_CODE["step_too_small"], END_CODE["newton_failed"]),
        )
        end_rejected = jnp.where(shrunk < settings.ds_min, rejected_reason, RUNNING)
        return _Carry(
            u=jnp.where(accepted, new.u, c.u),
            tangent=jnp.where(accepted, new.tangent, c.tangent),
            ds=jnp.where(accepted, jnp.minimum(grown, settings.ds_max), shrunk),
            count=jnp.where(accepted, row + 1, row),
            end=jnp.where(accepted, end_accepted, end_rejected),
            points=jnp.where(accepted, c.points.at[row].set(new.u), c.points),
            tangents=jnp.where(accepted, c.tangents.at[row].set(new.tangent), c.tangents),
            tests=jnp.where(accepted, c.tests.at[row].set(values), c.tests),
        )

    final = jax.lax.while_loop(lambda c: c.end == RUNNING, step, carry)
    return ArclengthPath(final.points, final.tangents, final.tests, final.count, final.end)


class LocatedEvent(NamedTuple):
    """A zero of one test function between two points of a curve: the point ``u`` on the curve,
    its tangent and ``dH/du``, the test value there and whether location converged."""

    u: Any
    tangent: Any
    jac: Any
    value: Any
    converged: Any


def locate_event(
    H: System,
    tests: Tests,
    index,
    u_a,
    u_b,
    args=None,
    *,
    settings: ArclengthSettings = ArclengthSettings(),
    tol: float = 1e-13,
    max_iterations: int = 80,
) -> LocatedEvent:
    """The zero of ``tests(...)[index]`` (``index`` may be traced) on the curve between its points ``u_a`` and ``u_b`` (where it
    changes sign), by the Illinois variant of regula falsi on the chord parameter ``s`` in
    ``[0, 1]``; each trial point ``u_a + s (u_b - u_a)`` is corrected onto the curve on the
    hyperplane orthogonal to the chord. Stops when the bracket is shorter than ``tol`` (relative
    to ``1 + |u|_inf``) or the test is exactly zero. Pure and fixed-size (vmappable)."""
    chord = u_b - u_a
    chord_len = jnp.linalg.norm(chord)
    normal = chord / chord_len

    def on_curve(s):
        guess = u_a + s * chord
        point = correct_on_plane(H, guess, normal, args, settings)
        value = tests(point.u, point.tangent, point.jac, args)[index]
        return point, value

    point_a, g_a = on_curve(jnp.asarray(0.0, chord.dtype))
    point_b, g_b = on_curve(jnp.asarray(1.0, chord.dtype))
    scale = 1.0 + jnp.max(jnp.abs(u_a))

    class State(NamedTuple):
        s_a: Any
        g_a: Any
        s_b: Any
        g_b: Any
        side: Any
        point: Any
        value: Any
        k: Any

    def cond(st):
        wide = (st.s_b - st.s_a) * chord_len > tol * scale
        return (st.k < max_iterations) & wide & (st.value != 0)

    def body(st):
        s = (st.s_a * st.g_b - st.s_b * st.g_a) / (st.g_b - st.g_a)
        s = jnp.where(jnp.isfinite(s) & (s > st.s_a) & (s < st.s_b), s, 0.5 * (st.s_a + st.s_b))
        point, g = on_curve(s)
        left = jnp.sign(g) == jnp.sign(st.g_a)  # the zero lies in [s, s_b]
        # Illinois: halve the function value kept at the end that stays twice in a row
        g_b_kept = jnp.where(left & (st.side == 1), 0.5 * st.g_b, st.g_b)
        g_a_kept = jnp.where(~left & (st.side == -1), 0.5 * st.g_a, st.g_a)
        return State(
            s_a=jnp.where(left, s, st.s_a),
            g_a=jnp.where(left, g, g_a_kept),
            s_b=jnp.where(left, st.s_b, s),
            g_b=jnp.where(left, g_b_kept, g),
            side=jnp.where(left, 1, -1),
            point=point,
            value=g,
            k=st.k + 1,
        )

    first = State(jnp.asarray(0.0, chord.dtype), g_a, jnp.asarray(1.0, chord.dtype), g_b, 0, point_a, g_a, 0)
    final = jax.lax.while_loop(cond, body, first)
    bracketed = jnp.sign(g_a) != jnp.sign(g_b)
    ok = bracketed & final.point.converged & jnp.isfinite(final.value)
    del point_b
    return LocatedEvent(final.point.u, final.point.tangent, final.point.jac, final.value, ok)


def correct_on_plane(H: System, u, normal, args, settings: ArclengthSettings) -> _Corrected:
    """Newton's method for ``H(u) = 0`` restricted to the fixed hyperplane through ``u``
    orthogonal to ``normal`` (the point of the curve where the plane cuts it)."""
    jac_fn = jax.jacfwd(H)
    scale = 1.0 + jnp.max(jnp.abs(u))

    def body(state):
        x, _, k, _ = state
        residual = H(x, args)
        jac = jac_fn(x, args)
        augmented = jnp.vstack([jac, normal[None, :]])
        dx = jnp.linalg.solve(augmented, jnp.concatenate([residual, jnp.zeros(1, x.dtype)]))
        x_new = x - dx
        finite = jnp.all(jnp.isfinite(x_new))
        done = (jnp.max(jnp.abs(dx)) <= settings.newton_tol * scale) | ~finite
        return x_new, finite & done, k + 1, done

    def cond(state):
        return (state[2] < settings.newton_max_iterations) & ~state[3]

    x, converged, k, _ = jax.lax.while_loop(cond, body, (u, jnp.asarray(False), jnp.asarray(0), jnp.asarray(False)))
    jac = jac_fn(x, args)
    tangent = _oriented_null_vector(jac, normal)
    return _Corrected(x, tangent, jac, converged & jnp.all(jnp.isfinite(tangent)), k)


def locate_branch_point(H: System, u, args=None, *, settings: ArclengthSettings = ArclengthSettings()) -> LocatedEvent:
    """A branch point of ``H(u) = 0`` near ``u`` (where ``dH/du`` loses rank and two branches
    cross), by Newton's method on the bordered system ``H(u) + beta phi = 0``,
    ``dH/du(u)^T phi = 0``, ``phi . phi = 1`` in ``(u, beta, phi)`` (Allgower and Georg, 8.1;
    ``beta`` -> 0 at a branch point). Regula falsi on a test function cannot pin a branch point
    down: near it the corrector jumps between the crossing branches. ``phi`` starts as the left
    singular vector of ``dH/du`` with the smallest singular value. ``value``: the final ``beta``."""
    jac_fn = jax.jacfwd(H)
    size = u.shape[0]
    left, _, _ = jnp.linalg.svd(jac_fn(u, args))
    phi0 = left[:, -1]

    def bordered(z):
        x, beta, phi = z[:size], z[size], z[size + 1 :]
        return jnp.concatenate([H(x, args) + beta * phi, jac_fn(x, args).T @ phi, jnp.atleast_1d(phi @ phi - 1.0)])

    def body(state):
        z, _, k, _ = state
        dz = jnp.linalg.lstsq(jax.jacfwd(bordered)(z), bordered(z))[0]
        z_new = z - dz
        finite = jnp.all(jnp.isfinite(z_new))
        done = (jnp.max(jnp.abs(dz)) <= settings.newton_tol * (1.0 + jnp.max(jnp.abs(z)))) | ~finite
        return z_new, finite & done, k + 1, done

    def cond(state):
        return (state[2] < 2 * settings.newton_max_iterations) & ~state[3]

    z0 = jnp.concatenate([u, jnp.zeros(1, u.dtype), phi0])
    z, converged, _, _ = jax.lax.while_loop(cond, body, (z0, jnp.asarray(False), jnp.asarray(0), jnp.asarray(False)))
    x = z[:size]
    jac = jac_fn(x, args)
    _, _, vh = jnp.linalg.svd(jac, full_matrices=True)
    return LocatedEvent(x, vh[-1], jac, z[size], converged & (jnp.abs(z[size]) < 1e-8))
