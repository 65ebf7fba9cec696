"""What ``rfpt-sweep list``, ``rfpt-sweep info FILE`` and ``rfpt-sweep CONFIG --dry-run`` print."""

from __future__ import annotations

import re
import time
import warnings
from pathlib import Path

import numpy as np

SIGMOID_TEXT = {
    "rational": "x / (1 + |x|)",
    "tanh": "tanh(x)",
    "truncated": "truncated linear, thesis (5.1): x / eps clipped to [-1, 1]",
}
RULE_TEXT = {
    "fixed": "A_c constant (the controller's A_c)",
    "precursor": "precursor observer and forgetting integral, thesis 4.1.1.1, (4.5)",
    "emerging": "emerging-oscillation rule, thesis (4.9)",
    "voting": "weighted vote of a grid of A_c values, thesis Fig 2.1",
}
FORM_TEXT = {
    "pid": "PID prescription with (d/dt + Lam)^(rho+1) of the integrated error",
    "pd": "PD prescription with (d/dt + Lam)^rho",
    "p": "proportional prescription",
    "fractional": "PID with a fractional-order D term, thesis (3.26)",
}
_THESIS = re.compile(r"thesis (?:sections? )?(\d+(?:\.\d+)+(?:(?:, | and )\d+(?:\.\d+)+)*)")
_TICKS = re.compile(r"``([^`]*)``")
_CODES = re.compile(r"\s*\((?:[a-z]+ )?[A-Z]\d+(?:, [A-Z]\d+)*\)")  # bookkeeping codes such as "(X1, Y2)"


def _plain(text: str) -> str:
    """reST inline literals as plain text."""
    return _TICKS.sub(r"\1", text or "").strip()


def _first_line(doc: str) -> str:
    text = _plain((doc or "").strip().split("\n\n")[0])
    return " ".join(_CODES.sub("", text).split())


def plant_rows():
    """``(name, thesis sections, loop, [(param, default, units, description)])`` per registered plant."""
    from rfpt_jax.io.cf import parameter_descriptions
    from rfpt_jax.plants.registry import PLANTS

    rows = []
    for name, module in PLANTS.items():
        doc = module.__doc__ or ""
        sections = ", ".join(dict.fromkeys(_THESIS.findall(doc.split("\n\n")[0].replace("\n", " ")))) or "-"
        described = parameter_descriptions(module.Config)
        params = []
        for field, info in module.Config.model_fields.items():
            default = info.default
            if field in ("name", "module") or not isinstance(default, (int, float)) or isinstance(default, bool):
                continue
            long_name, unit = described.get(field, (field, None))
            params.append((field, default, unit or "", "" if long_name == field else long_name))
        rows.append((name, sections, "open loop" if name == "affine" else "closed loop", params))
    return rows


def list_text() -> str:
    """Plants, map variants, sigmoids, tuning rules and kinematic forms, as plain text."""
    from rfpt_jax.controllers.kinematics import FORMS
    from rfpt_jax.controllers.maps import MAPS
    from rfpt_jax.controllers.sigmoids import SIGMOIDS
    from rfpt_jax.controllers.tuning import RULES

    out = ["Plants (plant.name; parameters: default [units]):"]
    for name, sections, loop, params in plant_rows():
        out.append(f"  {name:<17} thesis {sections}; {loop}")
        for field, default, unit, text in params:
            unit = f" [{unit}]" if unit else ""
            out.append(f"      {field} = {default:g}{unit}" + (f"  {text}" if text else ""))
    out.append("Your own (a Python file next to the config; see examples/):")
    out.append(
        "  plant: {module: FILE.py, ...}  a plant (Config, build) or a static response function (Config, response(r, p))"
    )
    out.append("  map: {module: FILE.py, ...}    a map x' = F(x, p) iterated as written (Config with x0, step(x, p))")
    out.append("Map variants (controller.variant):")
    out += [f"  {k:<17} {_first_line(f.__doc__)}" for k, f in MAPS.items()]
    out.append("Sigmoids (controller.sigmoid):")
    out += [f"  {k:<17} {SIGMOID_TEXT.get(k, '')}" for k in SIGMOIDS]
    out.append("Tuning rules (tuning.rule, closed loop):")
    out += [f"  {k:<17} {RULE_TEXT.get(k, '')}" for k in RULES]
    out.append("Kinematic forms (kinematics.form, closed loop):")
    out += [f"  {k:<17} {FORM_TEXT.get(k, '')}" for k in FORMS]
    return "\n".join(out + shipped_lines())


