"""Closed-loop cycles per second (TORA): the JAX engine vs plain NumPy vs a Numba ``prange`` loop.

All run the same loop of ``configs/tora.yaml`` (MRAC with the reference model (4.4), MIMO RFPT
(2.3) with x/(1+|x|), PID kinematic block, precursor tuning rule (4.5), one Euler step per 1 ms
cycle, tracking-error accumulators) over a grid of points that differ in ``A_c`` and ``Lam``
(shared machinery: ``benchmarks/_closedloop.py``).

    python benchmarks/bench_tora.py --engine jax|numpy|numba [--points 10000] [--cycles 5000] [--devices 2]
    python benchmarks/bench_tora.py --check [--fixed]      # agreement of the three on a small grid

One measurement per process (``RESULT {json}`` line with peak RSS); ``benchmarks/run_all.py``
runs them all.
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _closedloop import grid_axes, measure, parse, print_agreement, run_jax, setup  # noqa: E402

DT = 1e-3
EXTRA = [(("--fixed",), dict(action="store_true", help="fixed A_c (v_plus = 0): smooth runs, exact agreement check"))]


def numpy_loop(base, A, Lam, cycles, nominal, transient):
    """The same closed loop in plain vectorised NumPy (float64), one array element per point."""
    n = A.shape[0]
    m, M, L, Th, g = base["m"], base["M"], base["L"], base["Theta"], base["g"]
    mref, Mref, Thref = base["m_ref"], base["M_ref"], base["Theta_ref"]
    K, B, dt = base["K_c"], base["B_c"], 1e-3
    vp, cv, Fthr, beta = base["v_plus"], base["c_v"], base["F_thr"], base["beta"]
    lo, hi = base["A_c_min_ratio"] * A, base["A_c_max_ratio"] * A
    q, qd = np.zeros((3, n)), np.zeros((3, n))
    eint, rp, fp = np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n))
    Ac, Fh, zp, dzp = A.copy(), np.zeros(n), np.zeros((2, n)), np.zeros((2, n))
    sq = np.zeros((2, n))
    frozen = np.zeros(n, bool)
    mL = m * L
    for k in range(cycles):
        t = k * dt
        YN = nominal(t)  # (2, 3): q2, q3 nominal and derivatives (the same for every point)
        y, yd = q[1:], qd[1:]
        e, ed = YN[:, :1] - y, YN[:, 1:2] - yd
        rdes = YN[:, 2:3] + Lam**3 * eint + 3 * Lam**2 * e + 3 * Lam * ed
        if t >= base["adapt_on"]:
            h = fp - rdes
            s = np.sqrt(h[0] ** 2 + h[1] ** 2)
            scale = Ac / (1.0 + Ac * s)  # sig(A s)/s for x/(1+|x|)
            bt = B * scale * s
            r = (1.0 + bt) * rp + B * K * scale * h
            on = True
        else:
            r, on = rdes, False
        u1, u2 = -(Mref + mref) * r[1], Thref * r[0]
        sn, cs = np.sin(q[0]), np.cos(q[0])
        b1, b3 = u1 + mL * g * sn, mL * sn * qd[0] ** 2
        inv = 1.0 / (mL * L * (M + m * sn * sn))
        d12 = b1 - u2
        a1 = ((m + M) * d12 - mL * cs * b3) * inv
        a3 = (mL * L * b3 - mL * cs * d12) * inv
        a2 = u2 / Th - a1
        acc = np.stack([a1, a2, a3])
        qn, qdn = q + dt * qd, qd + dt * acc
        f = acc[1:]
        z = np.stack([u1, u2])
        dz = z - zp
        F = dz[0] * dzp[0] + dz[1] * dzp[1]
        Fh = beta * Fh + (1 - beta) * F  # the observer runs from the start, A_c moves once adaptivity is on
        if on:
            up = (Fh - Fthr >= 0) & (Ac < hi)
            Ac = np.clip(Ac + dt * np.where(up, vp, -cv * vp), lo, hi)
        zp, dzp = z, dz
        eint = eint + dt * e
        bad = ~np.isfinite(qn).all(0) | (np.abs(qn[0]) >= 1.4)
        frozen |= bad
        keep = ~frozen
        q, qd = np.where(keep, qn, q), np.where(keep, qdn, qd)
        rp, fp = np.where(keep, r, rp), np.where(keep, f, fp)
        if k >= transient:
            sq += np.where(keep, e * e, 0.0)
    return np.sqrt(sq / max(cycles - transient, 1)), Ac


def numba_loop_fn():
    """The same loop as :func:`numpy_loop`, one point per ``prange`` iteration, scalars only."""
    import math

    import numba

    @numba.njit(parallel=True)
    def run(A, Lam, table, transient, prm):
        m, M, L, g, mref, Mref, Thref, K, B, vp, cv, Fthr, beta, lo_r, hi_r, adapt_on, Th = prm
        n, cycles = A.shape[0], table.shape[0]
        out = np.empty((n, 2))
        out_A = np.empty(n)
        mL = m * L
        for i in numba.prange(n):
            lam, Ac = Lam[i], A[i]
            lo, hi = lo_r * Ac, hi_r * Ac
            q0 = q1 = q2 = qd0 = qd1 = qd2 = 0.0
            ei0 = ei1 = rp0 = rp1 = fp0 = fp1 = 0.0
            Fh = zp0 = zp1 = dzp0 = dzp1 = sq0 = sq1 = 0.0
            frozen = False
            for k in range(cycles):
                t = k * DT
                e0, e1 = table[k, 0, 0] - q1, table[k, 1, 0] - q2
                ed0, ed1 = table[k, 0, 1] - qd1, table[k, 1, 1] - qd2
                rd0 = table[k, 0, 2] + lam**3 * ei0 + 3 * lam**2 * e0 + 3 * lam * ed0
                rd1 = table[k, 1, 2] + lam**3 * ei1 + 3 * lam**2 * e1 + 3 * lam * ed1
                on = t >= adapt_on
                if on:
                    h0, h1 = fp0 - rd0, fp1 - rd1
                    sh = math.sqrt(h0 * h0 + h1 * h1)
                    scale = Ac / (1.0 + Ac * sh)
                    bt = B * scale * sh
                    r0, r1 = (1.0 + bt) * rp0 + B * K * scale * h0, (1.0 + bt) * rp1 + B * K * scale * h1
                else:
                    r0, r1 = rd0, rd1
                u1, u2 = -(Mref + mref) * r1, Thref * r0
                sn, cs = math.sin(q0), math.cos(q0)
                b1, b3 = u1 + mL * g * sn, mL * sn * qd0 * qd0
                inv = 1.0 / (mL * L * (M + m * sn * sn))
                d12 = b1 - u2
                a1 = ((m + M) * d12 - mL * cs * b3) * inv
                a3 = (mL * L * b3 - mL * cs * d12) * inv
                a2 = u2 / Th - a1
                nq0, nq1, nq2 = q0 + DT * qd0, q1 + DT * qd1, q2 + DT * qd2
                nqd0, nqd1, nqd2 = qd0 + DT * a1, qd1 + DT * a2, qd2 + DT * a3
                dz0, dz1 = u1 - zp0, u2 - zp1
                F = dz0 * dzp0 + dz1 * dzp1
                Fh = beta * Fh + (1 - beta) * F
                if on:
                    up = (Fh - Fthr >= 0) and (Ac < hi)
                    Ac = min(max(Ac + DT * (vp if up else -cv * vp), lo), hi)
                zp0, zp1, dzp0, dzp1 = u1, u2, dz0, dz1
                ei0, ei1 = ei0 + DT * e0, ei1 + DT * e1
                fin = (
                    math.isfinite(nq0)
                    and math.isfinite(nq1)
                    and math.isfinite(nq2)
                    and math.isfinite(nqd0)
                    and math.isfinite(nqd1)
                    and math.isfinite(nqd2)
                )
                frozen = frozen or not fin or abs(nq0) >= 1.4
                if not frozen:
                    q0, q1, q2, qd0, qd1, qd2 = nq0, nq1, nq2, nqd0, nqd1, nqd2
                    rp0, rp1, fp0, fp1 = r0, r1, a2, a3
                    if k >= transient:
                        sq0 += e0 * e0
                        sq1 += e1 * e1
            out[i, 0] = math.sqrt(sq0 / max(cycles - transient, 1))
            out[i, 1] = math.sqrt(sq1 / max(cycles - transient, 1))
            out_A[i] = Ac
        return out, out_A

    return run


def numba_params(b):
    keys = (
        "m",
        "M",
        "L",
        "g",
        "m_ref",
        "M_ref",
        "Theta_ref",
        "K_c",
        "B_c",
        "v_plus",
        "c_v",
        "F_thr",
        "beta",
        "A_c_min_ratio",
        "A_c_max_ratio",
        "adapt_on",
        "Theta",
    )
    return np.array([b[k] for k in keys])


def main(argv=None):
    args = parse(__doc__, argv, EXTRA)
    A, Lam = grid_axes(args.points, (-6, -4), (5.0, 20.0))
    res, lean, grid, table, flat_A, flat_L = setup(
        "tora.yaml", args.cycles, A, Lam, ["tuning.v_plus=0.0"] if args.fixed else []
    )
    base, prm = res.base, numba_params(res.base)
    if args.check:
        return check(base, lean, grid, table, flat_A, flat_L)
    measure(
        "tora",
        args,
        lean,
        grid,
        lambda: numpy_loop(base, flat_A, flat_L, args.cycles, lambda t: table[int(round(t / DT))], lean.transient),
        numba_loop_fn,
        (flat_A, flat_L, table, lean.transient, prm),
        (flat_A[:4], flat_L[:4], table[:10], 5, prm),
    )


def check(base, lean, grid, table, flat_A, flat_L):
    out, _, _ = run_jax(lean, grid)
    jax_tr = out["tracking_rms"].reshape(-1, 2)
    ok = ~out["frozen"].reshape(-1) & (flat_A <= 1e-4)
    cycles = table.shape[0]
    tr_np, _ = numpy_loop(base, flat_A, flat_L, cycles, lambda t: table[int(round(t / DT))], lean.transient)
    tr_nb, _ = numba_loop_fn()(flat_A, flat_L, table, lean.transient, numba_params(base))
    # points whose tuned A_c reaches the precursor edge chatter intermittently: their trajectories
    # separate at the last bit (FMA contraction), so compare the bulk, not the worst point
    print_agreement(jax_tr, {"NumPy": tr_np.T, "Numba": tr_nb}, ok)


if __name__ == "__main__":
    main()
