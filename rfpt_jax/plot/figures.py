"""Figures of sweep results (the functions behind ``rfpt-plot``; each returns a matplotlib Figure).

Every function takes a result file path or a :class:`SweepData` (``load(path)`` or
``from_arrays(axes, results)`` for in-memory sweeps in notebooks):

* :func:`regime_map`: regimes over two axes, categorical colours, a legend naming all six regimes
  (thesis 4.1/4.2 regime pictures).
* :func:`lyapunov_map`: largest exponent over two axes, diverging colour map centred on 0.
* :func:`bifurcation_diagram`: tail iterates against one axis coloured by regime, with the
  Lyapunov exponent underneath (the thesis section 4.1 picture; needs ``run.store_tail``).
* :func:`attractor`: the tail of one point; 2-D scatter of ``r`` (Figs 3.4, 3.13), or the return
  map ``r_{n+1}`` against ``r_n`` for scalar ``r``.
* :func:`trace`: time-series panels of a closed-loop trace stored under ``traces/<name>/``.
  :func:`load_trace` reads that trace's series (for notebooks' own figures).

Selection: axes that are neither plotted nor in ``select`` are fixed at their *first* value, and
a note saying so is returned by :func:`select_indices` (``rfpt-plot`` prints it on stderr; the
figure title names every fixed value). ``select`` values snap to the nearest grid value. An axis
is drawn logarithmic when its values are positive and geometrically spaced (``logspace``).

Figures are plain :class:`matplotlib.figure.Figure` objects (no pyplot state, no GUI backend):
``fig.savefig(path)`` writes them (``rfpt-plot`` uses Agg), and Jupyter displays them inline.
"""

from __future__ import annotations

import contextlib
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence, Union

import matplotlib
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.io.levels import level_count

REGIME_COLORS = {
    "monotone": "#2c7fb8",
    "precursor": "#7fcdbb",
    "periodic": "#fdae61",
    "chaotic": "#d7191c",
    "divergent": "#404040",
    "spurious": "#984ea3",
}

#: panels of :func:`trace` (title, datasets): the generic names and those the closed-loop engine
#: writes (:meth:`rfpt_jax.engine.closedloop.ClosedLoop.trace`, :mod:`rfpt_jax.sweep.traces`); datasets not
#: listed get a panel each
TRACE_PANELS = (
    ("trajectory", ("nominal", "desired", "realized", "y_nominal", "y", "y_baseline")),
    ("response", ("required_response", "desired_response", "realized_response", "r_des", "r", "f")),
    ("force", ("force_desired", "force_recalculated", "force_exerted", "u_desired", "u_recalculated", "u_exerted")),
    ("non-adaptive response", ("r_des_baseline", "f_baseline")),
    ("non-adaptive force", ("u_exerted_baseline",)),
    ("adaptive A_c", ("A_c",)),
    ("forgetting integral", ("forgetting_integral", "F_hat")),
    ("diverged (frozen)", ("frozen", "frozen_baseline")),
)
#: derived panel of :func:`trace`: tracking error ``y_nominal - y`` (adaptive and non-adaptive)
ERROR_PANEL = "tracking error"


class PlotError(ValueError):
    """A user error (missing file, unknown axis, missing field); the message is one line."""


@dataclass
class SweepData:
    """Grid axes (in order) and grid-shaped result arrays of one sweep."""

    axes: dict[str, np.ndarray]
    fields: dict[str, np.ndarray]
    codes: dict[int, str] = field(default_factory=lambda: dict(REGIME_NAMES))
    source: str = "sweep"
    refined: int = 0  # complete refinement levels in the file ``source`` (rfpt_jax.sweep.refine)

    def need(self, name: str, hint: str = "") -> np.ndarray:
        if name not in self.fields:
            raise PlotError(f"{self.source} has no {name!r} dataset{hint}")
        return self.fields[name]


Data = Union[str, Path, SweepData]


