"""Closed-loop cycles per second: the JAX engine vs a plain NumPy vectorised loop (TORA).

Both run the same loop of ``configs/tora.yaml`` (MRAC with the reference model (4.4), MIMO RFPT
(2.3) with x/(1+|x|), PID kinematic block, precursor tuning rule (4.5), one Euler step per 1 ms
cycle, tracking-error accumulators) over a grid of points that differ in ``A_c`` and ``Lam``.
The JAX side is the engine's own rollout (no Lyapunov tangent, no baseline run), vmapped and
sharded over 2 CPU devices by the sweep driver; the NumPy side is written out below.

    python benchmarks/bench_tora.py [--points 10000] [--cycles 5000] [--devices 2]
"""

import argparse
import os
import sys
import time
from dataclasses import dataclass

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--points", type=int, default=10000)
ap.add_argument("--cycles", type=int, default=5000)
ap.add_argument("--devices", type=int, default=2)
ap.add_argument("--skip-numpy", action="store_true")
ap.add_argument("--fixed", action="store_true", help="fixed A_c (v_plus = 0): smooth runs, exact agreement check")
args = ap.parse_args()
os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={args.devices}")

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from rfpt_jax.closedloop import ClosedLoop  # noqa: E402
from rfpt_jax.config import load_config  # noqa: E402
from rfpt_jax.sweep import Grid, sweep_to_arrays  # noqa: E402

CFG = os.path.join(os.path.dirname(__file__), "..", "configs", "tora.yaml")


@dataclass(frozen=True)
class Lean(ClosedLoop):
    """The adaptive rollout only: what the NumPy loop below computes."""

    def point(self, params):
        dtype = jnp.asarray(params["A_c"]).dtype
        p = {k: jnp.asarray(v, dtype) for k, v in params.items()}
        s, acc, *_ = self._rollout(p, dtype, adaptive=True, tangent=False)
        return {"tracking_rms": jnp.sqrt(acc.sq_track / jnp.maximum(acc.n_eval, 1)), "frozen": acc.frozen}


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


def main():
    res = load_config(CFG, [f"simulation.duration={args.cycles * 1e-3}", "simulation.transient=0.5", "traces=[]",
                            "grid={}"] + (["tuning.v_plus=0.0"] if args.fixed else []))
    full = res.problem()
    lean = Lean(**full.__dict__)
    side = int(np.ceil(np.sqrt(args.points)))
    A = np.logspace(-6, -4, side)
    Lam = np.linspace(5.0, 20.0, int(np.ceil(args.points / side)))
    grid = Grid({"A_c": A, "Lam": Lam}, res.base)
    n_pts = grid.size
    print(f"{n_pts} points x {args.cycles} cycles, {len(jax.devices())} CPU device(s)")
    small = Grid({"A_c": A[:2], "Lam": Lam[:1]}, res.base)  # compile once (same chunk shape below)
    t0 = time.perf_counter()
    sweep_to_arrays(lean, small, chunk=n_pts)
    t_compile = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = sweep_to_arrays(lean, grid, chunk=n_pts)
    t_jax = time.perf_counter() - t0
    rate_jax = n_pts * args.cycles / t_jax
    print(f"JAX   : {t_jax:7.2f} s  {rate_jax:.3g} point-cycles/s  (first call incl. compile {t_compile:.2f} s)")
    if args.skip_numpy:
        return
    YN = np.stack([np.stack(s.derivatives(jnp.asarray(0.0), 2)) for s in full.nominal.specs])  # warm
    nominal_fn = jax.jit(lambda t: full.nominal.derivatives(t, 2))
    cycles = args.cycles
    table = np.asarray(jax.vmap(nominal_fn)(jnp.arange(cycles) * 1e-3))  # precomputed: not counted
    flatA = np.repeat(A, len(Lam))
    flatL = np.tile(Lam, len(A))
    t0 = time.perf_counter()
    tr_np, A_np = numpy_loop(res.base, flatA, flatL, cycles, lambda t: table[int(round(t / 1e-3))], lean.transient)
    t_np = time.perf_counter() - t0
    rate_np = n_pts * cycles / t_np
    print(f"NumPy : {t_np:7.2f} s  {rate_np:.3g} point-cycles/s")
    print(f"speed-up JAX / NumPy: {rate_jax / rate_np:.2f}x")
    jax_tr = out["tracking_rms"].reshape(-1, 2)
    ok = ~out["frozen"].reshape(-1) & (flatA <= 1e-4)
    rel = np.max(np.abs(jax_tr[ok] - tr_np.T[ok]) / (np.abs(tr_np.T[ok]) + 1e-12), axis=1)
    # points whose tuned A_c reaches the precursor edge chatter intermittently: their trajectories
    # separate at the last bit (FMA contraction), so compare the bulk, not the worst point
    print(f"agreement on {ok.sum()} points: tracking RMS relative difference median {np.median(rel):.1e}, "
          f"99th percentile {np.percentile(rel, 99):.1e}, max {rel.max():.1e}")
    del YN


if __name__ == "__main__":
    main()
