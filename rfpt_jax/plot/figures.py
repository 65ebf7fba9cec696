"""Figures of sweep results (the functions behind ``rfpt-plot``; each returns a matplotlib Figure).

Every function takes a result file path or a :class:`SweepData` (``load(path)`` or
``from_arrays(axes, results)`` for in-memory sweeps in notebooks):

* :func:`regime_map`: regimes over two axes, categorical colours, a legend naming all six regimes
  (the regime pictures of thesis 4.1/4.2).
* :func:`lyapunov_map`: largest exponent over two axes; a two-slope colour scale centred on 0 whose
  ends are robust percentiles of the bounded points, so weak chaos (+0.3) shows beside -7.
* :func:`bifurcation_diagram`: tail iterates against one axis coloured by regime, with the
  Lyapunov exponent underneath (the thesis section 4.1 picture; needs ``run.store_tail``).
* :func:`attractor`: the tail of one point; 2-D scatter of ``r`` (thesis Figs 3.4, 3.13), or the
  return map ``r_{n+1}`` against ``r_n`` for scalar ``r``.
* :func:`trace`: time-series panels of a closed-loop trace stored under ``traces/<name>/``
  (:data:`DEFAULT_PANELS` by default). :func:`load_trace` reads that trace's series.

Axes: an axis with at most :data:`CATEGORICAL_MAX` values is drawn as categories (equal cells,
its values as ticks); a longer one is logarithmic when its values are positive and geometrically
spaced (``logspace``). Labels carry the units the file declares. Titles name the plant, map,
sigmoid, steps and every fixed value. Points a sweep has not computed yet are hatched, with a note.

Selection: axes that are neither plotted nor in ``select`` are fixed at their *first* value, with
a note (:func:`select_indices`; ``rfpt-plot`` prints notes on stderr). A ``select`` value must be a
grid value; ``nearest=True`` snaps to the nearest one instead (with a note).

Figures are plain :class:`matplotlib.figure.Figure` objects (no pyplot state, no GUI backend):
``fig.savefig(path)`` writes them (``rfpt-plot`` uses Agg), and Jupyter displays them inline.
Reading and drawing use NumPy, h5py and matplotlib only (never JAX).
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
from matplotlib.collections import PatchCollection
from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle

from rfpt_jax.analysis.classify import REGIME_NAMES, Regime
from rfpt_jax.io.levels import level_count

REGIME_COLORS = {
    "monotone": "#2c7fb8",
    "precursor": "#7fcdbb",
    "periodic": "#fdae61",
    "chaotic": "#d7191c",
    "divergent": "#404040",
    "spurious": "#984ea3",
}
CATEGORICAL_MAX = 12  #: axes with at most this many values are drawn as categories
LYAPUNOV_PERCENTILES = (2.0, 98.0)  #: colour range of the Lyapunov map over the bounded points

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


class PlotError(ValueError):
    """A user error (missing file, unknown axis, missing field); the message is one line."""


@dataclass
class SweepData:
    """Grid axes (in order) and grid-shaped result arrays of one sweep, with what the file says
    about them (``units``: name -> CF units; ``config``: the resolved config)."""

    axes: dict[str, np.ndarray]
    fields: dict[str, np.ndarray]
    codes: dict[int, str] = field(default_factory=lambda: dict(REGIME_NAMES))
    source: str = "sweep"
    refined: int = 0  # complete refinement levels in the file ``source`` (rfpt_jax.sweep.refine)
    units: dict[str, str] = field(default_factory=dict)
    config: dict = field(default_factory=dict)

    def need(self, name: str, hint: str = "") -> np.ndarray:
        """The field ``name``, else a :class:`PlotError` (with ``hint``; for a lean file, which
        fields its config stored)."""
        if name not in self.fields:
            output = self.config.get("output")
            stored = output.get("fields") if isinstance(output, dict) else None
            if stored is not None and not hint:
                hint = f" (a lean file: its config's output.fields stored {', '.join(sorted(self.fields))})"
            raise PlotError(f"{self.source} has no {name!r} dataset{hint}")
        return self.fields[name]

    def need_tail(self) -> np.ndarray:
        """The ``tail`` dataset, else how to get one: an open-loop sweep stores it on request
        (``run.store_tail``), a closed loop never (its time series are traces)."""
        if self.config.get("simulation"):
            return self.need(
                "tail", " (a closed-loop sweep stores no tail; its time series are traces: rfpt-plot trace)"
            )
        return self.need("tail", " (run the sweep with run.store_tail: true)")

    def label(self, name: str) -> str:
        """``name [units]`` (or the name alone where the file gives no units)."""
        unit = self.units.get(name)
        return f"{name} [{unit}]" if unit else name


Data = Union[str, Path, SweepData]


def from_arrays(axes: dict, results: dict, source: str = "sweep", config: Optional[dict] = None) -> SweepData:
    """Wrap ``sweep_to_arrays`` output (or continuation output with matching axes)."""
    return SweepData(
        {k: np.asarray(v, float) for k, v in axes.items()}, dict(results), source=source, config=dict(config or {})
    )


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


def _units_of(ds) -> Optional[str]:
    u = ds.attrs.get("units")
    return u.decode() if isinstance(u, bytes) else u


def load(path) -> SweepData:
    """Read a result file written by ``rfpt-sweep`` (README "HDF5 layout") into memory."""
    import yaml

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
            if hasattr(v, "shape") and v.shape[: reg.ndim] == reg.shape and k not in axes and k != "chunks_done"
        }
        units = {k: _units_of(f[k]) for k in [*axes, *fields] if _units_of(f[k])}
        codes = {int(k): v for k, v in json.loads(reg.attrs.get("codes", "{}")).items()} or dict(REGIME_NAMES)
        refined = level_count(f)
        try:
            config = yaml.safe_load(f.attrs.get("config", "")) or {}
        except yaml.YAMLError:
            config = {}
        if not bool(f.attrs.get("complete", True)):
            from rfpt_jax.io.storage import IncompleteResultWarning

            warnings.warn(
                f"{path} is incomplete: the sweep was interrupted or is still running; points not yet "
                "computed are hatched; finish it with rfpt-sweep CONFIG --resume",
                IncompleteResultWarning,
                stacklevel=2,
            )
    return SweepData(axes, fields, codes, source=str(path), refined=refined, units=units, config=config)


def _data(d: Data) -> SweepData:
    if isinstance(d, (str, Path)):
        return load(d)
    if isinstance(d, SweepData):
        return d
    return SweepData(dict(d.axes), dict(d.fields), dict(d.codes), source=d.source)  # an in-memory sweep (rj.sweep)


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


def grid_index(values: np.ndarray, value: float, name: str, nearest: bool = False) -> tuple[int, Optional[str]]:
    """Index of ``value`` on the axis ``values`` (relative tolerance 1e-6); with ``nearest`` the
    nearest value (and a note where it differs), else :class:`PlotError` naming the nearest.
    Grid values are shown to 7 significant digits (within the tolerance, so a value copied from
    a message is accepted)."""
    values = np.asarray(values, float)
    i = int(np.argmin(np.abs(values - value)))
    if np.isclose(values[i], value, rtol=1e-6, atol=1e-300):
        return i, None
    if nearest:
        return i, f"{name} = {value:.7g} is not a grid value: using the nearest, {name} = {values[i]:.7g}"
    raise PlotError(
        f"{name} = {value:.7g} is not a grid value of {name}; nearest: {values[i]:.7g} (or pass --nearest to snap)"
    )


def select_indices(
    data: SweepData, plotted, select: Optional[dict] = None, nearest: bool = False
) -> tuple[dict[str, int], list[str]]:
    """Grid index of every axis not in ``plotted``: that of ``select[axis]`` (a grid value, or
    the nearest with ``nearest=True``), else the first value (with a note). Raises
    :class:`PlotError` for an unknown axis or a value off the grid."""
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
            idx[name], note = grid_index(values, select[name], name, nearest)
            notes += [note] if note else []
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


def describe(config: dict) -> str:
    """``plant, map, sigmoid, steps`` of a resolved config (empty without one)."""
    if not config:
        return ""
    if config.get("map"):  # your own map: no controller
        return f"map {config['map'].get('module', '?')}, {(config.get('run') or {}).get('steps', '?')} steps"
    plant = (config.get("plant") or {}).get("name") or (config.get("plant") or {}).get("module") or "?"
    ctrl = config.get("controller") or {}
    sim = config.get("simulation")
    if sim:
        dt = float(sim.get("dt", 0) or 0)
        steps = int(round(float(sim.get("duration", 0)) / dt)) if dt else 0
        steps_text = f"{steps} cycles of {dt:g} s"
    else:
        steps_text = f"{(config.get('run') or {}).get('steps', '?')} steps"
    return f"{plant}, {ctrl.get('variant', '?')} map, {ctrl.get('sigmoid', '?')} sigmoid, {steps_text}"


def state_name(config: dict) -> str:
    """The name of the iterated state: ``x`` for your own map, ``r`` (the deformed input) for the RFPT maps."""
    return "x" if (config or {}).get("map") else "r"


def _title(data: SweepData, idx: dict[str, int], extra: str = "") -> str:
    fixed = ", ".join(f"{n} = {data.axes[n][i]:g}" for n, i in idx.items() if len(data.axes[n]) > 1)
    head = ", ".join(t for t in (describe(data.config), extra) if t)
    return "\n".join(t for t in (head, fixed) if t)


def is_log_spaced(values) -> bool:
    """Positive and geometrically (not arithmetically) spaced, at least 3 values."""
    v = np.asarray(values, float)
    if v.size < 3 or np.any(v <= 0):
        return False
    lin = np.allclose(np.diff(v), np.diff(v).mean(), rtol=1e-6, atol=0)
    dl = np.diff(np.log(v))
    return bool(np.allclose(dl, dl.mean(), rtol=1e-6, atol=0) and not lin)


def is_categorical(values) -> bool:
    """Few values (at most :data:`CATEGORICAL_MAX`): drawn as equal cells labelled by value."""
    return len(values) <= CATEGORICAL_MAX


def _edges(v: np.ndarray, log: bool) -> np.ndarray:
    v = np.log(v) if log else np.asarray(v, float)
    if v.size == 1:
        e = np.array([v[0] - 0.5, v[0] + 0.5]) if not log else np.array([v[0] - 0.1, v[0] + 0.1])
    else:
        mid = 0.5 * (v[1:] + v[:-1])
        e = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
    return np.exp(e) if log else e


@dataclass(frozen=True)
class _Axis:
    """Where the cells of one plotted axis go: ``centres``, ``edges``, and how it is drawn."""

    values: np.ndarray
    centres: np.ndarray
    edges: np.ndarray
    categorical: bool
    log: bool

    @classmethod
    def of(cls, values) -> "_Axis":
        values = np.asarray(values, float)
        if is_categorical(values):
            pos = np.arange(len(values), dtype=float)
            return cls(values, pos, np.arange(len(values) + 1) - 0.5, True, False)
        log = is_log_spaced(values)
        return cls(values, values, _edges(values, log), False, log)

    def apply(self, ax, which: str, label: str):
        """Scale, ticks and label of the ``which`` ("x" or "y") axis of ``ax``."""
        getattr(ax, f"set_{which}label")(label)
        if self.categorical:
            labels = [f"{v:.3g}" for v in self.values]
            crowded = which == "x" and sum(len(t) for t in labels) > 40
            getattr(ax, f"set_{which}ticks")(self.centres, labels, rotation=30 if crowded else 0)
        elif self.log:
            getattr(ax, f"set_{which}scale")("log")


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
    return xv, yv, z.reshape(len(xv), len(yv))


def _missing(data: SweepData, x, y, idx) -> Optional[np.ndarray]:
    """Mask (x, y) of the points not computed yet (regime -1), ``None`` where every point is."""
    if "regime" not in data.fields:
        return None
    _, _, reg = _grid_image(data, data.fields["regime"], x, y, idx)
    missing = reg < 0
    return missing if missing.any() else None


def _hatch_missing(fig, ax, xa: _Axis, ya: _Axis, missing: np.ndarray):
    cells = [
        Rectangle((xa.edges[i], ya.edges[j]), xa.edges[i + 1] - xa.edges[i], ya.edges[j + 1] - ya.edges[j])
        for i, j in zip(*np.nonzero(missing))
    ]
    ax.add_collection(PatchCollection(cells, facecolor="none", edgecolor="#999999", hatch="///", linewidth=0))
    fig.supxlabel(  # a figure label: the constrained layout makes room for it
        f"incomplete sweep: {int(missing.sum())} of {missing.size} points of this slice not computed "
        "(hatched); continue it with rfpt-sweep CONFIG --resume",
        fontsize=7,
        color="#b00000",
    )


def _draw_map(data, field_values, x, y, select, draw, nearest=False, extra_title=""):
    x, y = map_axes(data, x, y)
    idx, _ = select_indices(data, [x] + ([y] if y else []), select, nearest)
    xv, yv, z = _grid_image(data, field_values, x, y, idx)
    fig = Figure(figsize=(7.5, 5), layout="constrained")
    ax = fig.subplots()
    xa = _Axis.of(xv)
    ya = _Axis.of(yv) if y else _Axis(yv, np.zeros(1), np.array([-0.5, 0.5]), True, False)
    mesh = draw(ax, xa.edges, ya.edges, z.T)
    xa.apply(ax, "x", data.label(x))
    if y:
        ya.apply(ax, "y", data.label(y))
    else:
        ax.set_yticks([])
    missing = _missing(data, x, y, idx)
    if missing is not None:
        _hatch_missing(fig, ax, xa, ya, missing)
    ax.set_title(_title(data, idx, extra_title), fontsize=9)
    return fig, ax, mesh


def regime_map(
    data: Data,
    x: Optional[str] = None,
    y: Optional[str] = None,
    select: Optional[dict] = None,
    level: Optional[int] = None,
    nearest: bool = False,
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
        fine, extra = _refined_regimes(data, x, y, select, level, nearest)
        fig, ax, _ = _draw_map(fine, fine.fields["regime"].astype(float), x, y, None, draw, extra_title=extra)
    else:
        fig, ax, _ = _draw_map(data, data.need("regime").astype(float), x, y, select, draw, nearest, "regimes")
    handles = [Patch(color=REGIME_COLORS.get(n, "#cccccc"), label=f"{i} {n}") for i, n in enumerate(names)]
    fig.legend(handles=handles, loc="outside right center", fontsize=8, title="regime")
    return fig


def _refined_regimes(data: SweepData, x, y, select, level: int, nearest: bool) -> tuple[SweepData, str]:
    """The level-``level`` regime map over the plotted axes (others: length 1) and its title part."""
    from rfpt_jax.io.levels import level_regime_map as rasterise

    x, y = map_axes(data, x, y)
    idx, _ = select_indices(data, [x] + ([y] if y else []), select, nearest)
    reg, axes = rasterise(data.source, level, fixed=idx)
    with _open(data.source) as f:
        k = int(f["refined"].attrs["factor"]) ** level
    extra = f"regimes refined {k}x ({level} level{'s' * (level > 1)})"
    return SweepData(axes, {"regime": reg}, data.codes, data.source, units=data.units, config=data.config), extra


def lyapunov_range(lam: np.ndarray, regime: Optional[np.ndarray]) -> tuple[float, float]:
    """``(vmin, vmax)`` of the Lyapunov map: the :data:`LYAPUNOV_PERCENTILES` of the finite
    exponents of bounded (not divergent) points, widened to contain 0 on both sides."""
    lam = np.asarray(lam, float)
    ok = np.isfinite(lam)
    if regime is not None:
        ok &= (regime >= 0) & (regime != int(Regime.DIVERGENT))
    vals = lam[ok]
    if not vals.size:
        return -1.0, 1.0
    lo, hi = (float(v) for v in np.percentile(vals, LYAPUNOV_PERCENTILES))
    span = max(abs(lo), abs(hi), 1e-12)
    lo = min(lo, -1e-3 * span)
    hi = max(hi, 1e-3 * span)
    return lo, hi


def lyapunov_map(
    data: Data, x: Optional[str] = None, y: Optional[str] = None, select: Optional[dict] = None, nearest: bool = False
):
    """Largest Lyapunov exponent over ``x`` and ``y``: blue < 0 < red on a two-slope scale whose
    ends are robust percentiles of the bounded points (:func:`lyapunov_range`; values beyond
    them saturate), divergent points grey."""
    data = _data(data)
    lam = data.need("lyapunov").astype(float)
    reg = data.fields.get("regime")
    x_, y_ = map_axes(data, x, y)
    idx, _ = select_indices(data, [x_] + ([y_] if y_ else []), select, nearest)
    _, _, lam2 = _grid_image(data, lam, x_, y_, idx)
    reg2 = _grid_image(data, reg, x_, y_, idx)[2] if reg is not None else None
    vmin, vmax = lyapunov_range(lam2, reg2)
    cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad="#808080")
    norm = TwoSlopeNorm(vcenter=0.0, vmin=vmin, vmax=vmax)

    def draw(ax, xe, ye, z):
        return ax.pcolormesh(xe, ye, np.ma.masked_invalid(z), cmap=cmap, norm=norm, shading="flat")

    fig, ax, mesh = _draw_map(data, lam, x, y, select, draw, nearest, "largest Lyapunov exponent")
    unit = data.units.get("lyapunov")
    label = "largest Lyapunov exponent" + (f" [{unit}]" if unit else "")
    fig.colorbar(mesh, ax=ax, extend="both", label=f"{label}\n(grey: divergent; ends: percentiles of bounded points)")
    return fig


def _regime_colors(codes: np.ndarray, names: dict) -> list:
    return [REGIME_COLORS.get(names.get(int(c), ""), "#cccccc") for c in codes]


def bifurcation_diagram(
    data: Data,
    x: Optional[str] = None,
    select: Optional[dict] = None,
    component: int = 0,
    lyapunov: bool = True,
    nearest: bool = False,
):
    """Tail iterates of ``r[component]`` against axis ``x``, coloured by regime (thesis 4.1),
    with the largest Lyapunov exponent underneath. Divergent points are left out."""
    data = _data(data)
    tail = data.need_tail()
    x = x or next(iter(data.axes), None)
    if x is None:
        raise PlotError(f"{data.source} has no grid axes to plot against")
    idx, _ = select_indices(data, [x], select, nearest)
    if not 0 <= component < tail.shape[-1]:
        raise PlotError(f"component {component} out of range: r has {tail.shape[-1]} component(s)")
    xa = _Axis.of(data.axes[x])
    it = _slice(data, tail, [x], idx)[..., component]  # (n_x, tail_step)
    reg = _slice(data, data.need("regime"), [x], idx)
    show_lyap = lyapunov and "lyapunov" in data.fields
    fig = Figure(figsize=(7.5, 6 if show_lyap else 4), layout="constrained")
    axes = fig.subplots(
        2 if show_lyap else 1, 1, sharex=True, squeeze=False, height_ratios=[3, 1] if show_lyap else [1]
    )
    ax = axes[0, 0]
    keep = reg != int(Regime.DIVERGENT)
    xs = np.repeat(xa.centres[keep], it.shape[1])
    cols = np.repeat(np.array(_regime_colors(reg[keep], data.codes), dtype=object), it.shape[1])
    ax.scatter(xs, it[keep].ravel(), s=0.3 if not xa.categorical else 4, c=list(cols), linewidths=0, rasterized=True)
    unit = data.units.get("tail")
    s = state_name(data.config)
    name = f"{s}[{component}]" if tail.shape[-1] > 1 else s
    ax.set_ylabel(f"{name} (tail iterates)" + (f" [{unit}]" if unit else ""))
    present = sorted({int(c) for c in reg})
    ax.legend(
        handles=[
            Patch(color=REGIME_COLORS.get(data.codes.get(c, ""), "#ccc"), label=data.codes.get(c, str(c)))
            for c in present
        ],
        fontsize=8,
        loc="best",
    )
    ax.set_title(_title(data, idx, "bifurcation diagram"), fontsize=9)
    if show_lyap:
        lam = _slice(data, data.fields["lyapunov"], [x], idx)
        axes[1, 0].plot(xa.centres, lam, lw=0.8, color="k", marker="o" if xa.categorical else None, ms=3)
        axes[1, 0].axhline(0.0, color="grey", lw=0.5)
        lu = data.units.get("lyapunov")
        axes[1, 0].set_ylabel("Lyapunov exp." + (f" [{lu}]" if lu else ""))
    xa.apply(axes[-1, 0], "x", data.label(x))
    return fig


def attractor(data: Data, point: Optional[dict] = None, components: tuple[int, int] = (0, 1), nearest: bool = False):
    """Tail of one grid point: ``r[i]`` against ``r[j]`` for vector ``r`` (thesis Figs 3.4, 3.13),
    the return map ``r_{n+1}`` against ``r_n`` for scalar ``r``."""
    data = _data(data)
    tail = data.need_tail()
    idx, _ = select_indices(data, [], point, nearest)
    key = tuple(idx[n] for n in data.axes)
    pts = np.asarray(tail[key], float)  # (tail_step, r_dim)
    regime = data.codes.get(int(data.need("regime")[key]), "?")
    fig = Figure(figsize=(5.5, 5), layout="constrained")
    ax = fig.subplots()
    color = REGIME_COLORS.get(regime, "k")
    unit = data.units.get("tail")
    u = f" [{unit}]" if unit else ""
    s = state_name(data.config)
    if pts.shape[1] >= 2:
        i, j = components
        ax.scatter(pts[:, i], pts[:, j], s=2, color=color, linewidths=0)
        ax.set_xlabel(f"{s}[{i}]{u}")
        ax.set_ylabel(f"{s}[{j}]{u}")
    else:
        ax.scatter(pts[:-1, 0], pts[1:, 0], s=4, color=color, linewidths=0)
        lo, hi = np.nanmin(pts), np.nanmax(pts)
        ax.plot([lo, hi], [lo, hi], color="grey", lw=0.5)
        ax.set_xlabel(f"{s}_n{u}")
        ax.set_ylabel(f"{s}_(n+1){u}")
    where = ", ".join(f"{n} = {data.axes[n][i]:g}" for n, i in idx.items())
    head = describe(data.config)
    ax.set_title((f"{head}\n" if head else "") + f"{where}\n{regime}, {len(pts)} tail iterates", fontsize=9)
    return fig


# ---------------------------------------------------------------------------------------------
# closed-loop traces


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
    with _open(data) as f:
        return _trace_group(f, str(data), name, point)


def load_trace(
    data: Union[str, Path], point: Optional[dict] = None, name: Optional[str] = None
) -> tuple[str, dict[str, np.ndarray], dict]:
    """The trace ``traces/<name>/`` nearest to ``point`` (as :func:`trace` picks it): its name,
    every series as a float array, and the group attributes (parameter values)."""
    with _open(data) as f:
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

    with _open(path) as f:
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