def from_arrays(axes: dict, results: dict, source: str = "sweep") -> SweepData:
    """Wrap ``sweep_to_arrays`` output (or continuation output with matching axes)."""
    return SweepData({k: np.asarray(v, float) for k, v in axes.items()}, dict(results), source=source)


@contextlib.contextmanager
def _open(path):
    """The result file, read-only; an unreadable one (missing, half-created, foreign, truncated,
    damaged) is a one-line :class:`PlotError` (:func:`rfpt_jax.io.storage.open_result`)."""
    from rfpt_jax.io.storage import ResultFileError, open_result

    try:
        with open_result(path) as f:
            yield f
    except ResultFileError as e:
        raise PlotError(str(e)) from None


def load(path) -> SweepData:
    """Read a result file written by ``rfpt-sweep`` (README "HDF5 layout") into memory."""
    with _open(path) as f:
        if "regime" not in f:
            raise PlotError(f"{str(path)!r} is not an rfpt-sweep result file (no 'regime' dataset)")
        from rfpt_jax.io.storage import missing_sources

        missing = missing_sources(f, path)
        if missing:
            raise PlotError(f"{path}: a virtual merge whose part {missing[0]} is missing (parts must stay in place)")
        reg = f["regime"]
        names = [reg.dims[i].keys()[0] if reg.dims[i].keys() else f"dim{i}" for i in range(reg.ndim)]
        axes = {n: f[n][()].astype(float) for n in names}
        fields = {
            k: f[k][()]
            for k, v in f.items()
            if hasattr(v, "shape") and v.shape[: reg.ndim] == reg.shape and k not in axes
        }
        codes = {int(k): v for k, v in json.loads(reg.attrs.get("codes", "{}")).items()} or dict(REGIME_NAMES)
        refined = level_count(f)
        if not bool(f.attrs.get("complete", True)):
            from rfpt_jax.io.storage import IncompleteResultWarning

            warnings.warn(
                f"{path} is incomplete: the sweep was interrupted or is still running; points not yet "
                "computed are blank (regime -1); finish it with rfpt-sweep CONFIG --resume",
                IncompleteResultWarning,
                stacklevel=2,
            )
    return SweepData(axes, fields, codes, source=str(path), refined=refined)


def _data(d: Data) -> SweepData:
    return d if isinstance(d, SweepData) else load(d)


def parse_assignments(items) -> dict[str, float]:
    """``["A_c=2,K_c=-6", "Lam=0.9"]`` -> ``{"A_c": 2.0, "K_c": -6.0, "Lam": 0.9}``."""
    out = {}
    for item in items or ():
        for part in str(item).split(","):
            if not part.strip():
                continue
            name, eq, value = part.partition("=")
            try:
                if not eq:
                    raise ValueError
                out[name.strip()] = float(value)
            except ValueError:
                raise PlotError(f"expected AXIS=VALUE (e.g. A_c=2), got {part.strip()!r}") from None
    return out


def _check_axis(data: SweepData, name: str, what: str):
    if name not in data.axes:
        raise PlotError(f"{what} axis {name!r} is not in {data.source}; axes: {', '.join(data.axes) or 'none'}")


def select_indices(data: SweepData, plotted, select: Optional[dict] = None) -> tuple[dict[str, int], list[str]]:
    """Grid index of every axis not in ``plotted``: nearest to ``select[axis]``, else the first
    value (with a note). Raises :class:`PlotError` for an unknown axis."""
    select = dict(select or {})
    for name in plotted:
        _check_axis(data, name, "plotted")
    for name in select:
        _check_axis(data, name, "selected")
        if name in plotted:
            raise PlotError(f"axis {name!r} is plotted and cannot also be selected")
    idx, notes = {}, []
    for name, values in data.axes.items():
        if name in plotted:
            continue
        if name in select:
            idx[name] = int(np.argmin(np.abs(values - select[name])))
        else:
            idx[name] = 0
            if len(values) > 1:
                notes.append(f"{name} not selected: using {name} = {values[0]:g} (first of {len(values)} values)")
    return idx, notes


