"""Normal-form coefficients of the fold (LP), flip (PD) and Neimark-Sacker (NS) bifurcations of a
fixed point of a map ``G`` (a ``p``-cycle: ``G = F^p``), from AD derivatives (nested
:func:`jax.jvp`; no finite differences).

Convention (Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed., ch. 4 and sec. 5.4; as in
MatContM): ``A = D G(x*)``, ``B(u, v)`` and ``C(u, v, w)`` the second and third derivatives of
``G`` at ``x*`` (multilinear, extended to complex vectors), ``<p, v> = conj(p)^T v``.

* **Fold** (``A q = q``, ``A^T p = p``, ``<p, q> = 1``): ``a = 1/2 <p, B(q, q)>``. On the centre
  manifold ``eta -> eta + beta + a eta^2``; ``a != 0`` means a nondegenerate fold (its sign
  depends on the orientation of ``q``).
* **Flip** (``A q = -q``, ``A^T p = -p``, ``<p, q> = 1``):
  ``c = 1/6 <p, C(q, q, q)> + 1/2 <p, B(q, (I - A)^{-1} B(q, q))>``. On the centre manifold
  ``eta -> -(1 + beta) eta + c eta^3``: ``c > 0`` **supercritical** (a stable 2-cycle, of
  amplitude ``sqrt(beta / c)``, beyond the flip, where the fixed point is unstable), ``c < 0``
  **subcritical** (an unstable 2-cycle on the stable side).
* **Neimark-Sacker** (``A q = e^{i theta} q``, ``A^T p = e^{-i theta} p``, ``<p, q> = 1``):
  ``d = 1/2 Re(e^{-i theta} <p, C(q, q, conj q) + 2 B(q, (I - A)^{-1} B(q, conj q))
  + B(conj q, (e^{2 i theta} I - A)^{-1} B(q, q))>)``: ``d < 0`` **supercritical** (a stable
  invariant circle beyond), ``d > 0`` subcritical.

The functions here are pure JAX, vmappable over points: the eigenvectors come in (the caller
computes them, e.g. with NumPy, from the monodromy matrix).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

Function = Callable[[Any], Any]


def second(G: Function, x, u, v):
    """``B(u, v) = d^2/ds dt G(x + s u + t v)`` at 0, for real ``u``, ``v``."""
    return jax.jvp(lambda y: jax.jvp(G, (y,), (v,))[1], (x,), (u,))[1]


def third(G: Function, x, u, v, w):
    """``C(u, v, w)``, the third derivative of ``G`` at ``x``, for real ``u``, ``v``, ``w``."""
    return jax.jvp(lambda y: second(G, y, v, w), (x,), (u,))[1]


def second_complex(G: Function, x, u, v):
    """``B(u, v)`` extended bilinearly to complex ``u``, ``v``."""
    ur, ui, vr, vi = u.real, u.imag, v.real, v.imag
    real = second(G, x, ur, vr) - second(G, x, ui, vi)
    imag = second(G, x, ur, vi) + second(G, x, ui, vr)
    return real + 1j * imag


def third_complex(G: Function, x, u, v, w):
    """``C(u, v, w)`` extended trilinearly to complex vectors (eight real evaluations)."""
    total = jnp.zeros(x.shape, jnp.result_type(x.dtype, 1j))
    for a, ca in ((u.real, 1.0), (u.imag, 1j)):
        for b, cb in ((v.real, 1.0), (v.imag, 1j)):
            for c, cc in ((w.real, 1.0), (w.imag, 1j)):
                total = total + ca * cb * cc * third(G, x, a, b, c)
    return total


def fold_coefficient(G: Function, x, q, p):
    """``a = 1/2 <p, B(q, q)>`` (real ``q``, ``p`` with ``A q = q``, ``A^T p = p``, ``p . q = 1``)."""
    return 0.5 * jnp.dot(p, second(G, x, q, q))


def flip_coefficient(G: Function, x, q, p):
    """``c = 1/6 <p, C(q,q,q)> + 1/2 <p, B(q, (I - A)^{-1} B(q,q))>`` (``c > 0``: supercritical)."""
    A = jax.jacfwd(G)(x)
    bqq = second(G, x, q, q)
    h = jnp.linalg.solve(jnp.eye(x.shape[0], dtype=x.dtype) - A, bqq)
    return jnp.dot(p, third(G, x, q, q, q)) / 6.0 + 0.5 * jnp.dot(p, second(G, x, q, h))


def neimark_sacker_coefficient(G: Function, x, q, p, theta):
    """The first Lyapunov coefficient ``d`` of the Neimark-Sacker point (``d < 0``: supercritical);
    complex ``q``, ``p`` with ``A q = e^{i theta} q``, ``A^T p = e^{-i theta} p``, ``conj(p) . q = 1``."""
    A = jax.jacfwd(G)(x).astype(q.dtype)
    identity = jnp.eye(x.shape[0], dtype=q.dtype)
    h11 = jnp.linalg.solve(identity - A, second_complex(G, x, q, q.conj()))
    h20 = jnp.linalg.solve(jnp.exp(2j * theta) * identity - A, second_complex(G, x, q, q))
    total = (
        third_complex(G, x, q, q, q.conj()) + 2.0 * second_complex(G, x, q, h11) + second_complex(G, x, q.conj(), h20)
    )
    return 0.5 * jnp.real(jnp.exp(-1j * theta) * jnp.vdot(p, total))
