"""Regime codes and the classification rules (part of the HDF5 file format).

Rules, applied in this order to the diagnostics of one grid point (all computed over the last
``window`` iterates of the tail, ``window = min(tail, 2 * max_period)``):

4 ``divergent``  some component exceeded ``run.bound`` in magnitude, or became NaN/Inf; the point
                 was frozen at that step (``diverged_at``).
converged        ``period == 1``, i.e. ``max_n |r_n - r_{n-1}|_inf <= tol * (1 + max_n |r_n|_inf)``.
0 ``monotone``   converged, ``|h|_inf <= sol_tol * (1 + |r_des|_inf)`` at the final point (the
                 solution ``f(r*) = r_des``), stable (largest Lyapunov exponent ``<= lyap_tol``),
                 and the final approach did not alternate;
1 ``precursor``  the same, but the final approach alternated (see below);
5 ``spurious``   converged to a fixed point that is not the solution (e.g. ``-K_c`` of (2.1), the
                 flat points near ``+/-K_s`` of the bounded maps, the extra zeros of ``additive``),
                 stable or not: with the truncated sigmoid a saturated step lands *exactly* on the
                 repulsive ``-K_c`` and stays there in floating point;
2 ``periodic``   bounded, not convergent, and either a period ``2 <= p <= max_period`` was found
                 (``max_n |r_n - r_{n-p}| <= tol * (1 + max |r|)``) or the largest Lyapunov
                 exponent is ``<= lyap_tol`` (quasi-periodic or very slow motion);
3 ``chaotic``    bounded, no period >= 2 found, and largest Lyapunov exponent ``> lyap_tol``. This
                 includes an orbit that landed exactly on the solution while it is repulsive (possible
                 when a sigmoid's float value saturates to exactly +/-1): any perturbation leaves it.

A user's raw map (:mod:`rfpt_jax.engine.rawmap`) has no solution: every fixed point counts as at
the solution, so 0 and 1 are monotone and oscillating convergence to a fixed point and 5 never occurs.

Alternation: over the tail, the renormalised tangent vector ``v`` of the Lyapunov computation
reverses direction (``v_{n+1} . v_n < 0``) on more than half of the steps. At a stable fixed point
the tangent aligns with the slowest-decaying mode of the Jacobian, so this says whether the final
approach oscillates: in 1-D it is the sign of ``G'(r*)``; for vector ``r`` it is the precursor
observer ``F_n = (r_n - r_{n-1}) . (r_{n-1} - r_{n-2})`` of (4.5) applied to the asymptotic
approach, free of the rounding noise that the differences themselves carry once converged.
"""

from __future__ import annotations

import enum
import json


class Regime(enum.IntEnum):
    MONOTONE = 0
    PRECURSOR = 1
    PERIODIC = 2
    CHAOTIC = 3
    DIVERGENT = 4
    SPURIOUS = 5


REGIME_NAMES = {int(r): r.name.lower() for r in Regime}
CODES_JSON = json.dumps({str(k): v for k, v in REGIME_NAMES.items()})


def classify(diverged, period, at_solution, alternating, lyapunov, lyap_tol):
    """Regime code (int8) from per-point diagnostics; works elementwise under ``vmap``.

    JAX is imported here, not with the module: readers of the codes (files, plots) stay NumPy-only.
    """
    import jax.numpy as jnp

    stable = lyapunov <= lyap_tol
    converged_to_solution = (period == 1) & at_solution & stable
    spurious = (period == 1) & ~at_solution
    bounded_code = jnp.where((period >= 2) | (stable & (period == 0)), Regime.PERIODIC, Regime.CHAOTIC)
    code = jnp.where(
        diverged,
        Regime.DIVERGENT,
        jnp.where(
            converged_to_solution,
            jnp.where(alternating, Regime.PRECURSOR, Regime.MONOTONE),
            jnp.where(spurious, Regime.SPURIOUS, bounded_code),
        ),
    )
    return code.astype(jnp.int8)


def classify_closed_loop(frozen, lyap_cycle, chatter, slope, worse, lyap_tol, chatter_lo, chatter_hi):
    """Regime code of a closed-loop point, rules in this order (elementwise under ``vmap``):

    * ``divergent``: ``frozen`` (a state or control became non-finite, exceeded the bound, or left
      the plant's valid region);
    * ``chaotic``: bounded with the largest exponent ``lyap_cycle > lyap_tol`` (per cycle):
      persistent chattering;
    * ``periodic``: stable, but the control alternates persistently (``chatter > chatter_hi``) or
      the deformation map is expanding (``|slope| >= 1``): bounded, non-chaotic chattering;
    * ``spurious``: stable, not alternating (``chatter <= chatter_lo``), but the response error is
      ``worse`` than without adaptation: the deformation locked on a wrong fixed point;
    * ``precursor``: the deformation converges alternating (``slope < 0``) or the control alternates
      intermittently (``chatter > chatter_lo``);
    * ``monotone``: the deformation converges smoothly every cycle.
    """
    import jax.numpy as jnp  # here, not at the top: readers and plots import this module without JAX

    stable = lyap_cycle <= lyap_tol
    spurious = worse & (chatter <= chatter_lo)
    return jnp.where(
        frozen,
        Regime.DIVERGENT,
        jnp.where(
            ~stable,
            Regime.CHAOTIC,
            jnp.where(
                (chatter > chatter_hi) | (jnp.abs(slope) >= 1.0),
                Regime.PERIODIC,
                jnp.where(
                    spurious,
                    Regime.SPURIOUS,
                    jnp.where((slope < 0) | (chatter > chatter_lo), Regime.PRECURSOR, Regime.MONOTONE),
                ),
            ),
        ),
    )
