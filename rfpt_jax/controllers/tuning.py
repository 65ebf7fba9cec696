"""A_c tuning rules as pure state updates (thesis 4.1.1.1 and 4.2/4.3).

Every rule keeps a :class:`TuneState` (the current ``A_c`` and an observer) and is updated once
per control cycle by ``update(state, z, p, dt, on)``: ``z`` is the observed signal, ``p`` the
parameter dict (traced: every tuning constant can be a grid axis), ``on`` whether adaptivity is
active this cycle (before switch-on ``A_c`` keeps its initial value, the observer still runs).
The initial value is the controller's ``A_c`` (``A_c_ini``).

Observer (4.5)/(4.6): ``F_n = [z_n - z_{n-1}]^T [z_{n-1} - z_{n-2}]`` (positive: the signal moves
on in about the same direction; negative: it fluctuates).

Rules (``tuning.rule``):

* ``fixed``: ``A_c`` is the parameter ``A_c`` (a constant; not a state of the closed loop, so it
  adds no neutral direction to the Lyapunov spectrum).
* ``precursor`` (4.5), observed signal: the exerted control ``Q``. Forgetting integral
  ``Fhat_n = (1 - beta) sum_s beta^s F_{n-s}``, recursively ``Fhat_n = beta Fhat_{n-1} + (1 - beta) F_n``.
  ``A_c' = +v_plus`` if ``Fhat_n - F_thr >= 0`` and ``A_c < A_c_max``, else ``-c_v v_plus``.
  Our resolution: (i) the increase branch is bounded by ``A_c_max`` (the printed
  ``A_c <= A_c_ini`` would make ``A_c_max`` pointless); (ii) ``A_c'`` is a rate: per cycle
  ``A_c += dt A_c'`` (thesis dt = 1 ms: +1e-7 up, -3e-7 down); (iii) ``A_c`` is clamped to
  ``[A_c_min_ratio, A_c_max_ratio] * A_c_ini`` (thesis ``A_c_max = 10 A_c_ini``; the floor
  ``0.1 A_c_ini`` is our choice, the thesis gives none); (v) constant ``Q`` gives ``F = 0 < F_thr``:
  ``A_c`` decreases, as intended (cautious).
* ``emerging`` (4.6)/(4.9), observed signal: the deformed input ``r``.
  ``B_{n+1} = beta_B B_n + F_n`` (no ``(1 - beta)`` factor, as printed);
  ``A_c -= 3 dA_c`` if ``B <= B_thr`` else ``A_c += dA_c`` (per cycle), clamped as above (the
  rule needs a floor because a quiet ``r`` gives ``B -> 0 <= B_thr``).

* ``voting`` (the "fuzzy grid" of several ``A_c`` values, Fig 2.1/3.12; one reading,
  a project design: the weighting rule of [42] is not in the thesis). Every cycle each grid value
  ``A_i`` proposes ``P_i = G(r_{n-1}, f_{n-1}, r_Des_n; A_i)`` and the applied input is the vote
  ``r_n = sum_i w_i P_i`` (``w_i >= 0``, ``sum w_i = 1``). The weights come from forgetting-filtered
  scores of the previous proposals, judged with a scalar secant estimate ``gamma`` of ``df/dr``:
  ``gamma = max(N, 0) / D`` with ``N = beta_v N + df.dr``, ``D = beta_v D + dr.dr`` (``dr, df``
  the last input/response differences; ``gamma = 1`` until ``D`` is positive), predicted error of
  proposal ``i``: ``e_i = f_{n-1} + gamma (P_i(n-1) - r_{n-1}) - r_Des_n``, score
  ``S_i = beta_v S_i + (1 - beta_v) |e_i|^2``, weights ``w_i ~ 1/(S_i + tiny)`` (scale-free: no
  temperature), normalised. The grid is ``A_i = A_c * vote_grid_i`` (``tuning.A_grid`` divided
  by its geometric centre): sweeping ``A_c`` shifts the whole grid rigidly ("completed by rigidly
  shifting the whole grid", Fig 2.1). Any map variant and plant can use it. The reported ``A_c``
  is the weighted mean ``sum w_i A_i``; ``F_hat`` is ``gamma``.

Defaults are the thesis values: (4.5) ``v_plus = 1e-4``, ``c_v = 3``, ``F_thr = 1e-4``,
``beta = 0.1``, ``A_c_max_ratio = 10``; (4.9) ``dA_c = 1e-6``, ``B_thr = 1e-2``, ``beta_B = 0.5``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

RULES = ("fixed", "precursor", "emerging", "voting")

#: Sweepable tuning parameters and their defaults (thesis values, see the module docstring).
TUNING_DEFAULTS = {
    "v_plus": 1e-4,
    "c_v": 3.0,
    "F_thr": 1e-4,
    "beta": 0.1,
    "dA_c": 1e-6,
    "B_thr": 1e-2,
    "beta_B": 0.5,
    "A_c_max_ratio": 10.0,
    "A_c_min_ratio": 0.1,
    "beta_v": 0.5,
}
TUNING_PARAMS = tuple(TUNING_DEFAULTS)

#: which signal each rule observes: the exerted control or the deformed input
OBSERVED = {"fixed": "control", "precursor": "control", "emerging": "deformed", "voting": "deformed"}


class TuneState(NamedTuple):
    A_c: jnp.ndarray  # current A_c, ()
    F_hat: jnp.ndarray  # forgetting integral Fhat (4.5) or B_n (4.6), ()
    z_prev: jnp.ndarray  # observed signal of the previous cycle, (d,)
    dz_prev: jnp.ndarray  # its previous difference, (d,)
    vote: tuple = ()  # VoteState of the voting rule, else ()


class VoteState(NamedTuple):
    """State of the ``voting`` rule (``k`` grid values, ``d`` deformation dimensions)."""

    w: jnp.ndarray  # weights (k,)
    S: jnp.ndarray  # filtered scores (k,)
    P: jnp.ndarray  # last proposals (k, d)
    num: jnp.ndarray  # secant numerator ()
    den: jnp.ndarray  # secant denominator ()
    r_prev2: jnp.ndarray  # r_{n-2} (d,)
    f_prev2: jnp.ndarray  # f_{n-2} (d,)


def init(p, dim: int, dtype, n_vote: int = 0, d_vote: int = 0) -> TuneState:
    zero = jnp.zeros((), dtype)
    vote = ()
    if n_vote:
        vote = VoteState(  # type: ignore[assignment]
            jnp.full(n_vote, 1.0 / n_vote, dtype),
            jnp.ones(n_vote, dtype),
            jnp.zeros((n_vote, d_vote), dtype),
            zero,
            zero,
            jnp.zeros(d_vote, dtype),
            jnp.zeros(d_vote, dtype),
        )
    return TuneState(jnp.asarray(p["A_c"], dtype), zero, jnp.zeros(dim, dtype), jnp.zeros(dim, dtype), vote)


def vote(v: VoteState, proposals, r_prev, f_prev, target, p):
    """One cycle of the ``voting`` rule: ``proposals`` ``(k, d)`` of this cycle, ``r_prev``,
    ``f_prev`` the last input and response, ``target`` this cycle's desired value. Returns the
    voted input, the new :class:`VoteState` and ``gamma`` (the secant gain)."""
    beta = p["beta_v"]
    dr, df = r_prev - v.r_prev2, f_prev - v.f_prev2
    # elementwise products and sums, not dot/matmul: identical rounding with and without vmap
    num = beta * v.num + jnp.sum(df * dr)
    den = beta * v.den + jnp.sum(dr * dr)
    ok = den > jnp.finfo(den.dtype).tiny
    gamma = jnp.where(ok, jnp.maximum(num, 0.0) / jnp.where(ok, den, 1.0), 1.0)
    err = f_prev + gamma * (v.P - r_prev) - target
    S = beta * v.S + (1.0 - beta) * jnp.sum(err * err, axis=-1)
    inv = 1.0 / (S + jnp.finfo(S.dtype).tiny / jnp.finfo(S.dtype).eps)
    w = inv / jnp.sum(inv)
    r = jnp.sum(w[:, None] * proposals, axis=0)
    return r, VoteState(w, S, proposals, num, den, r_prev, f_prev), gamma


def observe(z, z_prev, dz_prev):
    """``F_n = (z_n - z_{n-1}) . (z_{n-1} - z_{n-2})`` and the new difference."""
    dz = z - z_prev
    return jnp.dot(dz, dz_prev), dz


def update(rule: str, s: TuneState, z, p, dt: float, on) -> tuple[TuneState, jnp.ndarray]:
    """One cycle of ``rule``; returns the new state and the raw observer value ``F_n``."""
    F, dz = observe(z, s.z_prev, s.dz_prev)
    A_ini = p["A_c"]
    lo, hi = p["A_c_min_ratio"] * A_ini, p["A_c_max_ratio"] * A_ini
    if rule == "fixed":
        # 0 * F_hat: carried unchanged it would be a neutral direction of the Lyapunov spectrum
        return TuneState(A_ini + 0.0 * s.A_c, 0.0 * s.F_hat, z, dz, s.vote), F
    if rule == "voting":  # A_c and F_hat were set by the vote (closedloop.cycle)
        return TuneState(s.A_c, s.F_hat, z, dz, s.vote), F
    if rule == "precursor":
        F_hat = p["beta"] * s.F_hat + (1.0 - p["beta"]) * F
        up = (F_hat - p["F_thr"] >= 0) & (s.A_c < hi)
        rate = jnp.where(up, p["v_plus"], -p["c_v"] * p["v_plus"])
        A = jnp.clip(s.A_c + dt * rate, lo, hi)
    elif rule == "emerging":
        F_hat = p["beta_B"] * s.F_hat + F
        A = jnp.clip(jnp.where(s.F_hat <= p["B_thr"], s.A_c - 3.0 * p["dA_c"], s.A_c + p["dA_c"]), lo, hi)
    else:
        raise ValueError(f"unknown tuning rule {rule!r}; allowed: {', '.join(RULES)}")
    return TuneState(jnp.where(on, A, s.A_c), F_hat, z, dz, s.vote), F
