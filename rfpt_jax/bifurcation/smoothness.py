"""Is a map smooth at a special point? One-sided directional derivatives by nested :func:`jax.jvp`.

The rational sigmoid ``x / (1 + |x|)`` is C^1 but not C^2 at 0, where the RFPT solution ``r*``
puts its argument; the bounded variants use ``|h|`` and ``sign(h)``. There the smooth normal
forms do not apply. The test: the ``k``-th directional derivative along the critical direction
``q``, ``D_k(y) = d^k/dt^k G(y + t q)``, is evaluated at ``x* + delta q`` and ``x* - delta q``. For a
``C^{k+1}`` map the jump ``D_k(x* + delta q) - D_k(x* - delta q)`` is ``O(delta)``; where the ``k``-th
derivative is discontinuous it tends to a nonzero limit. The jump is measured at ``delta`` and at
``delta / 10``: the map is called non-smooth at order ``k`` when the jump does not shrink (ratio
above 1/2) and is not at rounding level. The projections ``<p, D_k>`` on the left critical
vector (real part) are reported as the one-sided derivatives.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, NamedTuple

from rfpt_jax.bifurcation.normal_forms import second, third
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

Function = Callable[[Any], Any]


class OneSided(NamedTuple):
    """One-sided directional derivatives of orders 1..3 at ``x* +/- delta q``: ``plus[k-1]``,
    ``minus[k-1]`` (projected on ``p``), and ``kinked[k-1]``: the ``k``-th derivative jumps."""

    plus: Any
    minus: Any
    kinked: Any
    delta: Any


def _directional(G: Function, y, q, order: int):
    if order == 1:
        return jax.jvp(G, (y,), (q,))[1]
    if order == 2:
        return second(G, y, q, q)
    return third(G, y, q, q, q)


def one_sided(G: Function, x, q, p, relative_delta: float = 1e-4) -> OneSided:
    """The one-sided derivatives of ``G`` along the real unit direction ``q`` at ``x`` (pure,
    vmappable): see the module docstring."""
    delta = relative_delta * (1.0 + jnp.max(jnp.abs(x)))
    plus, minus, kinked = [], [], []
    for order in (1, 2, 3):
        at = [_directional(G, x + s * q, q, order) for s in (delta, -delta, 0.1 * delta, -0.1 * delta)]
        jump = jnp.linalg.norm(at[0] - at[1])
        jump_small = jnp.linalg.norm(at[2] - at[3])
        size = jnp.linalg.norm(at[0]) + jnp.linalg.norm(at[1])
        kinked.append((jump_small > 0.5 * jump) & (jump > 1e-9 * (1.0 + size)))
        plus.append(jnp.dot(p, at[0]))
        minus.append(jnp.dot(p, at[1]))
    return OneSided(jnp.stack(plus), jnp.stack(minus), jnp.stack(kinked), delta)
