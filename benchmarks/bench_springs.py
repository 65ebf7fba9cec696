"""Closed-loop cycles per second (2-DoF springs): the JAX engine vs plain NumPy vs a Numba ``prange`` loop.

All run the same loop of ``configs/springs2dof.yaml`` (thesis 3.1.1): exact plant (3.2) with
cubic springs, controller on the rough inverse model (3.3) with 5th powers, MIMO RFPT (2.3) with
x/(1+|x|), the voting rule over three ``A_c`` values (``rfpt_jax.controllers.tuning.vote``: secant gain,
filtered proposal scores, weighted vote, every cycle from the start), PID kinematic block
(3.4), one Euler step per 1 ms cycle, tracking-error accumulators, over a grid of points that
differ in ``A_c`` (the grid centre) and ``Lam`` (shared machinery: ``benchmarks/_closedloop.py``).

    python benchmarks/bench_springs.py --engine jax|numpy|numba [--points 10000] [--cycles 5000] [--devices 2]
    python benchmarks/bench_springs.py --check [--points 64] [--cycles 2000]   # agreement of the three

One measurement per process (``RESULT {json}`` line with peak RSS); ``benchmarks/run_all.py``
runs them all. The loop is chaotic at the thesis ``A_c`` (largest exponent ~20/s): trajectories
of the three engines separate from rounding differences (XLA fuses multiply-adds) after a few
thousand cycles, so ``--check`` compares tracking RMS values statistically, and the test
(``tests/test_bench_springs.py``) compares a few hundred cycles point by point.
"""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _closedloop import grid_axes, measure, parse, print_agreement, run_jax, setup  # noqa: E402

DT = 1e-3
A_LOG10, LAM = (-7.0, -6.0), (4.0, 8.0)  # A_c about the thesis 10^-6.5; Lam about the config's 6/s
PLANT = (
    "m1",
    "m2",
    "g",
    "L1",
    "L2",
    "k1",
    "k2",
    "b1",
    "b2",
    "m1_hat",
    "m2_hat",
    "g_hat",
    "L1_hat",
    "L2_hat",
    "k1_hat",
    "k2_hat",
    "b1_hat",
    "b2_hat",
)
LOOP = ("K_c", "B_c", "beta_v", "adapt_on")
TINY, EPS = np.finfo(np.float64).tiny, np.finfo(np.float64).eps


def numpy_loop(base, A, Lam, table, transient, vote_grid, q0, bound):
    """The closed loop in plain vectorised NumPy (float64), one array element per point.

    Returns the tracking RMS ``(2, points)`` over the cycles ``>= transient`` before divergence
    and the frozen (diverged) mask.
    """
    (m1, m2, g, L1, L2, k1, k2, b1, b2, m1h, m2h, gh, L1h, L2h, k1h, k2h, b1h, b2h) = (base[k] for k in PLANT)
    K, B, bv, adapt_on = (base[k] for k in LOOP)
    n, cycles = A.shape[0], table.shape[0]
    Ai = np.asarray(vote_grid)[:, None] * A[None, :]  # (k, n): the rigidly shifted A_c grid
    k = Ai.shape[0]
    q = np.repeat(np.asarray(q0, float)[:, None], n, axis=1)
    qd, eint, rp, fp = np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n))
    w, S, P = np.full((k, n), 1.0 / k), np.ones((k, n)), np.zeros((k, 2, n))
    num, den, rp2, fp2 = np.zeros(n), np.zeros(n), np.zeros((2, n)), np.zeros((2, n))
    sq, n_eval, frozen = np.zeros((2, n)), np.zeros(n), np.zeros(n, bool)
    for c in range(cycles):
        YN = table[c]  # (2, 3): nominal q, q', q'' of both outputs
        e, ed = YN[:, :1] - q, YN[:, 1:2] - qd
        rdes = YN[:, 2:3] + Lam**3 * eint + 3 * Lam**2 * e + 3 * Lam * ed  # (3.4)
        # proposals of the A_c grid, MIMO map (2.3): scale = sig(A s)/s
        h = fp - rdes
        s = np.sqrt(h[0] ** 2 + h[1] ** 2)
        scale = Ai * (1.0 / (1.0 + Ai * s))
        props = (1.0 + B * scale * s)[:, None] * rp[None] + (B * K * scale)[:, None] * h[None]  # (k, 2, n)
        # vote: secant gain, predicted error of the last proposals, filtered scores
        dr, df = rp - rp2, fp - fp2
        num_n, den_n = bv * num + (df * dr).sum(0), bv * den + (dr * dr).sum(0)
        ok = den_n > TINY
        gamma = np.where(ok, np.maximum(num_n, 0.0) / np.where(ok, den_n, 1.0), 1.0)
        err = fp[None] + gamma * (P - rp[None]) - rdes[None]
        S_n = bv * S + (1.0 - bv) * (err * err).sum(1)
        inv = 1.0 / (S_n + TINY / EPS)
        w_n = inv / inv.sum(0)
        r = (w_n[:, None] * props).sum(0) if c * DT >= adapt_on else rdes
        # rough inverse model (3.3) and exact plant (3.2), one Euler step
        s1, s2 = (q[0] - L1h) ** 5, (q[1] - q[0] - L2h) ** 5
        u = np.stack(
            [m1h * (r[0] - gh) + k1h * s1 - k2h * s2 + b1h * qd[0], m2h * (r[1] - gh) + k2h * s2 + b2h * qd[1]]
        )
        c1, c2 = (q[0] - L1) ** 3, (q[1] - q[0] - L2) ** 3
        acc = np.stack([g + (u[0] - k1 * c1 + k2 * c2 - b1 * qd[0]) / m1, g + (u[1] - k2 * c2 - b2 * qd[1]) / m2])
        qn, qdn = q + DT * qd, qd + DT * acc
        x = np.concatenate([qn, qdn])
        with np.errstate(invalid="ignore"):
            bad = ~(
                np.isfinite(x).all(0)
                & (np.abs(x).max(0) <= bound)
                & np.isfinite(u).all(0)
                & (np.abs(u).max(0) <= bound)
                & np.isfinite(r).all(0)
                & np.isfinite((w_n * Ai).sum(0))
            )
        frozen |= bad
        keep = ~frozen
        q, qd, eint = np.where(keep, qn, q), np.where(keep, qdn, qd), np.where(keep, eint + DT * e, eint)
        rp2, fp2, rp, fp = (
            np.where(keep, rp, rp2),
            np.where(keep, fp, fp2),
            np.where(keep, r, rp),
            np.where(keep, acc, fp),
        )
        w, S, P = np.where(keep, w_n, w), np.where(keep, S_n, S), np.where(keep, props, P)
        num, den = np.where(keep, num_n, num), np.where(keep, den_n, den)
        if c >= transient:
            sq += np.where(keep, e * e, 0.0)
            n_eval += keep
    return np.sqrt(sq / np.maximum(n_eval, 1)), frozen


