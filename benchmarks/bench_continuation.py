"""Benchmark: the continuation engine (warm; compile time reported apart).

    python benchmarks/bench_continuation.py [--curves 1000] [--bisection-steps 4000]

Measures (float64, one process): the period-doubling cascade to depth 10 on the logistic map and
on the thesis 4.1 RFPT map (configs/affine.yaml's base values, along ``A_c``); the fixed-point
branch of the 4.1 map along ``A_c`` with its flip located, for one ``K_c`` and for ``--curves``
values of ``K_c`` in one vmapped call; and, for the same ``K_c`` values, brute force: bisection
in ``A_c`` on the sampled regime (converged to the fixed point or not after ``--bisection-steps``
map steps, as a sweep classifies it), vmapped over the curves, to the same bracket (1e-10). Errors are against the
closed form of the flip. Prints one ``RESULT {json}`` line.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from _common import Clock, report  # noqa: E402


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--curves", type=int, default=1000)
    ap.add_argument("--bisection-steps", type=int, default=4000)
    return ap.parse_args(argv)


BASE = dict(a=1.0, b=1.0, r_nom=5.0, r0=-10.0, noise=0.0, K_c=-6.0, B_c=1.0, A_c=0.2, K_s=1.0, eps=1.0, Lam=0.9)


def main(argv=None) -> None:
    args = parse(argv)
    import jax
    import jax.numpy as jnp
    import numpy as np

    import rfpt_jax  # noqa: F401  (float64)
    from rfpt_jax.bifurcation.branch import continue_cycles, continue_cycles_batch
    from rfpt_jax.bifurcation.cascade import cascade
    from rfpt_jax.engine.iteration import MapIteration
    from rfpt_jax.plants.affine import Affine

    iteration = MapIteration(Affine(), variant="siso", sigmoid="rational")

    def rfpt(x, p):
        return iteration.map_fn(p)(x)

    def logistic(x, p):
        return p["r"] * x * (1.0 - x)

    def flip_closed_form(K_c):
        return -2.0 / ((4.0 + K_c) * 1.9)

    def warm(fn):
        t0 = time.perf_counter()
        fn()
        first = time.perf_counter() - t0
        with Clock() as clock:
            out = fn()
        return out, first - clock.wall, clock

    log_cascade, log_compile, log_clock = warm(lambda: cascade(logistic, [0.6], {"r": 2.8}, "r", (2.5, 3.7), depth=10))
    rfpt_cascade, rfpt_compile, rfpt_clock = warm(lambda: cascade(rfpt, [4.0], BASE, "A_c", (0.1, 3.0), depth=10))

    K_c = np.linspace(-20.0, -5.0, args.curves)
    one, one_compile, one_clock = warm(lambda: continue_cycles(rfpt, [4.0], BASE, "A_c", (0.02, 2.0)))
    params = {**BASE, "K_c": K_c}
    starts = np.full((args.curves, 1), 4.0)
    many, many_compile, many_clock = warm(lambda: continue_cycles_batch(rfpt, starts, params, "A_c", (0.02, 2.0)))
    flips = np.array([[s.params["A_c"] for s in c.special if s.label == "PD"][0] for c in many])
    continuation_error = float(np.max(np.abs(flips - flip_closed_form(K_c))))

    steps = args.bisection_steps

    def sampled_fixed_point(A, K):
        p = {**{k: jnp.asarray(v) for k, v in BASE.items()}, "A_c": A, "K_c": K}
        step = iteration.map_fn(p)
        x = jax.lax.fori_loop(0, steps, lambda _, r: step(r), jnp.array([4.5]))
        return jnp.abs(step(x) - x)[0] <= 1e-9 * (1.0 + jnp.abs(x[0]))  # period 1, as a sweep reads it

    classify = jax.jit(jax.vmap(sampled_fixed_point))

    def bisect():
        lo = np.full(args.curves, 0.02)
        hi = np.full(args.curves, 2.0)
        rounds = 0
        while np.max(hi - lo) > 1e-10:
            mid = 0.5 * (lo + hi)
            one = np.asarray(classify(jnp.asarray(mid), jnp.asarray(K_c)))
            lo, hi = np.where(one, mid, lo), np.where(one, hi, mid)
            rounds += 1
        return 0.5 * (lo + hi), rounds

    (brute, rounds), brute_compile, brute_clock = warm(bisect)
    brute_error = float(np.max(np.abs(brute - flip_closed_form(K_c))))
    report(
        rate=args.curves / many_clock.wall,
        logistic_cascade_s=round(log_clock.wall, 3),
        logistic_cascade_compile_s=round(log_compile, 1),
        logistic_flips=len(log_cascade.flips),
        logistic_last_delta=float(log_cascade.deltas[-1]),
        rfpt_cascade_s=round(rfpt_clock.wall, 3),
        rfpt_cascade_compile_s=round(rfpt_compile, 1),
        rfpt_flips=[float(a) for a in rfpt_cascade.flips],
        rfpt_deltas=[float(d) for d in rfpt_cascade.deltas],
        one_curve_s=round(one_clock.wall, 3),
        one_curve_compile_s=round(one_compile, 1),
        one_curve_points=len(one),
        curves=args.curves,
        curves_s=round(many_clock.wall, 3),
        curves_compile_s=round(many_compile, 1),
        continuation_max_error=continuation_error,
        bisection_steps=steps,
        bisection_rounds=rounds,
        bisection_s=round(brute_clock.wall, 3),
        bisection_max_error=brute_error,
    )


if __name__ == "__main__":
    main()
