"""Fixed points and ``p``-cycles of a map ``x' = F(x, p)`` as the zero set of a defining system
for :func:`rfpt_jax.bifurcation.arclength.continue_curve`, with their multipliers and test
functions.

A ``p``-cycle is solved by multiple shooting: ``m`` segments of ``L = p / m`` steps (``m`` the
largest divisor of ``p`` not above ``max_segments``), unknowns ``u = (x_0, ..., x_{m-1}, a)`` with
``a`` the continued parameter, residuals ``F^L(x_i, a) - x_{i+1 mod m}``. For ``p <= max_segments``
every point of the cycle is an unknown; single shooting (``max_segments = 1``) would make the
Newton basin shrink with ``p`` as ``F^p`` grows steeper. Multipliers are the eigenvalues of the
monodromy matrix ``M = J_{m-1} ... J_0``, ``J_i = D_x F^L(x_i)`` (by :func:`jax.jacfwd`).

Test functions, in the order of :data:`TESTS` (an event lies where one changes sign):
``LP``: the parameter component of the tangent (a fold of the branch); ``BP``: the determinant of
the augmented Jacobian ``[dH/du; tangent^T]`` (a branch point); ``PD``: ``det(M + I)``; ``NS``:
``det(M (.) M - I)`` with ``(.)`` the bialternate product, whose eigenvalues are the products
``mu_i mu_j`` (``i < j``): it vanishes on a complex pair on the unit circle and at neutral
saddles (``mu_i mu_j = 1``, real), which the caller tells apart from the multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, NamedTuple

import numpy as np

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

Map = Callable[[Any, Any], Any]

TESTS = ("LP", "BP", "PD", "NS")


def segment_count(period: int, max_segments: int) -> int:
    """The largest divisor of ``period`` not above ``max_segments`` (at least 1)."""
    return max(d for d in range(1, min(period, max(max_segments, 1)) + 1) if period % d == 0)


def iterate(F: Map, x, p, steps):
    """``F^steps(x, p)`` (``steps`` may be traced; forward-mode differentiable)."""
    return jax.lax.fori_loop(0, steps, lambda _, y: F(y, p), x)


def bialternate_indices(dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)``, ``i > j``, of the bialternate product of ``dim x dim`` matrices."""
    pairs = [(i, j) for i in range(1, dim) for j in range(i)]
    return np.array([p[0] for p in pairs], int), np.array([p[1] for p in pairs], int)


def bialternate_square(A):
    """``A (.) A`` (Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, 4.4):
    entry ``((i, j), (k, l)) = a_ik a_jl - a_il a_jk``; its eigenvalues are ``mu_i mu_j``, ``i < j``."""
    rows, cols = bialternate_indices(A.shape[0])
    a_ik = A[rows[:, None], rows[None, :]]
    a_jl = A[cols[:, None], cols[None, :]]
    a_il = A[rows[:, None], cols[None, :]]
    a_jk = A[cols[:, None], rows[None, :]]
    return a_ik * a_jl - a_il * a_jk


class CycleArgs(NamedTuple):
    """The traced data of a cycle system: every parameter's value in the order of
    ``CycleSystem.names`` (the continued one is overwritten by ``u[-1]``) and the map steps per
    segment (``period / segments``), traced so that one compilation serves every period with the
    same number of segments."""

    values: Any
    steps: Any


@dataclass(frozen=True)
class CycleSystem:
    """The cycles of ``F`` with ``segments`` shooting segments along the parameter
    ``names[along]`` (static: hashable, one compilation per system); the period comes with the
    data (:class:`CycleArgs`)."""

    F: Map
    names: tuple[str, ...]
    along: int
    dim: int
    segments: int

    @property
    def size(self) -> int:
        """Unknowns ``N + 1`` of the defining system."""
        return self.segments * self.dim + 1

    def args(self, values, period: int) -> CycleArgs:
        """The :class:`CycleArgs` of ``period``-cycles (``values`` may carry a batch axis)."""
        values = jnp.asarray(values)
        steps = jnp.full(values.shape[:-1], period // self.segments, jnp.int32)
        return CycleArgs(values, steps)

    def params(self, values, a) -> dict:
        """The parameter mapping handed to ``F`` (the continued one set to ``a``)."""
        values = values.at[self.along].set(a)
        return {name: values[i] for i, name in enumerate(self.names)}

    def unpack(self, u):
        """Segment starts ``(m, dim)`` and parameter of ``u``."""
        return u[:-1].reshape(self.segments, self.dim), u[-1]

    def residual(self, u, args: CycleArgs):
        """``F^L(x_i) - x_{i+1 mod m}``, flattened (the defining system ``H``)."""
        starts, a = self.unpack(u)
        p = self.params(args.values, a)
        ends = jax.vmap(lambda x: iterate(self.F, x, p, args.steps))(starts)
        return (ends - jnp.roll(starts, -1, axis=0)).ravel()

    def monodromy(self, u, args: CycleArgs):
        """``D_x F^period`` at the cycle through ``x_0``: the product of the segments' Jacobians."""
        starts, a = self.unpack(u)
        p = self.params(args.values, a)
        blocks = jax.vmap(jax.jacfwd(lambda x: iterate(self.F, x, p, args.steps)))(starts)
        identity = jnp.eye(self.dim, dtype=u.dtype)
        return jax.lax.fori_loop(0, self.segments, lambda i, acc: blocks[i] @ acc, identity)

    def tests(self, u, tangent, jac, args: CycleArgs):
        """Test functions ``(LP, BP, PD, NS)`` (see the module docstring)."""
        M = self.monodromy(u, args)
        identity = jnp.eye(self.dim, dtype=u.dtype)
        augmented = jnp.vstack([jac, tangent[None, :]])
        if self.dim >= 2:
            square = bialternate_square(M)
            ns = jnp.linalg.det(square - jnp.eye(square.shape[0], dtype=u.dtype))
        else:
            ns = jnp.ones((), u.dtype)
        return jnp.stack([tangent[-1], jnp.linalg.det(augmented), jnp.linalg.det(M + identity), ns])

    def cycle_map(self, u, args: CycleArgs):
        """``x -> F^period(x)`` at the parameters of ``u``."""
        _, a = self.unpack(u)
        p = self.params(args.values, a)
        return lambda x: iterate(self.F, x, p, args.steps * self.segments)

    def start(self, x0, args: CycleArgs, a, direction=None):
        """``u`` from the orbit of ``x0`` at ``a`` (its segment starts), and with ``direction``
        the tangent vector carried along that orbit by the derivative (zero parameter part)."""
        p = self.params(args.values, a)
        v0 = jnp.zeros_like(x0) if direction is None else direction

        def advance(_, carry):
            y, v = carry
            return jax.jvp(lambda z: self.F(z, p), (y,), (v,))

        def segment(carry, _):
            return jax.lax.fori_loop(0, args.steps, advance, carry), carry

        _, (starts, vectors) = jax.lax.scan(segment, (x0, v0), None, length=self.segments)
        u = jnp.concatenate([starts.ravel(), jnp.atleast_1d(a)])
        t = jnp.concatenate([vectors.ravel(), jnp.zeros(1, x0.dtype)])
        return u, t


def cycle_system(F: Map, names: tuple[str, ...], along: str, period: int, dim: int, max_segments: int) -> CycleSystem:
    """The :class:`CycleSystem` for ``period``-cycles of ``F`` along ``along``."""
    return CycleSystem(F, tuple(names), names.index(along), dim, segment_count(period, max_segments))
