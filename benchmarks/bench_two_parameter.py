"""Benchmark: two-parameter flip curves of the thesis 4.1 map, one per ``K_c``, in one vmapped call.

    python benchmarks/bench_two_parameter.py [--curves 19] [--steps 200] [--no-special] [--repeat 3]

The map: affine plant ``f = a r + b`` (``a = b = 1``, ``r_nom = 5``), SISO RFPT (2.1), rational
sigmoid, ``B_c = 1``. For each ``K_c`` (``--curves`` values over the shipped grid
``linspace(-20, -2, 19)``; more values spread over the same range) the fixed point ``r* = 4`` is
continued along ``A_c`` from ``A_c = 0.05`` to its flip and the flip curve is followed in
``(A_c, Lam)`` (``Lam`` in [0, 5]) both ways: the curve ``A_c (1 + Lam) |4 + K_c| = 2``. ``K_c >= -4``
has no flip for ``A_c > 0`` (its curve is empty). Times: first call (trace + compile + run) and
the best of ``--repeat`` warm calls (same shapes, new values), with the largest deviation from the
closed form. One ``RESULT {json}`` line.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
from _common import Clock, report  # noqa: E402


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--curves", type=int, default=19)
    ap.add_argument("--steps", type=int, default=200, help="max steps per direction")
    ap.add_argument("--no-special", action="store_true", help="skip codimension-2 test functions")
    ap.add_argument("--repeat", type=int, default=3)
    return ap.parse_args(argv)


def main(argv=None):
    args = parse(argv)
    import numpy as np

    import rfpt_jax  # noqa: F401  (float64)
    from rfpt_jax.bifurcation.arclength import ArclengthSettings
    from rfpt_jax.bifurcation.two_parameter import two_parameter_curves
    from rfpt_jax.config.schema import load_config

    plan = load_config(os.path.join(os.path.dirname(__file__), "..", "configs", "affine.yaml"))
    problem, base = plan.problem, plan.base

    def F(x, p):
        return problem.map_fn(p)(x)

    settings = ArclengthSettings(max_steps=args.steps, ds_max=0.5)

    def run(shift):
        K = np.linspace(-20.0, -2.0, args.curves) + shift
        params = {**base, "K_c": K, "A_c": np.full(K.shape, 0.05)}
        curves = two_parameter_curves(
            F,
            "PD",
            ("A_c", "Lam"),
            params,
            [4.0],
            bounds={"A_c": (0.0, 20.0), "Lam": (0.0, 5.0)},
            settings=settings,
            special=not args.no_special,
        )
        error = max(
            (
                float(np.max(np.abs(c.params["A_c"] * (1 + c.params["Lam"]) * abs(4 + k) - 2.0)))
                for c, k in zip(curves, K)
                if len(c)
            ),
            default=float("nan"),
        )
        return curves, error

    with Clock() as first:
        curves, _ = run(0.0)
    warm = []
    for i in range(args.repeat):
        with Clock() as clock:
            _, error = run(1e-3 * (i + 1))
        warm.append(clock.wall)
    report(
        bench="two_parameter",
        curves=args.curves,
        with_flip=sum(len(c) > 0 for c in curves),
        points=int(sum(len(c) for c in curves)),
        special=not args.no_special,
        first_call_s=round(first.wall, 2),
        warm_s=round(min(warm), 3),
        warm_per_curve_ms=round(1e3 * min(warm) / args.curves, 2),
        max_closed_form_error=error,
        special_points=sorted({p.label for c in curves for p in c.special}),
        ends=sorted({c.ends for c in curves}),
    )


if __name__ == "__main__":
    main()