def _slice(data: SweepData, arr: np.ndarray, plotted, idx: dict[str, int]) -> np.ndarray:
    """Index ``arr`` (grid shape + trailing) at ``idx``, keeping plotted axes in ``plotted`` order."""
    names = list(data.axes)
    key = tuple(idx[n] if n not in plotted else slice(None) for n in names)
    out = arr[key]
    kept = [n for n in names if n in plotted]
    order = [kept.index(p) for p in plotted]
    return np.moveaxis(out, order, list(range(len(order)))) if order != sorted(order) else out


def _title(data: SweepData, idx: dict[str, int]) -> str:
    fixed = ", ".join(f"{n} = {data.axes[n][i]:g}" for n, i in idx.items() if len(data.axes[n]) > 1)
    return fixed


def is_log_spaced(values) -> bool:
    """Positive and geometrically (not arithmetically) spaced, at least 3 values."""
    v = np.asarray(values, float)
    if v.size < 3 or np.any(v <= 0):
        return False
    lin = np.allclose(np.diff(v), np.diff(v).mean(), rtol=1e-6, atol=0)
    dl = np.diff(np.log(v))
    return bool(np.allclose(dl, dl.mean(), rtol=1e-6, atol=0) and not lin)


def _edges(v: np.ndarray, log: bool) -> np.ndarray:
    v = np.log(v) if log else np.asarray(v, float)
    if v.size == 1:
        e = np.array([v[0] - 0.5, v[0] + 0.5]) if not log else np.array([v[0] - 0.1, v[0] + 0.1])
    else:
        mid = 0.5 * (v[1:] + v[:-1])
        e = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
    return np.exp(e) if log else e


def map_axes(data: SweepData, x: Optional[str], y: Optional[str]) -> tuple[str, Optional[str]]:
    names = list(data.axes)
    if not names:
        raise PlotError(f"{data.source} has no grid axes to plot against")
    x = x or names[0]
    if y is None:
        rest = [n for n in names if n != x]
        y = rest[0] if rest else None
    if y == x:
        raise PlotError(f"--x and --y are both {x!r}")
    return x, y


def _grid_image(data: SweepData, values: np.ndarray, x, y, idx):
    plotted = [x] if y is None else [x, y]
    z = _slice(data, values, plotted, idx)
    xv = data.axes[x]
    yv = data.axes[y] if y else np.array([0.0])
    z = z.reshape(len(xv), len(yv))
    return xv, yv, z


def _draw_map(data, field_values, x, y, select, draw):
    x, y = map_axes(data, x, y)
    idx, _ = select_indices(data, [x] + ([y] if y else []), select)
    xv, yv, z = _grid_image(data, field_values, x, y, idx)
    fig = Figure(figsize=(7, 4.8), layout="constrained")
    ax = fig.subplots()
    xlog, ylog = is_log_spaced(xv), bool(y) and is_log_spaced(yv)
    mesh = draw(ax, _edges(xv, xlog), _edges(yv, ylog), z.T)
    ax.set_xscale("log" if xlog else "linear")
    ax.set_yscale("log" if ylog else "linear")
    ax.set_xlabel(x)
    ax.set_ylabel(y or "")
    if not y:
        ax.set_yticks([])
    ax.set_title(_title(data, idx), fontsize=9)
    return fig, ax, mesh


