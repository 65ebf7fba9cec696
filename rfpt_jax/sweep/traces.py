"""Computing and writing the time series of selected grid points (``traces:`` in a closed-loop config) in the result file.

Layout: group ``traces``, one subgroup per entry (``traces/0``, ``traces/1``, ...) with attributes
``params`` (JSON of every parameter value of that point), ``grid_index`` (flat index) and the
axis values (nearest grid values), and one dataset per series of
:meth:`rfpt_jax.engine.closedloop.ClosedLoop.trace` (first axis ``cycle``); the baseline (non-adaptive)
run of the same point adds ``y_baseline``, ``r_des_baseline``, ``f_baseline``, ``u_exerted_baseline`` and
``frozen_baseline`` (after a divergence a run is frozen: its series hold the last valid state).
"""

from __future__ import annotations

import json

import jax
import numpy as np

BASELINE_KEYS = ("y", "r_des", "f", "u_exerted", "frozen")


def compute_trace(problem, params: dict[str, float], dtype=np.float64) -> dict[str, np.ndarray]:
    """Adaptive trace plus the baseline series of one parameter set, as NumPy arrays."""
    out = trace_run(problem, params, True, dtype)
    base = trace_run(problem, params, False, dtype)
    out.update({f"{k}_baseline": base[k] for k in BASELINE_KEYS})
    return out


def trace_run(problem, params: dict[str, float], adaptive: bool = True, dtype=np.float64) -> dict[str, np.ndarray]:
    """Every series of :meth:`ClosedLoop.trace` for one run (``adaptive=False``: the baseline in
    full, e.g. its recalculated forces), as NumPy arrays; compiled once per problem and mode and
    shared with :func:`compute_trace` and the stored traces."""
    p = {k: np.asarray(v, dtype) for k, v in params.items()}
    return {k: np.asarray(v) for k, v in _jit_trace(problem, adaptive)(p).items()}


_CACHE: dict = {}


def _jit_trace(problem, adaptive):
    key = (problem, adaptive)
    if key not in _CACHE:
        _CACHE[key] = jax.jit(lambda p: problem.trace(p, adaptive))
    return _CACHE[key]


def trace_points(traces, axes: dict[str, np.ndarray]) -> list[tuple[int, dict[str, float]]]:
    """Flat grid index and axis values of each ``traces:`` entry (nearest grid value per named
    axis, the first value of unnamed axes)."""
    shape = tuple(len(v) for v in axes.values())
    out = []
    for tr in traces:
        idx = [int(np.argmin(np.abs(np.asarray(v) - tr[k]))) if k in tr else 0 for k, v in axes.items()]
        flat = int(np.ravel_multi_index(idx, shape)) if shape else 0
        out.append((flat, {k: float(v[i]) for (k, v), i in zip(axes.items(), idx)}))
    return out


def write_traces(h5file, problem, grid, traces, dtype=np.float64) -> None:
    """Compute and write every ``traces:`` entry into the open result file ``h5file``."""
    if "traces" in h5file:  # a resumed sweep recomputes its traces
        del h5file["traces"]
    group = h5file.create_group("traces")
    pl = problem.plant
    group.attrs["outputs"] = json.dumps(list(pl.output_names))
    group.attrs["inputs"] = json.dumps(list(pl.input_names))
    for i, (flat, values) in enumerate(trace_points(traces, grid.axes)):
        params = {k: float(v[0]) for k, v in grid.params(flat, 1, np.float64).items()}
        series = compute_trace(problem, params, dtype)
        g = group.create_group(str(i))
        g.attrs["params"] = json.dumps(params)
        g.attrs["grid_index"] = flat
        for k, v in values.items():
            g.attrs[k] = v
        for k, v in series.items():  # type: ignore[assignment]
            g.create_dataset(k, data=v, compression="lzf" if v.size > 4096 else None)  # type: ignore[attr-defined]
    h5file.flush()
