"""Tangent propagation helpers shared by the open-loop orbit and the closed loop.

A tangent ``v`` (an array or a pytree) is propagated with ``jax.jvp`` and renormalised every
step; the log of its growth sums to the largest Lyapunov exponent. A point whose state becomes
non-finite or leaves its bound is *frozen*: its state stops changing and the step is recorded.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


def tree_norm(t):
    """Euclidean norm over every leaf of a pytree."""
    return jnp.sqrt(sum(jnp.sum(leaf * leaf) for leaf in jax.tree_util.tree_leaves(t)))


def renormalise(v_new, norm, v, log_growth, ok, reciprocal: bool = False):
    """Renormalise the propagated tangent ``v_new`` (of norm ``norm``) where ``ok`` and the norm
    is positive and finite (else keep ``v`` and ``log_growth``); returns ``(v, log_growth,
    good)``, ``good`` the mask of the accepted steps. ``reciprocal``: multiply by ``1 / norm``
    (one division for a pytree of many components) instead of dividing each component; the
    two differ in the last bit, so each caller keeps its own."""
    good = ok & (norm > 0) & jnp.isfinite(norm)
    tiny = jnp.finfo(norm.dtype).tiny
    log_growth = jnp.where(good, log_growth + jnp.log(jnp.maximum(norm, tiny)), log_growth)
    scale = jnp.where(good, norm, 1.0)
    if reciprocal:
        inv = 1.0 / scale
        v = jax.tree_util.tree_map(lambda old, new: jnp.where(good, new * inv, old), v, v_new)
    else:
        v = jax.tree_util.tree_map(lambda old, new: jnp.where(good, new / scale, old), v, v_new)
    return v, log_growth, good


def freeze(was_frozen, bad, n, diverged_at, old, new):
    """Divergence freezing: a point frozen before or ``bad`` now keeps its ``old`` state (a pytree);
    ``diverged_at`` records ``n`` at the first bad step. Returns ``(frozen, diverged_at, state)``."""
    frozen = was_frozen | bad
    diverged_at = jnp.where(bad & ~was_frozen, n, diverged_at)
    state = jax.tree_util.tree_map(lambda a, b: jnp.where(frozen, a, b), old, new)
    return frozen, diverged_at, state
