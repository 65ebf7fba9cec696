"""Shared helpers of the benchmark scripts: one measurement per process, reported as a JSON line."""

from __future__ import annotations

import json
import os
import resource
import time


def set_devices(n: int) -> None:
    """Ask for ``n`` JAX CPU devices; must run before JAX is initialised."""
    import jax

    jax.config.update("jax_num_cpu_devices", int(n))


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


class Clock:
    """Wall and process CPU time of a block (``cpu_per_wall``: cores kept busy)."""

    def __enter__(self):
        self.t0, self.c0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.t0
        self.cpu_per_wall = (time.process_time() - self.c0) / max(self.wall, 1e-12)


def report(**fields) -> None:
    """Print ``RESULT {json}`` (read by ``run_all.py``) with the peak RSS of this process."""
    fields.setdefault("peak_rss_mb", round(peak_rss_mb(), 1))
    fields.setdefault("cores", os.cpu_count())
    print("RESULT " + json.dumps(fields), flush=True)
