"""Closed-loop traces: time-series panels of a trace stored under ``traces/<name>/`` (the
comparisons of thesis Figs 4.5-4.9) and the readers behind them."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Optional, Sequence, Union

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from rfpt_jax.plot.data import PlotError, describe, open_file

#: panels of :func:`trace`: title -> (datasets, what the y axis shows: output, response, input, A_c, or None)
TRACE_PANELS = {
    "trajectory": (("y_nominal", "y", "y_baseline", "nominal", "desired", "realized"), "output"),
    "tracking error": (("error", "error_baseline"), "output"),
    "response": (("r_des", "r", "f", "required_response", "desired_response", "realized_response"), "response"),
    "force": (
        ("u_desired", "u_recalculated", "u_exerted", "force_desired", "force_recalculated", "force_exerted"),
        "input",
    ),
    "adaptive A_c": (("A_c",), "A_c"),
    "forgetting integral": (("F_hat", "forgetting_integral"), None),
    "non-adaptive response": (("r_des_baseline", "f_baseline"), "response"),
    "non-adaptive force": (("u_exerted_baseline",), "input"),
    "state": (("state",), None),
    "tuning observer": (("F",), None),
    "diverged (frozen)": (("frozen", "frozen_baseline"), None),
}
#: drawn by default (at most six): the comparisons of thesis Figs 4.5-4.9; the last two only where A_c is tuned
DEFAULT_PANELS = ("trajectory", "tracking error", "response", "force", "adaptive A_c", "forgetting integral")
ERROR_PANEL = "tracking error"
SERIES_LABELS = {
    "y_nominal": "nominal",
    "y": "adaptive",
    "y_baseline": "non-adaptive",
    "error": "adaptive",
    "error_baseline": "non-adaptive",
    "r_des": "desired",
    "r": "deformed",
    "f": "realized",
    "u_desired": "desired",
    "u_recalculated": "recalculated",
    "u_exerted": "exerted",
    "r_des_baseline": "desired",
    "f_baseline": "realized",
    "u_exerted_baseline": "exerted",
    "F_hat": "forgetting integral",
    "frozen": "adaptive",
    "frozen_baseline": "non-adaptive",
}


def _trace_group(f, source: str, name: Optional[str], point: Optional[dict]) -> tuple[str, list[str]]:
    if "traces" not in f or not len(f["traces"]):
        raise PlotError(f"{source} has no traces/ group (closed-loop traces are stored under traces/<name>/)")
    group = f["traces"]
    names = sorted(group, key=lambda n: (not n.isdigit(), int(n) if n.isdigit() else 0, n))
    if name is not None:
        if name not in group:
            raise PlotError(f"trace {name!r} is not in {source}; traces: {', '.join(names)}")
        return name, []
    if not point:
        return _default_trace(group, names)
    for k in point:
        if not any(k in group[n].attrs for n in names):
            raise PlotError(f"no trace in {source} records parameter {k!r}")

    def distance(n):
        a = group[n].attrs
        return sum(abs(float(a[k]) - v) / (1.0 + abs(v)) if k in a else np.inf for k, v in point.items())

    return min(names, key=distance), []


def _point_text(attrs) -> str:
    return ", ".join(
        f"{k} = {float(v):g}"
        for k, v in attrs.items()
        if k not in ("params", "grid_index") and np.isscalar(v) and not isinstance(v, (str, bytes))
    )


def _default_trace(group, names: list[str]) -> tuple[str, list[str]]:
    """The rule without ``--point``/``--name``: the first trace whose adaptive run did not diverge
    (else the first); the note lists every trace."""

    def diverged(n):
        g = group[n]
        return "frozen" in g and bool(np.asarray(g["frozen"][-1:]).any())

    chosen = next((n for n in names if not diverged(n)), names[0])
    if len(names) == 1:
        return chosen, []
    listing = "; ".join(f"{n} ({_point_text(group[n].attrs)})" for n in names)
    rule = "the first whose adaptive run did not diverge" if not diverged(chosen) else "the first (all diverged)"
    return chosen, [f"traces: {listing}", f"no --point or --name: using trace {chosen} ({rule})"]


def choose_trace(data: Union[str, Path], point: Optional[dict] = None, name: Optional[str] = None):
    """``(name, notes)``: the trace :func:`trace` draws (nearest to ``point``; without ``point``
    and ``name``, the first whose adaptive run did not diverge), and notes listing the traces."""
    with open_file(data) as f:
        return _trace_group(f, str(data), name, point)


def load_trace(
    data: Union[str, Path], point: Optional[dict] = None, name: Optional[str] = None
) -> tuple[str, dict[str, np.ndarray], dict]:
    """The trace ``traces/<name>/`` nearest to ``point`` (as :func:`trace` picks it): its name,
    every series as a float array, and the group attributes (parameter values)."""
    with open_file(data) as f:
        chosen, _ = _trace_group(f, str(data), name, point)
        g = f["traces"][chosen]
        series = {
            k: np.asarray(v[()], float)
            for k, v in g.items()
            if hasattr(v, "shape") and v.dtype.kind in "fiub" and not (v.is_scale and k != "t")
        }
        attrs = {k: g.attrs[k] for k in g.attrs}
    return chosen, series, attrs


def _trace_meta(path, name: str) -> dict:
    """Names, units and timing of the traces of a file (group and root attributes)."""
    import yaml

    with open_file(path) as f:
        a = f["traces"].attrs
        meta = {
            k: json.loads(a.get(k, "[]"))
            for k in ("outputs", "inputs", "output_units", "response_units", "input_units")
        }
        meta["time_units"] = a.get("time_units", "")
        g = f["traces"][name]
        meta["states"] = [v.decode() for v in g["state_component"][()]] if "state_component" in g else []
        try:
            meta["config"] = yaml.safe_load(f.attrs.get("config", "")) or {}
        except yaml.YAMLError:
            meta["config"] = {}
    return meta


def _unit_text(names, units) -> str:
    """``" [rad]"`` for one unit, ``" [q2: rad, q3: m]"`` for several, ``""`` for none."""
    units = list(units or [])
    if not units or not any(units):
        return ""
    if len(set(units)) == 1:
        return f" [{units[0]}]"
    return " [" + ", ".join(f"{n}: {u}" for n, u in zip(names, units) if u) + "]"


def _is_constant(y: np.ndarray) -> bool:
    finite = y[np.isfinite(y)]
    return finite.size == 0 or bool(np.all(finite == finite[0]))


def alternation(y: np.ndarray) -> float:
    """Fraction of steps where the series reverses direction (``(y_{n+1} - y_n)(y_n - y_{n-1}) < 0``)."""
    d = np.diff(np.asarray(y, float))
    if d.size < 2:
        return 0.0
    return float(np.mean(d[1:] * d[:-1] < 0))


ENVELOPE_ALTERNATION = 0.3  #: series alternating more often than this are drawn as a min-max envelope
ENVELOPE_BINS = 800


def _draw_series(ax, t, y, label, color, log: bool = False):
    """A line, or for dense alternation (period-2 chattering) the min-max envelope over bins: a
    series that reverses direction on more than :data:`ENVELOPE_ALTERNATION` of its steps and whose
    band is visibly wide (median over bins above 1 % of its range)."""
    if log:
        y = np.where(y > 0, y, np.nan)
    if len(y) > 2 * ENVELOPE_BINS and alternation(y) > ENVELOPE_ALTERNATION:
        edges = np.linspace(0, len(y), ENVELOPE_BINS + 1).astype(np.int64)
        lo, hi = np.fmin.reduceat(y, edges[:-1]), np.fmax.reduceat(y, edges[:-1])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # bins of NaN only (log scale)
            band, span = np.nanmedian(hi - lo), np.nanmax(hi) - np.nanmin(lo)
        if np.isfinite(band) and band > 0.01 * span:
            tb = t[(edges[:-1] + edges[1:] - 1) // 2]
            ax.fill_between(tb, lo, hi, color=color, alpha=0.45, linewidth=0, label=f"{label} (envelope)")
            return
    ax.plot(t[: len(y)], y, lw=0.8, color=color, label=label)


def _tuned(series: dict) -> bool:
    """Whether ``A_c`` changed during the run (a tuning rule with a nonzero rate)."""
    return "A_c" in series and not _is_constant(series["A_c"])


def trace(
    data: Union[str, Path],
    point: Optional[dict] = None,
    name: Optional[str] = None,
    panels: Optional[Sequence[str]] = None,
    datasets: Optional[Sequence[str]] = None,
):
    """Time-series panels of the trace ``traces/<name>/`` nearest to ``point`` (without either:
    see :func:`choose_trace`).

    Default (:data:`DEFAULT_PANELS`, at most six, the comparisons of thesis Figs 4.5-4.9):
    trajectory (nominal, adaptive, non-adaptive), ``|tracking error|`` of both runs on a log
    scale, responses (desired, deformed, realized), forces (desired, recalculated, exerted), and
    ``A_c`` with the forgetting integral where ``A_c`` is tuned. ``panels``: titles of
    :data:`TRACE_PANELS` or dataset names, in that order; ``datasets``: draw only those. Axes
    carry units and the plant's component names; constant series are left out, dense
    alternation is drawn as its envelope; the adaptation start and the evaluation window are marked.
    """
    chosen, series, attrs = load_trace(data, point, name)
    meta = _trace_meta(data, chosen)
    cfg = meta["config"]
    if datasets is not None:
        unknown = [d for d in datasets if d not in series]
        if unknown:
            raise PlotError(
                f"trace {chosen!r} has no dataset(s) {', '.join(unknown)}; has: {', '.join(sorted(series))}"
            )
        series = {k: v for k, v in series.items() if k in datasets or k == "t"}
    n = max((len(v) for v in series.values() if v.ndim >= 1), default=0)
    t = series.pop("t", np.arange(n, dtype=float))
    if "y_nominal" in series:  # the closed-loop engine's layout: derived |tracking errors|
        for k in ("y", "y_baseline"):
            if k in series:
                series[f"error{k[1:]}"] = np.abs(series["y_nominal"] - series[k])
    available = {title: [d for d in ds if d in series] for title, (ds, _) in TRACE_PANELS.items()}
    available = {k: v for k, v in available.items() if v}
    listed = {d for ds in available.values() for d in ds}
    extra = [k for k in sorted(series) if k not in listed and series[k].shape[:1] == t.shape]
    if panels is None:
        chosen_panels = [p for p in DEFAULT_PANELS if p in available]
        if not _tuned(series):
            chosen_panels = [p for p in chosen_panels if p not in ("adaptive A_c", "forgetting integral")]
        if datasets is not None:  # the datasets asked for, wherever they are
            chosen_panels = [*available, *extra]
    else:
        missing = [p for p in panels if p not in available and p not in series]
        if missing:
            raise PlotError(f"trace {chosen!r} has no panel {missing[0]!r}; panels: {', '.join([*available, *extra])}")
        chosen_panels = list(panels)
    outs, ins = meta["outputs"], meta["inputs"]
    roles = {
        "output": (outs, meta["output_units"]),
        "response": (outs, meta["response_units"]),
        "input": (ins, meta["input_units"]),
    }
    drawn = []
    for title in chosen_panels:
        ds = available.get(title, [title] if title in series else [])
        role = TRACE_PANELS.get(title, ((), None))[1]
        lines = []
        for d in ds:
            y = series[d].reshape(len(series[d]), -1)
            comp = meta["states"] if d == "state" else roles.get(role, ([], []))[0]
            if len(comp) != y.shape[1]:
                comp = [str(c) for c in range(y.shape[1])] if y.shape[1] > 1 else [""]
            for c, cname in enumerate(comp):
                if _is_constant(y[:, c]) and (panels is None or title in DEFAULT_PANELS):
                    continue
                label = " ".join(s for s in (cname, SERIES_LABELS.get(d, d)) if s)
                lines.append((d, c, label, y[:, c]))
        if lines or panels is not None:
            drawn.append((title, role, lines))
    if not drawn:
        raise PlotError(f"trace {chosen!r} has no time series to plot")
    fig = Figure(figsize=(8, 1.9 * len(drawn) + 0.9), layout="constrained")
    axes = fig.subplots(len(drawn), 1, sharex=True, squeeze=False)[:, 0]
    palette = matplotlib.colormaps["tab10"].colors
    adapt_on = _param(attrs, "adapt_on", (cfg.get("simulation") or {}).get("adapt_on"))
    window = (cfg.get("simulation") or {}).get("transient")
    for row, (ax, (title, role, lines)) in enumerate(zip(axes, drawn)):
        log = title == ERROR_PANEL or (title == "adaptive A_c" and all(np.nanmin(v) > 0 for *_, v in lines))
        for k, (_, _, label, y) in enumerate(lines):
            _draw_series(ax, t, y, label, palette[k % len(palette)], log)
        if log:
            ax.set_yscale("log")
        names, units = roles.get(role, ([], []))
        unit = _unit_text(names, units)
        if role == "A_c":
            resp = _unit_text(outs, meta["response_units"])
            inner = resp.strip(" []")
            unit = "" if not resp or ":" in resp else (" [1]" if inner == "1" else f" [1/({inner})]")
        ylabel = ("|tracking error|" if title == ERROR_PANEL else title) + unit
        ax.set_ylabel(ylabel, fontsize=8)
        if adapt_on is not None and float(adapt_on) > t[0]:
            ax.axvline(float(adapt_on), color="k", lw=0.7, ls="--", label="adaptation on" if row == 0 else None)
        if window is not None and float(window) > 0:
            label = "evaluation window" if row == 0 else None
            ax.axvspan(float(window), t[-1], color="#f0e68c", alpha=0.25, lw=0, label=label)
        if lines:
            ax.legend(fontsize=7, loc="upper right", ncol=2 if len(lines) > 3 else 1)
    tu = meta["time_units"] or (cfg.get("simulation") and "s")
    axes[-1].set_xlabel("t" + (f" [{tu}]" if tu else ""))
    head = describe(cfg)
    fig.suptitle((f"{head}\n" if head else "") + f"trace {chosen} ({_point_text(attrs)})", fontsize=9)
    return fig


def _param(attrs, key: str, default):
    try:
        return json.loads(attrs.get("params", "{}")).get(key, default)
    except (TypeError, ValueError):
        return default
