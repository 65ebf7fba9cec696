"""Benchmark: affine-map sweep (thesis 4.1) with rfpt-jax vs a plain NumPy vectorised loop.

    python benchmarks/bench_affine.py [--points 1000000] [--steps 2000] [--tail 128] [--devices N]

Both iterate the SISO map (2.1) with the P-type desired response on the same grid of
(A_c, K_c) values. rfpt-jax runs its full sweep engine (chunked, sharded over all CPU devices,
with divergence masking, alternation score, Lyapunov tangent over the tail and period window);
NumPy only iterates the map. Compile time is measured separately (first chunk on a warm-up
grid of the same chunk shape). Prints steps per second for each and their ratio.
"""

from __future__ import annotations

import argparse
import os
import time


def parse():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--tail", type=int, default=128)
    ap.add_argument("--chunk", type=int, default=65536)
    ap.add_argument("--devices", type=int, default=os.cpu_count())
    ap.add_argument("--numpy-steps", type=int, default=200, help="NumPy steps to time (rate is per step)")
    ap.add_argument("--dtype", default="float64", choices=["float64", "float32"])
    return ap.parse_args()


def grid_axes(points):
    import numpy as np

    n_k = 100
    n_a = max(1, points // n_k)
    return {"A_c": np.logspace(-2, 1, n_a), "K_c": np.linspace(-20, -2, n_k)}


def numpy_sweep(A, K, steps, dtype, r0=-10.0, a=1.0, b=1.0, r_nom=5.0, Lam=0.9, B=1.0):
    """Plain NumPy vectorised iteration of (2.1) with r_des = r_nom + Lam (r_nom - f)."""
    import numpy as np

    r = np.full(A.shape, r0, dtype)
    A, K = A.astype(dtype), K.astype(dtype)
    for _ in range(steps):
        f = a * r + b
        h = f - (r_nom + Lam * (r_nom - f))
        x = A * h
        r = (r + K) * (1.0 + B * x / (1.0 + np.abs(x))) - K
    return r


def numba_sweep_fn():
    """A Numba ``prange`` loop over points of the same iteration (None when numba is missing)."""
    try:
        import numba
    except ImportError:
        return None

    @numba.njit(parallel=True, cache=False)
    def run(A, K, steps, r0, a, b, r_nom, Lam, B):
        out = np.empty_like(A)
        for i in numba.prange(A.shape[0]):
            r = r0
            Ai, Ki = A[i], K[i]
            for _ in range(steps):
                f = a * r + b
                h = f - (r_nom + Lam * (r_nom - f))
                x = Ai * h
                r = (r + Ki) * (1.0 + B * x / (1.0 + abs(x))) - Ki
            out[i] = r
        return out

    import numpy as np

    return run


def main():
    args = parse()
    import jax

    jax.config.update("jax_num_cpu_devices", args.devices)
    import numpy as np

    import rfpt_jax  # noqa: F401
    from rfpt_jax.config import parse_config
    from rfpt_jax.sweep import Grid, chunk_layout, run_chunks

    axes = grid_axes(args.points)
    raw = {
        "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0},
        "controller": {"variant": "siso", "sigmoid": "rational", "K_c": -6.0, "B_c": 1.0, "A_c": 0.2, "Lam": 0.9},
        "run": {"steps": args.steps, "tail": args.tail, "chunk": args.chunk, "dtype": args.dtype},
    }
    resolved = parse_config(raw)
    problem = resolved.problem()
    dtype = np.dtype(args.dtype)
    n_dev = len(jax.devices())
    grid = Grid(axes, resolved.base)
    chunk, n_chunks = chunk_layout(grid.size, args.chunk, n_dev)
    counts = np.zeros(6, np.int64)

    def sink(i, start, stop, res):
        counts[:] += np.bincount(res["regime"].astype(np.int64), minlength=6)[:6]

    warm = Grid({"A_c": np.full(chunk, 0.3)}, resolved.base)
    t0 = time.perf_counter()
    run_chunks(problem, warm, chunk=chunk, dtype=dtype, n_devices=n_dev, on_chunk=lambda *a: None)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_chunks(problem, warm, chunk=chunk, dtype=dtype, n_devices=n_dev, on_chunk=lambda *a: None)
    t_chunk = time.perf_counter() - t0
    compile_s = t_first - t_chunk

    t0, c0 = time.perf_counter(), time.process_time()
    run_chunks(problem, grid, chunk=chunk, dtype=dtype, n_devices=n_dev, on_chunk=sink)
    t_jax = time.perf_counter() - t0
    cores_busy = (time.process_time() - c0) / t_jax
    jax_rate = grid.size * args.steps / t_jax

    A, K = np.meshgrid(axes["A_c"], axes["K_c"], indexing="ij")
    t0 = time.perf_counter()
    numpy_sweep(A.ravel(), K.ravel(), args.numpy_steps, dtype)
    t_np = time.perf_counter() - t0
    np_rate = grid.size * args.numpy_steps / t_np

    nb = numba_sweep_fn()
    nb_rate = None
    if nb is not None:
        a1, k1 = A.ravel().astype(dtype), K.ravel().astype(dtype)
        nb(a1[:64], k1[:64], 10, -10.0, 1.0, 1.0, 5.0, 0.9, 1.0)  # compile
        t0 = time.perf_counter()
        nb(a1, k1, args.steps, -10.0, 1.0, 1.0, 5.0, 0.9, 1.0)
        t_nb = time.perf_counter() - t0
        nb_rate = grid.size * args.steps / t_nb

    print(f"grid {grid.size} points x {args.steps} steps, tail {args.tail}, {args.dtype}, "
          f"{n_dev} {jax.devices()[0].platform} device(s), chunk {chunk} x {n_chunks}")
    print(f"rfpt-jax : {t_jax:8.2f} s  {jax_rate:10.3g} steps/s  (compile {compile_s:.2f} s, excluded; cpu/wall {cores_busy:.2f})")
    print(f"numpy    : {t_np:8.2f} s  {np_rate:10.3g} steps/s  ({args.numpy_steps} steps timed)")
    if nb_rate is not None:
        import numba

        print(f"numba    : {t_nb:8.2f} s  {nb_rate:10.3g} steps/s  (prange, {numba.get_num_threads()} threads)")
    print(f"ratio    : {jax_rate / np_rate:.2f}x NumPy" + (f", {jax_rate / nb_rate:.2f}x Numba" if nb_rate else ""))
    print("regimes  :", dict(zip(["monotone", "precursor", "periodic", "chaotic", "divergent", "spurious"], counts.tolist())))


if __name__ == "__main__":
    main()
