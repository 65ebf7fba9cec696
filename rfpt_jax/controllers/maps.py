"""The RFPT maps ``r_{n+1} = G(r_n, f_n, r_des_{n+1})``.

Every map takes the previous (deformed) input ``r`` (shape ``(d,)``), the observed response
``f = f(r)`` and the new desired response ``r_des`` (same shape), the parameters
:class:`RFPTParams` and a :class:`~rfpt_jax.controllers.sigmoids.Sigmoid`, and returns the next input. The
response error is ``h = f - r_des`` (index convention of (3.25): the response to the previous
input is compared with the new desired value). The solution ``r*`` (``f(r*) = r_des``) is a
fixed point of every map.

Variants:

* ``siso`` (2.1): ``(r + K_c)(1 + B_c sig(A_c h)) - K_c``, componentwise for vector ``r``.
* ``mimo`` (2.3): ``(1 + Bt) r + Bt K_c e``, ``Bt = B_c sig(A_c |h|)``, ``e = h/|h|``.
* ``bounded`` (3.5)/(3.25) taken literally:
  ``(1 + Bt) r + K_s sig(Bt K_c / K_s) e``; in 1-D ``e = sign(h)``.
* ``bounded_signed``, the signed SISO reading, componentwise:
  ``r (1 + B_c sig(A_c h)) + K_s sig(K_c B_c sig(A_c h) / K_s)``.
* ``additive`` (3.39) in its vector form (3.45) with the full ``H(x) = x(1 + B sig x) + K B sig x``:
  ``r + H(A_c |h|) e``. Choice: in 1-D this is ``r + sign(h) H(A|h|)``, which differs from the
  scalar (3.39) ``r + H(A h)`` only in the small even term ``x B sig(x)``; we use the norm form
  throughout so the same code serves scalar and vector ``r``.
* ``additive_simple`` (3.43)/(3.45): ``r + A_c h + K_c B_c sig(A_c |h|) e``.

The direction ``e = h/|h|`` is never formed: ``sig(A s) e = A ratio(A s) h`` with
``ratio(x) = sig(x)/x`` (safe at 0), so every map is NaN-free and differentiable at ``h = 0``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, NamedTuple

from rfpt_jax.controllers.sigmoids import Sigmoid
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


class RFPTParams(NamedTuple):
    """Adaptive parameters of the RFPT maps (scalars or arrays broadcastable with ``r``).

    ``K_c``: large gain, ``|K_c| >> |r|``; ``B_c``: +1 or -1 chosen from the sign of df/dr;
    ``A_c > 0``: small; ``K_s > 0``: limit of the bounded maps; ``eps > 0``: half-width of the
    truncated sigmoid (ignored by the others).
    """

    K_c: jnp.ndarray
    B_c: jnp.ndarray
    A_c: jnp.ndarray
    K_s: jnp.ndarray
    eps: jnp.ndarray


def safe_norm(h):
    """Euclidean norm of the last axis whose forward derivative is 0 (not NaN) at ``h = 0``."""
    s2 = jnp.sum(h * h, axis=-1, keepdims=True)
    positive = s2 > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, s2, 1.0)), 0.0)


def siso(r, f, r_des, p: RFPTParams, sig: Sigmoid):
    """(2.1): ``G = (r + K_c)(1 + B_c sig(A_c h)) - K_c``, applied componentwise."""
    h = f - r_des
    return (r + p.K_c) * (1.0 + p.B_c * sig.sig(p.A_c * h, p.eps)) - p.K_c


def mimo(r, f, r_des, p: RFPTParams, sig: Sigmoid):
    """(2.3): ``G = (1 + Bt) r + Bt K_c e`` with ``Bt = B_c sig(A_c |h|)``, ``e = h/|h|``."""
    h = f - r_des
    s = safe_norm(h)
    scale = p.A_c * sig.ratio(p.A_c * s, p.eps)  # sig(A s)/s
    b_tilde = p.B_c * scale * s
    return (1.0 + b_tilde) * r + p.B_c * p.K_c * scale * h


def bounded(r, f, r_des, p: RFPTParams, sig: Sigmoid):
    """(3.5)/(3.25) literally: ``G = (1 + Bt) r + K_s sig(Bt K_c / K_s) e``."""
    h = f - r_des
    s = safe_norm(h)
    scale = p.A_c * sig.ratio(p.A_c * s, p.eps)  # sig(A s)/s
    b_tilde = p.B_c * scale * s
    inner = b_tilde * p.K_c / p.K_s
    # K_s sig(y) e = K_s y ratio(y) h / s = B_c K_c ratio(y) scale h
    return (1.0 + b_tilde) * r + p.B_c * p.K_c * sig.ratio(inner, p.eps) * scale * h


def bounded_signed(r, f, r_des, p: RFPTParams, sig: Sigmoid):
    """Signed SISO reading of (3.5), componentwise:
    ``G = r (1 + B_c sig(A_c h)) + K_s sig(K_c B_c sig(A_c h) / K_s)``."""
    h = f - r_des
    b_tilde = p.B_c * sig.sig(p.A_c * h, p.eps)
    return r * (1.0 + b_tilde) + p.K_s * sig.sig(p.K_c * b_tilde / p.K_s, p.eps)


def additive(r, f, r_des, p: RFPTParams, sig: Sigmoid):
    """(3.39)/(3.45) with the full ``H(x) = x (1 + B sig x) + K B sig x``: ``G = r + H(A|h|) e``."""
    h = f - r_des
    s = safe_norm(h)
    scale = p.A_c * sig.ratio(p.A_c * s, p.eps)  # sig(A s)/s
    return r + p.A_c * h * (1.0 + p.B_c * scale * s) + p.K_c * p.B_c * scale * h


def additive_simple(r, f, r_des, p: RFPTParams, sig: Sigmoid):
    """(3.43)/(3.45): ``G = r + A_c h + K_c B_c sig(A_c |h|) e``."""
    h = f - r_des
    s = safe_norm(h)
    scale = p.A_c * sig.ratio(p.A_c * s, p.eps)
    return r + p.A_c * h + p.K_c * p.B_c * scale * h


MAPS: dict[str, Callable] = {
    "siso": siso,
    "mimo": mimo,
    "bounded": bounded,
    "bounded_signed": bounded_signed,
    "additive": additive,
    "additive_simple": additive_simple,
}

#: Variants that need ``K_s``.
NEEDS_K_S = frozenset({"bounded", "bounded_signed"})


def get_map(name: str) -> Callable:
    """Look up an RFPT map by variant name."""
    try:
        return MAPS[name]
    except KeyError:
        raise ValueError(f"unknown variant {name!r}; allowed: {', '.join(MAPS)}") from None
