"""One control cycle of the exact plant: ``substeps`` explicit Euler or classical RK4 steps."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
else:
    jax = lazy_module("jax")


def _identity(x):
    return x


def euler(f, x, h, n, project=_identity, f_start=None):
    """``n`` explicit Euler steps of size ``h`` (``x_{k+1} = x_k + h x'_k``, each followed by
    ``project``, e.g. a plant's non-negativity); returns the end state and ``f(x)`` at the start
    (evaluated by ``f_start`` if given: the same function with terms cached from the state)."""
    k0 = (f_start or f)(x)
    x = project(x + h * k0)
    if n > 4:  # many substeps (chemical plants: 10-80 per cycle): a loop, not an unrolled graph
        return jax.lax.fori_loop(0, n - 1, lambda i, y: project(y + h * f(y)), x), k0
    for _ in range(n - 1):
        x = project(x + h * f(x))
    return x, k0


def rk4(f, x, h, n, project=_identity, f_start=None):
    """``n`` classical Runge-Kutta steps of size ``h`` (each followed by ``project``); returns the
    end state and ``f(x)`` at the start (by ``f_start`` if given, as for :func:`euler`)."""
    k0 = None
    for i in range(n):
        k1 = (f_start or f)(x) if i == 0 else f(x)
        k0 = k1 if i == 0 else k0
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = project(x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    return x, k0


INTEGRATORS = {"euler": euler, "rk4": rk4}