def shipped_lines() -> list[str]:
    """One line per shipped config: name, plant, thesis section (or example), grid."""
    from rfpt_jax.shipped import shipped_configs

    configs = list(shipped_configs().values())
    if not configs:
        return []
    rows = [
        (
            s.name,
            s.model,
            f"thesis {s.section}" if s.section else ("example" if s.folder == "examples" else "-"),
            f"{s.points} point{'s' * (s.points != 1)}"
            + (": " + " x ".join(f"{a} {n}" for a, n in s.axes) if s.axes else ""),
        )
        for s in configs
    ]
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    out = ["Shipped configs (rfpt-sweep init NAME [DIR] writes one to edit and run):"]
    out += [f"  {a:<{widths[0]}}  {b:<{widths[1]}}  {c:<{widths[2]}}  {d}" for a, b, c, d in rows]
    return out


def info_text(path) -> str:
    """What a result file holds: grid, completeness, regimes, versions, times, traces, curves and
    special points, config."""
    import h5py
    import yaml

    from rfpt_jax.io.levels import level_count
    from rfpt_jax.io.storage import file_status, load_result, result_fields

    status = file_status(path)
    with h5py.File(path, "r") as f:
        traces = sorted(f["traces"]) if "traces" in f else []
        levels = level_count(f)
        fields = result_fields(f)
        gridded = "regime" in f
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = load_result(path, fields=["regime"] if gridded else [])
    a = res.attrs
    cfg = yaml.safe_load(a["config"])
    out = [f"{path}: {cfg.get('name', '?')} ({system_text(cfg)})"]
    state = "complete" if status.complete else "INCOMPLETE (resume with rfpt-sweep CONFIG --resume)"
    if gridded:
        out += _grid_lines(res, status, fields, cfg, state)
    else:
        out.append(f"  grid: none (curves only); completeness: {state}")
    out.append(f"  refinement levels: {levels}; traces: {len(traces)}")
    out += _curve_lines(res)
    out.append(
        f"  versions: rfpt-jax {a.get('rfpt_jax_version', '?')}, jax {a.get('jax_version', '?')}; dtype {a.get('dtype', '?')}"
    )
    wall = float(a.get("wall_time_s", np.nan))
    out.append(
        f"  created: {a.get('created', '?')}; wall time: " + (f"{wall:.1f} s" if np.isfinite(wall) else "not finished")
    )
    out.append(f"  device: {a.get('device_kind', '?')} x {a.get('device_count', '?')}; config hash {a['config_hash']}")
    out.append("  config:")
    out += [f"    {line}" for line in str(a["config"]).rstrip().splitlines()]
    return "\n".join(out)


def _grid_lines(res, status, fields: list[str], cfg: dict, state: str) -> list[str]:
    reg = res.data["regime"]
    n_done, n_chunks = status.n_done, len(status.chunks_done)
    grid = " x ".join(f"{k}[{len(v)}]" for k, v in res.axes.items())
    out = [f"  grid: {grid} = {reg.size} points"]
    for k, v in res.axes.items():
        out.append(f"    {k}: {len(v)} values from {v.min():g} to {v.max():g}")
    out.append(f"  completeness: {state}; {n_done} of {n_chunks} chunks ({status.chunk_size} points each)")
    if status.shard:
        out.append(f"  part file: shard {status.shard}")
    counts = ", ".join(f"{name} {int(np.sum(reg == k))}" for k, name in res.codes.items())
    out.append(f"  regimes: {counts}" + (f", missing {int(np.sum(reg < 0))}" if np.any(reg < 0) else ""))
    lean = isinstance(cfg.get("output"), dict) and cfg["output"].get("fields") is not None
    out.append(f"  fields: {', '.join(fields)}" + (" (a lean file: the config's output.fields)" if lean else ""))
    return out