def regime_map(
    data: Data,
    x: Optional[str] = None,
    y: Optional[str] = None,
    select: Optional[dict] = None,
    level: Optional[int] = None,
):
    """Regime codes over axes ``x`` and ``y`` (default: the first two grid axes).

    For a file with adaptive refinement (``refine:``) the map of refinement level ``level``
    (default: the finest complete one; 0: the coarse grid) over the plotted axes, the other axes
    held at their selected coarse values (:func:`rfpt_jax.io.levels.level_regime_map`).
    """
    data = _data(data)
    names = [data.codes.get(i, str(i)) for i in range(len(REGIME_NAMES))]
    cmap = ListedColormap([REGIME_COLORS.get(n, "#cccccc") for n in names]).with_extremes(bad="white")
    norm = BoundaryNorm(np.arange(-0.5, len(names) + 0.5), cmap.N)

    def draw(ax, xe, ye, z):
        return ax.pcolormesh(xe, ye, np.ma.masked_less(z, 0), cmap=cmap, norm=norm, shading="flat")

    level = data.refined if level is None else level
    if not 0 <= level <= data.refined:
        raise PlotError(f"{data.source} has {data.refined} refinement level(s); --level {level} is not among them")
    if level:
        fine, title = _refined_regimes(data, x, y, select, level)
        fig, ax, _ = _draw_map(fine, fine.fields["regime"].astype(float), x, y, None, draw)
        ax.set_title(title, fontsize=9)
    else:
        fig, ax, _ = _draw_map(data, data.need("regime").astype(float), x, y, select, draw)
    handles = [Patch(color=REGIME_COLORS.get(n, "#cccccc"), label=f"{i} {n}") for i, n in enumerate(names)]
    fig.legend(handles=handles, loc="outside right center", fontsize=8, title="regime")
    return fig


def _refined_regimes(data: SweepData, x, y, select, level: int) -> tuple[SweepData, str]:
    """The level-``level`` regime map over the plotted axes (others: length 1) and its title."""
    from rfpt_jax.io.levels import level_regime_map as rasterise

    x, y = map_axes(data, x, y)
    idx, _ = select_indices(data, [x] + ([y] if y else []), select)
    reg, axes = rasterise(data.source, level, fixed=idx)
    with _open(data.source) as f:
        k = int(f["refined"].attrs["factor"]) ** level
    fixed = _title(data, idx)
    title = f"refined {k}x ({level} level{'s' * (level > 1)})" + (f", {fixed}" if fixed else "")
    return SweepData(axes, {"regime": reg}, data.codes, source=data.source), title


def lyapunov_map(data: Data, x: Optional[str] = None, y: Optional[str] = None, select: Optional[dict] = None):
    """Largest Lyapunov exponent over ``x`` and ``y``; blue < 0 < red, divergent points grey."""
    data = _data(data)
    lam = data.need("lyapunov").astype(float)
    finite = lam[np.isfinite(lam)]
    span = float(np.max(np.abs(finite))) if finite.size else 1.0
    span = span or 1.0
    cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad="#808080")

    def draw(ax, xe, ye, z):
        norm = TwoSlopeNorm(vcenter=0.0, vmin=-span, vmax=span)
        return ax.pcolormesh(xe, ye, np.ma.masked_invalid(z), cmap=cmap, norm=norm, shading="flat")

    fig, ax, mesh = _draw_map(data, lam, x, y, select, draw)
    fig.colorbar(mesh, ax=ax, label="largest Lyapunov exponent (grey: divergent)")
    return fig


def _regime_colors(codes: np.ndarray, names: dict) -> list:
    return [REGIME_COLORS.get(names.get(int(c), ""), "#cccccc") for c in codes]


