"""What a located special point of a cycle branch is: its multipliers, critical eigenvectors,
normal-form coefficient and smoothness (host side: NumPy eigenvectors, jitted AD derivatives)."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Optional

import numpy as np

from rfpt_jax.bifurcation.cycles import CycleSystem
from rfpt_jax.bifurcation.normal_forms import flip_coefficient, fold_coefficient, neimark_sacker_coefficient
from rfpt_jax.bifurcation.smoothness import one_sided
from rfpt_jax.bifurcation.types import SpecialPoint
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

#: |mu - target| below which a located point's critical multiplier counts as found
MULTIPLIER_TOL = 1e-6


def sorted_multipliers(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``M`` (``(..., n, n)``), by decreasing modulus."""
    mu = np.linalg.eigvals(M)
    order = np.argsort(-np.abs(mu), axis=-1, kind="stable")
    return np.take_along_axis(mu, order, axis=-1)


def _real_vector(v: np.ndarray) -> np.ndarray:
    """A real eigenvector from one NumPy returned with an arbitrary complex phase."""
    largest = v[np.argmax(np.abs(v))]
    return np.real(v * (abs(largest) / largest))


def critical_pair(M: np.ndarray, target: complex) -> tuple[np.ndarray, np.ndarray, complex]:
    """Right and left eigenvectors ``q``, ``p`` of ``M`` for the eigenvalue ``mu`` nearest ``target``
    (``M q = mu q``, ``M^T p = conj(mu) p``, ``conj(p) . q = 1``, ``|q| = 1``; real for real ``mu``)."""
    mu, vectors = np.linalg.eig(M)
    k = int(np.argmin(np.abs(mu - target)))
    mu_left, left = np.linalg.eig(M.T)
    q = vectors[:, k]
    p = left[:, int(np.argmin(np.abs(mu_left - np.conj(mu[k]))))]
    if abs(mu[k].imag) < 1e-12 * max(1.0, abs(mu[k])):
        q, p = _real_vector(q), _real_vector(p)
    q = q / np.linalg.norm(q)
    p = p / np.conj(np.vdot(p, q))  # conj(p) . q = 1
    return q, p, complex(mu[k])


@functools.lru_cache(maxsize=None)
def _analysers(system: CycleSystem):
    """Jitted, per label: the one-sided derivatives and the normal-form coefficient of
    ``system``'s ``F^period`` at a point (one compilation each)."""

    def with_sides(coefficient):
        def run(u, args, q, p, direction, left, delta, theta):
            G = system.cycle_map(u, args)
            x = u[: system.dim]
            return one_sided(G, x, direction, left, delta), coefficient(G, x, q, p, theta)

        return jax.jit(jax.vmap(run, in_axes=(0, 0, 0, 0, 0, 0, None, 0)))

    return {
        "LP": with_sides(lambda G, x, q, p, theta: fold_coefficient(G, x, q, p)),
        "PD": with_sides(lambda G, x, q, p, theta: flip_coefficient(G, x, q, p)),
        "NS": with_sides(neimark_sacker_coefficient),
    }


#: highest derivative order each normal form needs (smoothness is checked up to it)
NEEDED_ORDER = {"LP": 2, "PD": 3, "NS": 3}
TARGET = {"LP": 1.0, "BP": 1.0, "PD": -1.0}


def is_event(label: str, multipliers: np.ndarray) -> bool:
    """Whether the multipliers at a located zero of a test function confirm the event: a
    multiplier at +1 (LP, BP) or -1 (PD), a complex pair on the unit circle (NS; a zero of the
    bialternate test with a real pair ``mu_1 mu_2 = 1`` is a neutral saddle, not an event)."""
    if label == "NS":
        on_circle = (np.abs(np.abs(multipliers) - 1.0) < MULTIPLIER_TOL) & (np.abs(multipliers.imag) > 1e-8)
        return bool(np.count_nonzero(on_circle) >= 2)
    if label == "LP":
        return True  # a fold of the branch in the parameter: its multiplier is +1 when the branch is regular
    return bool(np.min(np.abs(multipliers - TARGET[label])) < MULTIPLIER_TOL)


def _pad(a: np.ndarray, size: int) -> np.ndarray:
    return np.concatenate([a, np.repeat(a[-1:], size - len(a), 0)])


def describe(
    system: CycleSystem,
    period: int,
    label: str,
    us: np.ndarray,
    values: np.ndarray,
    Ms: np.ndarray,
    smooth_delta: float = 1e-4,
) -> list[Optional[SpecialPoint]]:
    """The :class:`SpecialPoint` at each located point ``us[k]`` (parameters ``values[k]``,
    monodromy ``Ms[k]``), ``None`` where the multipliers do not confirm the event: multipliers,
    the normal-form coefficient where the map is smooth enough, else ``smooth=False`` with the
    one-sided derivatives. The derivatives of all points come from one vmapped call."""
    multipliers = sorted_multipliers(Ms)
    confirmed = [k for k in range(len(us)) if is_event(label, multipliers[k])]
    points: list[Optional[SpecialPoint]] = [None] * len(us)

    def point(k: int, **extra) -> SpecialPoint:
        params = {name: float(v) for name, v in zip(system.names, values[k])}
        params[system.names[system.along]] = float(us[k][-1])
        return SpecialPoint(label, period, params, np.asarray(us[k][: system.dim], float), multipliers[k], **extra)

    if label == "BP" or not confirmed:
        for k in confirmed:
            points[k] = point(k)
        return points
    pairs = []
    for k in confirmed:
        if label == "NS":
            upper = multipliers[k][multipliers[k].imag > 0]
            target = upper[np.argmin(np.abs(np.abs(upper) - 1.0))]
        else:
            target = TARGET[label]
        pairs.append(critical_pair(Ms[k], target))
    q = np.stack([pair[0] for pair in pairs])
    p = np.stack([pair[1] for pair in pairs])
    theta = np.array([np.angle(pair[2]) for pair in pairs])
    if label != "NS":
        q, p = q.real, p.real
    direction = q.real / np.linalg.norm(q.real, axis=1, keepdims=True)
    size = max(8, 1 << (len(confirmed) - 1).bit_length())
    sides, value = _analysers(system)[label](
        jnp.asarray(_pad(us[confirmed], size)),
        system.args(_pad(values[confirmed], size), period),
        jnp.asarray(_pad(q, size)),
        jnp.asarray(_pad(p, size)),
        jnp.asarray(_pad(direction, size)),
        jnp.asarray(_pad(p.real, size)),
        smooth_delta,
        jnp.asarray(_pad(theta, size)),
    )
    kinked_all = np.asarray(sides.kinked)[:, : NEEDED_ORDER[label]]
    for j, k in enumerate(confirmed):
        kinked = kinked_all[j]
        if not np.any(kinked):
            points[k] = point(k, coefficient=float(np.asarray(value)[j]))
            continue
        order = int(np.argmax(kinked)) + 1
        one_sided_found = {
            "order": order,
            "plus": float(np.asarray(sides.plus)[j, order - 1]),
            "minus": float(np.asarray(sides.minus)[j, order - 1]),
            "delta": float(np.asarray(sides.delta)[j]),
        }
        points[k] = point(k, smooth=False, one_sided=one_sided_found)
    return points
