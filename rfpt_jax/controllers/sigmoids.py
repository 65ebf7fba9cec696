"""Sigmoid functions used by the RFPT maps.

Each sigmoid is monotone, odd, with range (-1, 1) and ``sig(0) = 0`` (thesis L59). Besides
``sig(x)`` every sigmoid provides ``ratio(x) = sig(x) / x`` with its limit ``sig'(0)`` at
``x = 0``. The MIMO maps need ``sig(A s) e = A ratio(A s) h`` with ``e = h / s``; writing them
through ``ratio`` avoids the 0/0 at the fixed point ``h = 0`` and keeps forward-mode
derivatives (used for Lyapunov exponents) finite there.

Names: ``rational`` is x/(1+|x|), ``tanh``, and ``truncated`` is the truncated
linear sigmoid (5.1) with half-width ``eps`` (``sig'(0) = 1/eps``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, NamedTuple

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class Sigmoid(NamedTuple):
    """A sigmoid ``sig(x, eps)`` and its safe ratio ``sig(x, eps) / x``.

    ``eps`` is only used by ``truncated``; the other sigmoids ignore it so that every map has
    the same signature and ``eps`` can always be a grid axis.
    """

    name: str
    sig: Callable
    ratio: Callable
    slope0: Callable  # sig'(0) as a function of eps


def _rational(x, eps):
    return x / (1.0 + jnp.abs(x))


def _rational_ratio(x, eps):
    return 1.0 / (1.0 + jnp.abs(x))


def _tanh(x, eps):
    return jnp.tanh(x)


def _tanh_ratio(x, eps):
    # tanh(x)/x = 1 - x^2/3 + 2x^4/15 - ... ; use the series below 1e-4 (error < 1e-17).
    small = jnp.abs(x) < 1e-4
    safe_x = jnp.where(small, 1.0, x)
    return jnp.where(small, 1.0 - x * x / 3.0, jnp.tanh(safe_x) / safe_x)


def _truncated(x, eps):
    """Truncated linear sigmoid, thesis (5.1): -1 below -eps, x/eps inside, +1 above eps."""
    return jnp.clip(x / eps, -1.0, 1.0)


def _truncated_ratio(x, eps):
    ax = jnp.abs(x)
    inside = ax <= eps
    return jnp.where(inside, 1.0 / eps, 1.0 / jnp.where(inside, 1.0, ax))


SIGMOIDS: dict[str, Sigmoid] = {
    "rational": Sigmoid("rational", _rational, _rational_ratio, lambda eps: 1.0),
    "tanh": Sigmoid("tanh", _tanh, _tanh_ratio, lambda eps: 1.0),
    "truncated": Sigmoid("truncated", _truncated, _truncated_ratio, lambda eps: 1.0 / eps),
}


def get_sigmoid(name: str) -> Sigmoid:
    """Look up a sigmoid by name (``rational``, ``tanh``, ``truncated``)."""
    try:
        return SIGMOIDS[name]
    except KeyError:
        raise ValueError(f"unknown sigmoid {name!r}; allowed: {', '.join(SIGMOIDS)}") from None