def bifurcation_diagram(
    data: Data, x: Optional[str] = None, select: Optional[dict] = None, component: int = 0, lyapunov: bool = True
):
    """Tail iterates of ``r[component]`` against axis ``x``, coloured by regime (thesis 4.1),
    with the largest Lyapunov exponent underneath. Divergent points are left out."""
    data = _data(data)
    tail = data.need("tail", " (run the sweep with run.store_tail: true)")
    x = x or next(iter(data.axes), None)
    if x is None:
        raise PlotError(f"{data.source} has no grid axes to plot against")
    idx, _ = select_indices(data, [x], select)
    if not 0 <= component < tail.shape[-1]:
        raise PlotError(f"component {component} out of range: r has {tail.shape[-1]} component(s)")
    xv = data.axes[x]
    it = _slice(data, tail, [x], idx)[..., component]  # (n_x, tail_step)
    reg = _slice(data, data.need("regime"), [x], idx)
    show_lyap = lyapunov and "lyapunov" in data.fields
    fig = Figure(figsize=(7, 6 if show_lyap else 4), layout="constrained")
    axes = fig.subplots(
        2 if show_lyap else 1, 1, sharex=True, squeeze=False, height_ratios=[3, 1] if show_lyap else [1]
    )
    ax = axes[0, 0]
    keep = reg != 4
    xs = np.repeat(xv[keep], it.shape[1])
    cols = np.repeat(np.array(_regime_colors(reg[keep], data.codes), dtype=object), it.shape[1])
    ax.scatter(xs, it[keep].ravel(), s=0.3, c=list(cols), linewidths=0, rasterized=True)
    ax.set_ylabel(f"r[{component}]" if tail.shape[-1] > 1 else "r (tail iterates)")
    present = sorted({int(c) for c in reg})
    ax.legend(
        handles=[
            Patch(color=REGIME_COLORS.get(data.codes.get(c, ""), "#ccc"), label=data.codes.get(c, str(c)))
            for c in present
        ],
        fontsize=8,
        loc="best",
    )
    ax.set_title(_title(data, idx), fontsize=9)
    if is_log_spaced(xv):
        ax.set_xscale("log")
    if show_lyap:
        lam = _slice(data, data.fields["lyapunov"], [x], idx)
        axes[1, 0].plot(xv, lam, lw=0.8, color="k")
        axes[1, 0].axhline(0.0, color="grey", lw=0.5)
        axes[1, 0].set_ylabel("Lyapunov exp.")
    axes[-1, 0].set_xlabel(x)
    return fig


def attractor(data: Data, point: Optional[dict] = None, components: tuple[int, int] = (0, 1)):
    """Tail of one grid point: ``r[i]`` against ``r[j]`` for vector ``r`` (Figs 3.4, 3.13), the
    return map ``r_{n+1}`` against ``r_n`` for scalar ``r``."""
    data = _data(data)
    tail = data.need("tail", " (run the sweep with run.store_tail: true)")
    idx, _ = select_indices(data, [], point)
    key = tuple(idx[n] for n in data.axes)
    pts = np.asarray(tail[key], float)  # (tail_step, r_dim)
    regime = data.codes.get(int(data.need("regime")[key]), "?")
    fig = Figure(figsize=(5.5, 5), layout="constrained")
    ax = fig.subplots()
    color = REGIME_COLORS.get(regime, "k")
    if pts.shape[1] >= 2:
        i, j = components
        ax.scatter(pts[:, i], pts[:, j], s=2, color=color, linewidths=0)
        ax.set_xlabel(f"r[{i}]")
        ax.set_ylabel(f"r[{j}]")
    else:
        ax.scatter(pts[:-1, 0], pts[1:, 0], s=4, color=color, linewidths=0)
        lo, hi = np.nanmin(pts), np.nanmax(pts)
        ax.plot([lo, hi], [lo, hi], color="grey", lw=0.5)
        ax.set_xlabel("r_n")
        ax.set_ylabel("r_{n+1}")
    where = ", ".join(f"{n} = {data.axes[n][i]:g}" for n, i in idx.items())
    ax.set_title(f"{where}\n{regime}, {len(pts)} tail iterates", fontsize=9)
    return fig


def _trace_group(f, source: str, name: Optional[str], point: Optional[dict]):
    if "traces" not in f or not len(f["traces"]):
        raise PlotError(f"{source} has no traces/ group (closed-loop traces are stored under traces/<name>/)")
    group = f["traces"]
    names = sorted(group)
    if name is not None:
        if name not in group:
            raise PlotError(f"trace {name!r} is not in {source}; traces: {', '.join(names)}")
        return name, []
    if not point:
        notes = [f"no --point or --name: using trace {names[0]!r} of {len(names)}"] if len(names) > 1 else []
        return names[0], notes
    for k in point:
        if not any(k in group[n].attrs for n in names):
            raise PlotError(f"no trace in {source} records parameter {k!r}")

    def distance(n):
        a = group[n].attrs
        return sum(abs(float(a[k]) - v) / (1.0 + abs(v)) if k in a else np.inf for k, v in point.items())

    return min(names, key=distance), []