def numba_loop_fn():
    """The loop of :func:`numpy_loop`, one point per ``prange`` iteration, scalars (and the
    three-value vote in small per-point arrays)."""
    import numba

    @numba.njit(parallel=True)
    def run(A, Lam, table, transient, prm, vote_grid, q0, bound):
        m1, m2, g, L1, L2, k1, k2, b1, b2, m1h, m2h, gh, L1h, L2h, k1h, k2h, b1h, b2h, K, B, bv, adapt_on = prm
        n, cycles, k = A.shape[0], table.shape[0], vote_grid.shape[0]
        out = np.empty((n, 2))
        frozen_out = np.empty(n, np.bool_)
        for i in numba.prange(n):
            lam = Lam[i]
            Ai = A[i] * vote_grid
            w, S, P = np.full(k, 1.0 / k), np.ones(k), np.zeros((k, 2))
            pr, Sn, wn = np.empty((k, 2)), np.empty(k), np.empty(k)
            q0_, q1_, qd0, qd1 = q0[0], q0[1], 0.0, 0.0
            ei0 = ei1 = rp0 = rp1 = fp0 = fp1 = rq0 = rq1 = fq0 = fq1 = num = den = sq0 = sq1 = 0.0
            n_eval = 0
            frozen = False
            for c in range(cycles):
                e0, e1 = table[c, 0, 0] - q0_, table[c, 1, 0] - q1_
                ed0, ed1 = table[c, 0, 1] - qd0, table[c, 1, 1] - qd1
                rd0 = table[c, 0, 2] + lam**3 * ei0 + 3 * lam**2 * e0 + 3 * lam * ed0
                rd1 = table[c, 1, 2] + lam**3 * ei1 + 3 * lam**2 * e1 + 3 * lam * ed1
                h0, h1 = fp0 - rd0, fp1 - rd1
                s = math.sqrt(h0 * h0 + h1 * h1)
                dr0, dr1, df0, df1 = rp0 - rq0, rp1 - rq1, fp0 - fq0, fp1 - fq1
                num_n, den_n = bv * num + (df0 * dr0 + df1 * dr1), bv * den + (dr0 * dr0 + dr1 * dr1)
                gamma = max(num_n, 0.0) / den_n if den_n > TINY else 1.0
                tot, r0, r1, Aw = 0.0, 0.0, 0.0, 0.0
                for j in range(k):
                    sc = Ai[j] * (1.0 / (1.0 + Ai[j] * s))
                    bt = B * sc * s
                    pr[j, 0] = (1.0 + bt) * rp0 + B * K * sc * h0
                    pr[j, 1] = (1.0 + bt) * rp1 + B * K * sc * h1
                    er0 = fp0 + gamma * (P[j, 0] - rp0) - rd0
                    er1 = fp1 + gamma * (P[j, 1] - rp1) - rd1
                    Sn[j] = bv * S[j] + (1.0 - bv) * (er0 * er0 + er1 * er1)
                    wn[j] = 1.0 / (Sn[j] + TINY / EPS)
                    tot += wn[j]
                for j in range(k):
                    wn[j] /= tot
                    r0 += wn[j] * pr[j, 0]
                    r1 += wn[j] * pr[j, 1]
                    Aw += wn[j] * Ai[j]
                if c * DT < adapt_on:
                    r0, r1 = rd0, rd1
                s1, s2 = (q0_ - L1h) ** 5, (q1_ - q0_ - L2h) ** 5
                u0 = m1h * (r0 - gh) + k1h * s1 - k2h * s2 + b1h * qd0
                u1 = m2h * (r1 - gh) + k2h * s2 + b2h * qd1
                c1, c2 = (q0_ - L1) ** 3, (q1_ - q0_ - L2) ** 3
                a0 = g + (u0 - k1 * c1 + k2 * c2 - b1 * qd0) / m1
                a1 = g + (u1 - k2 * c2 - b2 * qd1) / m2
                n0, n1, nd0, nd1 = q0_ + DT * qd0, q1_ + DT * qd1, qd0 + DT * a0, qd1 + DT * a1
                xmax = max(abs(n0), abs(n1), abs(nd0), abs(nd1))
                ok = (
                    math.isfinite(n0)
                    and math.isfinite(n1)
                    and math.isfinite(nd0)
                    and math.isfinite(nd1)
                    and xmax <= bound
                    and math.isfinite(u0)
                    and math.isfinite(u1)
                    and max(abs(u0), abs(u1)) <= bound
                    and math.isfinite(r0)
                    and math.isfinite(r1)
                    and math.isfinite(Aw)
                )
                frozen = frozen or not ok
                if not frozen:
                    q0_, q1_, qd0, qd1 = n0, n1, nd0, nd1
                    ei0, ei1 = ei0 + DT * e0, ei1 + DT * e1
                    rq0, rq1, fq0, fq1 = rp0, rp1, fp0, fp1
                    rp0, rp1, fp0, fp1 = r0, r1, a0, a1
                    num, den = num_n, den_n
                    for j in range(k):
                        w[j], S[j], P[j, 0], P[j, 1] = wn[j], Sn[j], pr[j, 0], pr[j, 1]
                    if c >= transient:
                        sq0 += e0 * e0
                        sq1 += e1 * e1
                        n_eval += 1
            out[i, 0] = math.sqrt(sq0 / max(n_eval, 1))
            out[i, 1] = math.sqrt(sq1 / max(n_eval, 1))
            frozen_out[i] = frozen
        return out, frozen_out

    return run