def _curve_lines(res) -> list[str]:
    """One line per curve (type, period, parameters and their ranges, steps, stable steps, why it
    ended), per cascade and per special point (label, period, parameters, coefficient)."""
    from rfpt_jax.io.curves import POINT_KEYS

    if not res.curves:
        return []
    out = [f"  curves: {len(res.curves)}; special points: {len(res.special_points)}; cascades: {len(res.cascades)}"]
    for i, c in enumerate(res.curves):
        ranges = ", ".join(f"{k} {np.nanmin(c.params[k]):.6g} to {np.nanmax(c.params[k]):.6g}" for k in c.along)
        stable = int(np.count_nonzero(c.stable))
        out.append(
            f"    curve {i}: {c.type}, period {c.period}, request {c.request}: {ranges}; "
            f"{len(c)} steps ({stable} stable); ends: {c.ends[0]}, {c.ends[1]}"
        )
    for c in res.cascades:
        flips = ", ".join(f"{a:.10g}" for a in c.flips)
        deltas = ", ".join(f"{d:.6g}" for d in c.deltas)
        out.append(
            f"    cascade along {c.along}: flips {flips}; deltas {deltas or '-'}; accumulation {c.accumulation:.10g}"
        )
    for p in res.special_points:  # the parameters its curve varies (all where it has none)
        along = res.curves[p["curve"]].along if 0 <= p["curve"] < len(res.curves) else ()
        params = ", ".join(f"{k} = {v:.10g}" for k, v in p.items() if k not in POINT_KEYS and (k in along or not along))
        coefficient = "none" if p["coefficient"] is None else f"{p['coefficient']:.6g}"
        smooth = "" if p["smooth"] else ", not smooth"
        out.append(
            f"    {p['label']} (period {p['period']}, curve {p['curve']}): {params}; coefficient {coefficient}{smooth}"
        )
    return out


def system_text(cfg: dict) -> str:
    """``plant NAME`` (or its module), or ``map MODULE`` of a stored config."""
    if isinstance(cfg.get("map"), dict):
        return f"map {cfg['map'].get('module', '?')}"
    plant: dict = cfg["plant"] if isinstance(cfg.get("plant"), dict) else {}
    return f"plant {plant.get('name') or plant.get('module') or '?'}"


def estimate_bytes(specs, axes: dict, trace_shapes=()) -> int:
    """Bytes of a sweep's result file (:func:`rfpt_jax.io.storage.estimate_size`, the size checked
    against the free disk space before writing) plus its traces (uncompressed)."""
    from rfpt_jax.io.storage import estimate_size

    trace = sum(int(np.prod(shape, dtype=np.int64)) * np.dtype(dt).itemsize for shape, dt in trace_shapes)
    return estimate_size(tuple(len(v) for v in axes.values()), specs) + int(trace)


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.1f} s"
    if s < 7200:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


def curve_request_text(index: int, req) -> str:
    """One line for ``curves:`` request ``index``: ``[1] cascade along A_c in [0.01, 3], depth 6``."""
    period = f"period {req.period} " if req.period > 1 else ""
    box = ", ".join(f"{a} in [{req.bounds[a][0]:g}, {req.bounds[a][1]:g}]" for a in req.along)
    depth = f", depth {req.cascade_depth}" if req.type == "cascade" else ""
    start = [f"{k} = {v:g}" for k, v in req.start.items()] + ([f"x = {req.state}"] if req.state is not None else [])
    text = f"[{index}] {req.type} {period}along {', '.join(req.along)}: {box}{depth}"
    return text + (f", from {', '.join(start)}" if start else "")