def load_trace(
    data: Union[str, Path], point: Optional[dict] = None, name: Optional[str] = None
) -> tuple[str, dict[str, np.ndarray], dict]:
    """The trace ``traces/<name>/`` nearest to ``point`` (as :func:`trace` picks it): its name,
    every dataset as a float array, and the group attributes (parameter values)."""
    with _open(data) as f:
        chosen, _ = _trace_group(f, str(data), name, point)
        g = f["traces"][chosen]
        series = {k: np.asarray(v[()], float) for k, v in g.items() if hasattr(v, "shape")}
        attrs = {k: g.attrs[k] for k in g.attrs}
    return chosen, series, attrs


def trace(
    data: Union[str, Path],
    point: Optional[dict] = None,
    name: Optional[str] = None,
    panels: Optional[tuple] = None,
    datasets: Optional[Sequence[str]] = None,
):
    """Time-series panels (thesis style: trajectories, tracking error, responses, forces, A_c,
    forgetting integral) of the trace ``traces/<name>/`` nearest to ``point`` (group attributes
    hold its parameter values). Datasets that are missing are skipped; unknown ones get a panel
    each. ``panels``: titles (:data:`TRACE_PANELS`, ``"tracking error"``, or a dataset name) of
    the panels to draw, in that order (default: all); ``datasets`` (names): draw only those."""
    chosen, series, attrs = load_trace(data, point, name)
    with _open(data) as f:
        names = {key: json.loads(f["traces"].attrs.get(key, "[]")) for key in ("outputs", "inputs")}
    if datasets is not None:
        unknown = [d for d in datasets if d not in series]
        if unknown:
            raise PlotError(
                f"trace {chosen!r} has no dataset(s) {', '.join(unknown)}; has: {', '.join(sorted(series))}"
            )
        series = {k: v for k, v in series.items() if k in datasets or k == "t"}
    n = max((len(v) for v in series.values() if v.ndim >= 1), default=0)
    t = series.pop("t", np.arange(n, dtype=float))
    if "y_nominal" in series:  # the closed-loop engine's layout: derived tracking errors
        for k in ("y", "y_baseline"):
            if k in series:
                series[f"error{k[1:]}"] = series["y_nominal"] - series[k]
    listed = {d for _, ds in TRACE_PANELS for d in ds} | {"error", "error_baseline"}
    groups = TRACE_PANELS[:1] + ((ERROR_PANEL, ("error", "error_baseline")),) + TRACE_PANELS[1:]
    found = [(title, [d for d in ds if d in series]) for title, ds in groups]
    found += [(k, [k]) for k in sorted(series) if k not in listed and series[k].shape[:1] == t.shape]
    found = [(title, ds) for title, ds in found if ds]
    if panels is not None:
        by_title = dict(found)
        missing = [p for p in panels if p not in by_title]
        if missing:
            raise PlotError(f"trace {chosen!r} has no panel {missing[0]!r}; panels: {', '.join(by_title)}")
        found = [(p, by_title[p]) for p in panels]
    panels = found  # type: ignore[assignment]
    if not panels:
        raise PlotError(f"trace {chosen!r} has no time series to plot")
    fig = Figure(figsize=(8, 1.9 * len(panels) + 0.6), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)
    for ax, (title, ds) in zip(axes[:, 0], panels):
        for d in ds:
            y = series[d].reshape(len(series[d]), -1)
            comp = names["inputs" if d.startswith("u_") else "outputs"]
            comp = comp if len(comp) == y.shape[1] else range(y.shape[1])
            for c, cname in enumerate(comp):
                label = d if y.shape[1] == 1 else f"{d}[{cname}]"
                ax.plot(t[: len(y)], y[:, c], lw=0.8, label=label)
        ax.set_ylabel(title, fontsize=8)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t")
    params = ", ".join(f"{k} = {v:g}" for k, v in attrs.items() if np.isscalar(v) and not isinstance(v, (str, bytes)))
    fig.suptitle(f"trace {chosen}" + (f" ({params})" if params else ""), fontsize=9)
    return fig
