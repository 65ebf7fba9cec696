"""Computing and writing the time series of selected grid points (``traces:`` in a closed-loop config) in the result file.

Layout: group ``traces``, one subgroup per entry (``traces/0``, ``traces/1``, ...) with attributes
``params`` (JSON of every parameter value of that point), ``grid_index`` (flat index) and the
axis values (nearest grid values), and one dataset per series of
:meth:`rfpt_jax.engine.closedloop.ClosedLoop.trace` (first axis ``cycle``); the baseline (non-adaptive)
run of the same point adds ``y_baseline``, ``r_des_baseline``, ``f_baseline``, ``u_exerted_baseline`` and
``frozen_baseline`` (after a divergence a run is frozen: its series hold the last valid state).
Each group is a netCDF group (``xarray.open_dataset(path, engine="h5netcdf", group="traces/0")``):
``t`` is its time dimension (with units), the components are dimensions ``output``, ``input`` and
``state_component`` holding the plant's names, every series has ``long_name`` and, where single
valued, ``units``; the group ``traces`` lists the units per output, response and input
(``output_units``, ``response_units``, ``input_units``, JSON) and ``time_units``.
"""

from __future__ import annotations

import functools
import json
from typing import Optional

import h5py
import jax
import numpy as np

from rfpt_jax.io import cf

BASELINE_KEYS = ("y", "r_des", "f", "u_exerted", "frozen")


def compute_trace(problem, params: dict[str, float], dtype=np.float64) -> dict[str, np.ndarray]:
    """Adaptive trace plus the baseline series of one parameter set, as NumPy arrays."""
    both = _both_runs(problem, params, dtype)
    out = {k: v[0] for k, v in both.items()}
    out.update({f"{k}_baseline": both[k][1] for k in BASELINE_KEYS})
    return out


def trace_run(problem, params: dict[str, float], adaptive: bool = True, dtype=np.float64) -> dict[str, np.ndarray]:
    """Every series of :meth:`ClosedLoop.trace` for one run (``adaptive=False``: the baseline in
    full, e.g. its recalculated forces), as NumPy arrays; from the one program per problem that
    computes both runs (:func:`trace_program`), shared with :func:`compute_trace` and the stored
    traces."""
    return {k: v[0 if adaptive else 1] for k, v in _both_runs(problem, params, dtype).items()}


def _both_runs(problem, params, dtype) -> dict[str, np.ndarray]:
    p = {k: np.asarray(v, dtype) for k, v in params.items()}
    return {k: np.asarray(v) for k, v in trace_program(problem)(p).items()}


@functools.lru_cache(maxsize=16)
def trace_program(problem):
    """``params -> series`` of the adaptive run and the baseline stacked on a leading axis of two:
    one compiled program (the run is a traced flag, :meth:`ClosedLoop.cycle`)."""
    return jax.jit(lambda p: jax.vmap(lambda adaptive: problem.trace(p, adaptive))(jax.numpy.array([True, False])))


def compile_trace_program(problem, names, dtype) -> None:
    """Compile :func:`trace_program` for parameters ``names`` ahead of the first trace (so it can
    compile while the sweep's programs compile)."""
    trace_program(problem).lower({k: jax.ShapeDtypeStruct((), dtype) for k in names}).compile()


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
    model = problem.parts.model  # the plant's adapter: names, orders, units resolved once
    units = cf.plant_units(model)
    group.attrs["outputs"] = json.dumps(list(model.plant.output_names))
    group.attrs["inputs"] = json.dumps(list(model.plant.input_names))
    for k, v in cf.units_json(units).items():
        group.attrs[k] = v
    for i, (flat, values) in enumerate(trace_points(traces, grid.axes)):
        params = {k: float(v[0]) for k, v in grid.params(flat, 1, np.float64).items()}
        series = compute_trace(problem, params, dtype)
        g = group.create_group(str(i))
        g.attrs["params"] = json.dumps(params)
        g.attrs["grid_index"] = flat
        for k, v in values.items():
            g.attrs[k] = v
        write_series(g, series, model, units)
    h5file.flush()


def write_series(group, series: dict[str, np.ndarray], model, units) -> None:
    """The series of one trace as netCDF variables: dimension ``t`` (the time, a dimension scale
    with units), ``output`` / ``input`` / ``state_component`` labelled by the plant's names, CF
    ``long_name`` and ``units`` on every series."""
    n = len(series["t"])
    labels = {
        "output": list(model.plant.output_names),
        "input": list(model.plant.input_names),
        "state_component": list(model.state_names),
    }
    for k, v in series.items():
        group.create_dataset(k, data=v, compression="lzf" if v.size > 4096 else None)
    group["t"].make_scale("t")
    for dim, names in labels.items():
        group.create_dataset(dim, data=np.array(names, dtype=object), dtype=h5py.string_dtype()).make_scale(dim)
        group[dim].attrs["long_name"] = {"output": "controlled output", "input": "input"}.get(dim, "state component")
    for k, v in series.items():
        ds = group[k]
        cf.write_attributes(ds, cf.variable_attributes(k, units, cf.SERIES))
        if k == "t":
            continue
        if v.ndim >= 1 and v.shape[0] == n:
            ds.dims[0].attach_scale(group["t"])
        for axis in range(1, v.ndim):
            dim = _dimension(k, v.shape[axis], labels)
            if dim is None:
                name = f"{k}_dim{axis}"
                group.create_dataset(name, data=np.arange(v.shape[axis], dtype=np.int32)).make_scale(name)
                dim = name
            ds.dims[axis].attach_scale(group[dim])


def _dimension(key: str, size: int, labels: dict) -> Optional[str]:
    if key == "state":
        candidates = ["state_component"]
    elif key.startswith("u_"):
        candidates = ["input"]
    else:
        candidates = ["output"]
    return next((d for d in candidates if len(labels[d]) == size), None)
