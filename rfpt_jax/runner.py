"""Run a resolved config into an HDF5 result file (used by the CLI and by notebooks)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import jax
import numpy as np

from rfpt_jax.classify import REGIME_NAMES
from rfpt_jax.config import ResolvedConfig
from rfpt_jax.storage import ResultFile, package_version
from rfpt_jax.sweep import chunk_layout, field_specs, run_chunks


@dataclass
class SweepSummary:
    path: Path
    points: int
    shape: tuple
    axes: tuple
    seconds: float
    steps: int
    devices: int
    counts: dict = field(default_factory=dict)

    def text(self) -> str:
        grid = " x ".join(f"{a}[{n}]" for a, n in zip(self.axes, self.shape)) or "a single point"
        rate = self.points / self.seconds if self.seconds > 0 else float("inf")
        counts = ", ".join(f"{k} {v}" for k, v in self.counts.items())
        return (
            f"Swept {self.points} points ({grid}) x {self.steps} steps in {self.seconds:.2f} s "
            f"({rate:,.0f} points/s, {rate * self.steps:.3g} steps/s) on {self.devices} "
            f"{jax.devices()[0].platform} device(s). Regimes: {counts}. Results: {self.path}"
        )


def default_output(resolved: ResolvedConfig) -> Path:
    cfg = resolved.cfg
    return Path(cfg.output) if cfg.output else Path("sweeps") / f"{cfg.name}.h5"


def sweep_to_file(resolved: ResolvedConfig, out: Path, *, n_devices: Optional[int] = None,
                  progress: Optional[Callable[[int, int], Callable[[int], None]]] = None) -> SweepSummary:
    """Sweep the config's grid and write the result file chunk by chunk."""
    cfg = resolved.cfg
    dtype = np.dtype(cfg.run.dtype)
    from rfpt_jax.bifurcation import plan

    sp = plan(resolved)  # independent points, or continuation along run.continuation
    problem, grid, per = sp.problem, sp.grid, sp.per_point
    n_devices = n_devices or len(jax.devices())
    chunk, n_chunks = chunk_layout(grid.size, max(1, cfg.run.chunk // per), n_devices)
    specs = field_specs(resolved.problem(), grid.base, dtype)
    attrs = {
        "config": cfg.to_yaml(),
        "config_hash": cfg.hash(),
        "rfpt_jax_version": package_version(),
        "jax_version": jax.__version__,
        "dtype": cfg.run.dtype,
        "device_kind": jax.devices()[0].device_kind,
        "device_count": n_devices,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    counts = np.zeros(len(REGIME_NAMES), np.int64)
    t0 = time.perf_counter()
    rf = ResultFile(out, sp.file_axes, specs, n_chunks=n_chunks, chunk_size=chunk * per, attrs=attrs)
    try:
        tick = progress(grid.size, n_chunks) if progress else None

        def on_chunk(i, start, stop, res):
            res = {k: v.reshape(-1, *v.shape[2:]) for k, v in res.items()} if per > 1 else res
            rf.write(start * per, stop * per, res, i)
            counts[:] += np.bincount(res["regime"].astype(np.int64), minlength=len(counts))[: len(counts)]

        run_chunks(problem, grid, chunk=chunk, dtype=dtype, n_devices=n_devices, on_chunk=on_chunk, progress=tick)
        seconds = time.perf_counter() - t0
        rf.finish(wall_time_s=seconds)
    finally:
        rf.close()
    return SweepSummary(
        path=out, points=grid.size * per, shape=tuple(len(v) for v in sp.file_axes.values()),
        axes=tuple(sp.file_axes), seconds=seconds,
        steps=cfg.run.steps, devices=n_devices,
        counts={REGIME_NAMES[i]: int(c) for i, c in enumerate(counts)},
    )