def dry_run_text(resolved, out: Path, n_devices: int, probe: bool = True) -> str:
    """Points, chunks, steps, file size and a time estimate (from a probe of a few points) of a
    sweep, computing nothing into a file."""
    import jax

    from rfpt_jax.io.storage import format_bytes, select_fields
    from rfpt_jax.plants.registry import is_closed_loop
    from rfpt_jax.sweep.continuation import file_layout
    from rfpt_jax.sweep.driver import chunk_layout, field_specs, run_chunks
    from rfpt_jax.sweep.traces import BASELINE_KEYS

    cfg = resolved.config
    dtype = resolved.dtype
    sp = file_layout(resolved)
    problem, grid, per = sp.problem, sp.grid, sp.per_point
    specs = select_fields(field_specs(resolved.problem, grid.base, dtype), resolved.fields)
    chunk, n_chunks = chunk_layout(grid.size, max(1, cfg.run.chunk // per))
    steps = getattr(problem, "steps", cfg.run.steps)
    points = grid.size * per
    closed = is_closed_loop(getattr(resolved.problem, "plant", None))
    trace_shapes = []
    if closed and cfg.traces:
        params = {k: jax.ShapeDtypeStruct((), dtype) for k in grid.base}
        shapes = jax.eval_shape(lambda p: resolved.problem.trace(p, True), params)
        one = [(v.shape, v.dtype) for v in shapes.values()]
        one += [(shapes[k].shape, shapes[k].dtype) for k in BASELINE_KEYS if k in shapes]
        trace_shapes = one * len(cfg.traces)
    size = estimate_bytes(specs, sp.file_axes, trace_shapes)
    grid_text = " x ".join(f"{k}[{len(v)}]" for k, v in sp.file_axes.items())
    lines = [
        f"dry run: {cfg.name} -> {out} (nothing is written)",
        f"  points: {points} ({grid_text})",
        f"  chunks: {n_chunks} of {chunk * per} points; devices: {n_devices}",
        f"  steps per point: {steps}" + (f"; traces: {len(cfg.traces)}" if cfg.traces else ""),
        f"  estimated file size: {format_bytes(size)}",
    ]
    if cfg.refine is not None:
        lines.append("  refinement: extra points at regime boundaries (not included in the estimates)")
    if resolved.curves:
        lines.append(f"  curves: {len(resolved.curves)} requests, after the grid (not included in the estimates)")
        lines += [f"    {curve_request_text(i, req)}" for i, req in enumerate(resolved.curves)]
    if probe:
        n = min(grid.size, n_devices * (32 if closed else 256))
        sample = _Sample(grid, np.linspace(0, grid.size - 1, n).round().astype(np.int64))
        timings = []
        for _ in range(2):  # the first run includes compilation
            t0 = time.perf_counter()
            run_chunks(problem, sample, chunk=n, dtype=dtype, n_devices=n_devices, on_chunk=lambda *a: None, todo=[0])
            timings.append(time.perf_counter() - t0)
        compile_s = max(timings[0] - timings[1], 0.0)
        estimate = timings[1] / n * grid.size + compile_s
        lines.append(
            f"  estimated time: {_duration(estimate)} (probe: {n} points spread over the grid in "
            f"{timings[1]:.2f} s after {compile_s:.1f} s compilation)"
        )
    return "\n".join(lines)


class _Sample:
    """The points ``indices`` of a grid, as a grid of their own (for the probe of a dry run)."""

    def __init__(self, grid, indices: np.ndarray):
        self.grid, self.indices = grid, indices
        self.size = len(indices)
        self.base = grid.base

    def params(self, start: int, n: int, dtype) -> dict[str, np.ndarray]:
        return self.grid.params_at(self.indices[np.minimum(np.arange(start, start + n), self.size - 1)], dtype)
