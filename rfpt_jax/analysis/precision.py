"""When float32 sweeps can be trusted (``run.dtype: float32``).

Measured rule (affine plant, every variant, converging points with ``|G'(r*)| <= 0.9``; the
experiment is ``tests/test_precision.py``): only the ``siso`` map (2.1),
``G = (r + K_c)(1 + B_c s(A_c h)) - K_c``, loses accuracy in float32, because ``r + K_c`` and
``- K_c`` cancel: each step leaves a rounding error of about ``eps |K_c|`` (float32
``eps = 1.19e-7``), and a contraction with slope ``G'`` accumulates it to a stationary jitter of
``eps |K_c| / (1 - |G'|)``, which must stay below the convergence tolerance
``tol (1 + |r|)`` (float32 default ``tol = 1e-4``) for float32 to classify like float64. We
observed the first disagreements (float32 ``periodic`` or ``spurious`` where float64 is
``monotone``/``precursor``) at ``|K_c| ~ 9e2`` for ``G' = -0.9``, ``1.7e4`` for ``G' = 0.9``,
``9.5e4`` for ``G' = -0.5`` and ``1e8`` for ``G' = 0.5`` (``r* = 4``, ``r_nom = 5``). The
``mimo``, ``bounded``, ``bounded_signed``, ``additive`` and ``additive_simple`` maps have no such
cancellation and agreed for ``|K_c|`` up to ``1e7`` and ``K_s`` up to ``1e7``.

Near the deadbeat slope (``|G'| < 0.1``) float32 may call a ``precursor`` point ``monotone``: the
approach is so fast that its differences drop below the alternation floor
``sqrt(eps) (1 + |r|)`` (see :mod:`rfpt_jax.analysis.classify`) within a few steps. The agreement tests on
the shipped thesis configs therefore use converging points with ``0.1 < |G'(r*)| < 0.95``.

Hence the warning threshold, with a margin of 10 for slopes up to ``|G'| = 0.9``::

    siso:  max |K_c| > 0.1 * tol * (1 + min |r_nom|) / eps      (about 500 for the thesis r_nom = 5)
"""

from __future__ import annotations

import numpy as np

F32_EPS = float(np.finfo(np.float32).eps)


def float32_limit(tol: float, r_nom_scale: float) -> float:
    """Largest ``|K_c|`` for which a float32 ``siso`` sweep agrees with float64 (see module doc)."""
    return 0.1 * tol * (1.0 + r_nom_scale) / F32_EPS


def float32_warnings(dtype: str, variant: str, tol: float, K_c, r_nom) -> list[str]:
    """One line per reason why a ``dtype`` sweep of map ``variant`` with convergence tolerance
    ``tol`` over the values ``K_c`` and ``r_nom`` (arrays or scalars) may disagree with float64."""
    if dtype != "float32" or variant != "siso":
        return []
    k_max = float(np.max(np.abs(np.asarray(K_c, float))))
    limit = float32_limit(tol, float(np.min(np.abs(np.asarray(r_nom, float)))))
    if k_max <= limit:
        return []
    return [
        f"float32 may disagree with float64 here: max |K_c| = {k_max:.3g} exceeds {limit:.3g}, where the "
        "rounding of (r + K_c) - K_c in the siso map exceeds the convergence tolerance; use run.dtype: float64"
    ]