def loop_inputs(res, lean):
    """Arguments shared by both loops: parameters, vote grid, initial positions, divergence bound."""
    return (res.base, np.asarray(lean.vote_grid, float), np.asarray(lean.plant.q0, float), float(lean.bound))


def numba_params(base):
    return np.array([base[k] for k in PLANT + LOOP])


def main(argv=None):
    args = parse(__doc__, argv)
    A, Lam = grid_axes(args.points, A_LOG10, LAM)
    res, lean, grid, table, flat_A, flat_L = setup("springs2dof.yaml", args.cycles, A, Lam)
    base, vg, q0, bound = loop_inputs(res, lean)
    prm = numba_params(base)
    if args.check:
        return check(res, lean, grid, table, flat_A, flat_L)
    measure(
        "springs",
        args,
        lean,
        grid,
        lambda: numpy_loop(base, flat_A, flat_L, table, lean.transient, vg, q0, bound),
        numba_loop_fn,
        (flat_A, flat_L, table, lean.transient, prm, vg, q0, bound),
        (flat_A[:4], flat_L[:4], table[:10], 5, prm, vg, q0, bound),
    )


def check(res, lean, grid, table, flat_A, flat_L):
    out, _, _ = run_jax(lean, grid)
    jax_tr = out["tracking_rms"].reshape(-1, 2)
    base, vg, q0, bound = loop_inputs(res, lean)
    tr_np, fr_np = numpy_loop(base, flat_A, flat_L, table, lean.transient, vg, q0, bound)
    tr_nb, fr_nb = numba_loop_fn()(flat_A, flat_L, table, lean.transient, numba_params(base), vg, q0, bound)
    frozen = out["frozen"].reshape(-1)
    print(f"diverged points: JAX {frozen.sum()}, NumPy {fr_np.sum()}, Numba {fr_nb.sum()} of {frozen.size}")
    # chaotic loop: the three agree to rounding for a few hundred cycles, statistically after that
    print_agreement(jax_tr, {"NumPy": tr_np.T, "Numba": tr_nb}, ~frozen & ~fr_np & ~fr_nb)


if __name__ == "__main__":
    main()
