"""Continued curves: one- and two-parameter bifurcation diagrams (:func:`curves`), and the
curves and labelled special points drawn over a regime map, a Lyapunov map or an orbit diagram
(:func:`overlay_curves`).

A curve source is a result file's path (its ``curves`` group, :mod:`rfpt_jax.io.curves`), a
loaded result (``rj.load_result(path)``), or a list of
:class:`~rfpt_jax.bifurcation.types.ContinuedCurve` and
:class:`~rfpt_jax.bifurcation.types.SpecialPoint` objects (a curve brings its own special points).

Drawing rules: on a one-parameter diagram a branch is drawn as its state component against its
parameter, solid where stable and dashed where not, split exactly at the special points on it;
special points are markers labelled ``LP``, ``PD``, ``NS``, ...; in a plane of two parameters a
curve of LP, PD or NS points is a line (colour by type) and every special point whose parameters
include both is a labelled marker. Nothing is recomputed: figures draw what the file holds (a
cycle's stored state is one point of the cycle).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, NamedTuple, Optional, Sequence, Union

import numpy as np
from matplotlib import patheffects
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from rfpt_jax.bifurcation.types import ContinuedCurve, SpecialPoint
from rfpt_jax.plot.data import PlotError, describe, open_file
from rfpt_jax.plot.layout import PlotAxis

#: line colour of a curve by its type (two-parameter curves) and of one-parameter branches
CURVE_COLORS = {"LP": "#e7298a", "PD": "#000000", "NS": "#1b9e77", "fixed_points": "#3a3a3a"}
#: marker of a special point by label (others: a diamond)
POINT_MARKERS = {"LP": "s", "PD": "o", "NS": "^", "BP": "X"}
NO_CURVES = (
    "{source} has no curves: add a curves: section to its config (e.g. curves: [{{type: fixed_points, "
    "along: A_c, bounds: {{A_c: [0.1, 3.0]}}}}]) and run rfpt-sweep CONFIG again"
)

LABEL_GAP = 12.0  #: display pixels between labelled special points

CurveSource = Union[str, Path, Sequence[Union[ContinuedCurve, SpecialPoint]], Any]


class Curves(NamedTuple):
    """The curves of a source and every special point (its own and those of its curves)."""

    curves: list[ContinuedCurve]
    points: list[SpecialPoint]
    source: str


def read(source: CurveSource) -> Curves:
    """The curves and special points of ``source`` (module docstring); a file without curves
    is a :class:`PlotError` saying how to add them."""
    if isinstance(source, (str, Path)):
        from rfpt_jax.io.curves import read_curves

        with open_file(source) as f:
            stored = read_curves(f)
        if not stored.curves:
            raise PlotError(NO_CURVES.format(source=source))
        return Curves(stored.curves, stored.special_points, str(source))
    if hasattr(source, "curves"):  # a loaded result (its special points are those of its curves)
        listed: Iterable = source.curves
    else:
        listed = source
    curves = [c for c in listed if isinstance(c, ContinuedCurve)]
    own = [p for p in listed if isinstance(p, SpecialPoint)]
    if not curves and not own:
        raise PlotError(NO_CURVES.format(source="the result"))
    return Curves(curves, own + [p for c in curves for p in c.special], "curves")


def curve_source(curves, given, data) -> CurveSource:
    """What a figure's ``curves`` argument names: ``True`` the curves of its data (``given``: an
    in-memory result with ``curves``, or the file ``data`` was read from), else the source itself
    (module docstring)."""
    if curves is not True:
        return curves
    if not isinstance(given, (str, Path)) and hasattr(given, "curves"):
        return list(given.curves)
    if not Path(data.source).is_file():
        raise PlotError(f"{data.source} is not a file: pass curves=PATH or a list of ContinuedCurve")
    return data.source


def _plane_curves(found: Curves, x: str, y: str) -> list[ContinuedCurve]:
    return [c for c in found.curves if len(c.along) == 2 and set(c.along) == {x, y}]


def _in_plane(points: Sequence[SpecialPoint], x: str, y: str) -> list[SpecialPoint]:
    return [p for p in points if x in p.params and y in p.params]


def _label(ax, px: float, py: float, text: str, color: str = "k") -> None:
    ax.annotate(
        text,
        (px, py),
        xytext=(4, 4),
        textcoords="offset points",
        fontsize=7,
        color=color,
        path_effects=[patheffects.withStroke(linewidth=2, foreground="white")],
    )


def _mark(ax, marks: Sequence[tuple[SpecialPoint, float, float]]) -> None:
    """A marker (by label) at each ``(point, x, y)`` of ``marks``, labelled with its label and,
    past period 1, the period; a label closer than :data:`LABEL_GAP` to one already placed
    (lower periods first: a cascade's deep flips crowd together) is left out. Call it once the
    axes' limits are set."""
    placed: list[np.ndarray] = []
    for p, px, py in sorted(marks, key=lambda m: m[0].period):
        if not (np.isfinite(px) and np.isfinite(py)):
            continue
        marker = POINT_MARKERS.get(p.label, "D")
        face = "white" if p.smooth else "#ffd92f"  # non-smooth points: yellow
        ax.plot([px], [py], marker=marker, ms=5, mfc=face, mec="k", mew=0.8, ls="none", zorder=5)
        at = ax.transData.transform((px, py))
        if all(np.hypot(*(at - q)) >= LABEL_GAP for q in placed):
            _label(ax, px, py, p.label if p.period == 1 else f"{p.label}{p.period}")
            placed.append(at)


def overlay_curves(
    ax,
    source: CurveSource,
    x: str,
    y: Optional[str] = None,
    component: int = 0,
    xaxis: Optional[PlotAxis] = None,
    yaxis: Optional[PlotAxis] = None,
) -> Curves:
    """Draw the curves of ``source`` over ``ax`` without changing its limits.

    With ``y`` (a map's plane): the two-parameter curves whose ``along`` are ``x`` and ``y`` as
    lines, and every special point with both parameters as a labelled marker. Without ``y`` (an
    orbit diagram along ``x``): the one-parameter branches along ``x``, ``x[component]`` of
    their state, stable solid and unstable dashed, with their special points. ``xaxis``,
    ``yaxis``: the figure's axes where they are categorical (values are placed between the
    cells). Returns what was read.
    """
    found = read(source)
    limits = ax.get_xlim(), ax.get_ylim()
    px = xaxis.position if xaxis is not None else np.asarray
    py = yaxis.position if yaxis is not None else np.asarray
    marks: list[tuple[SpecialPoint, float, float]] = []
    if y is not None:
        handles = []
        for c in _plane_curves(found, x, y):
            color = CURVE_COLORS.get(c.type, "k")
            ax.plot(px(c.params[x]), py(c.params[y]), color=color, lw=1.4, zorder=4)
            handles.append(Line2D([], [], color=color, lw=1.4, label=f"{c.type} curve, period {c.period}"))
        points = _in_plane(found.points, x, y)
        marks = list(zip(points, px([p.params[x] for p in points]), py([p.params[y] for p in points])))
        unique = {h.get_label(): h for h in handles}
        if unique:
            ax.legend(handles=list(unique.values()), fontsize=7, loc="upper right", framealpha=0.8)
    else:
        for c in found.curves:
            if c.along == (x,):
                marks += _branch(ax, c, component, px, py)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    _mark(ax, marks)
    return found


def overlay_map(ax, plane, curves, given, data) -> None:
    """The ``curves`` of a map figure (nothing for ``None``/``False``) in its ``plane``."""
    if curves is None or curves is False:
        return
    if plane.y is None:
        raise PlotError("curves are drawn over maps of two axes; this map has one (pass --y)")
    overlay_curves(ax, curve_source(curves, given, data), plane.x, plane.y, xaxis=plane.xa, yaxis=plane.ya)


class _Polyline(NamedTuple):
    s: np.ndarray  # parameter
    v: np.ndarray  # state component
    stable: np.ndarray  # per vertex; a special point takes the stability of neither side


def _with_points(c: ContinuedCurve, component: int) -> _Polyline:
    """The branch's vertices with its own special points inserted where they lie: next to their
    nearest step, on the side where stability changes (else on the nearer segment)."""
    (name,) = c.along
    s, v = np.asarray(c.params[name], float), np.asarray(c.x, float)[:, component]
    stable = np.asarray(c.stable, bool).astype(float)
    for p in sorted(c.special, key=lambda p: p.index, reverse=True):  # from the end: indices stay valid
        i = p.index
        if not (0 <= i < len(s)) or name not in p.params:
            continue
        ps, pv = float(p.params[name]), float(np.asarray(p.x, float).ravel()[component])
        at = i + 1 if _side(s, v, stable, i, (ps, pv)) > 0 else i  # inserted before ``at``
        s, v, stable = np.insert(s, at, ps), np.insert(v, at, pv), np.insert(stable, at, np.nan)
    return _Polyline(s, v, stable)


def _side(s, v, stable, i: int, point: tuple[float, float]) -> int:
    """-1 to insert ``point`` between steps ``i - 1`` and ``i``, +1 between ``i`` and ``i + 1``."""
    n = len(s)
    changes = [k for k in (-1, 1) if 0 <= i + k < n and stable[i + k] != stable[i]]
    if len(changes) == 1:
        return changes[0]

    def gap(j: int) -> float:  # distance from the point to the segment (j, j + 1)
        if not 0 <= j < n - 1:
            return np.inf
        a, d = np.array([s[j], v[j]]), np.array([s[j + 1] - s[j], v[j + 1] - v[j]])
        t = np.clip(np.dot(np.asarray(point) - a, d) / max(float(np.dot(d, d)), 1e-300), 0.0, 1.0)
        return float(np.hypot(*(a + t * d - np.asarray(point))))

    return -1 if gap(i - 1) <= gap(i) else 1


def _runs(stable: np.ndarray) -> list[tuple[int, int, bool]]:
    """``(first, last, stable)`` vertex ranges of equally drawn segments: a segment is stable
    where its ends are (a special point, NaN, counts as either), so a branch changes from solid
    to dashed exactly at the point where it loses stability."""
    ends = [(a, b) for a, b in zip(stable[:-1], stable[1:])]
    seg = [all(e == 1 for e in pair if not np.isnan(e)) for pair in ends]
    runs, first = [], 0
    for i in range(1, len(seg)):
        if seg[i] != seg[i - 1]:
            runs.append((first, i, seg[i - 1]))
            first = i
    if seg:
        runs.append((first, len(seg), seg[-1]))
    return runs


def _branch(
    ax, c: ContinuedCurve, component: int, px, py, color: Optional[str] = None
) -> list[tuple[SpecialPoint, float, float]]:
    """One branch: solid stable runs, dashed unstable runs; returns where its special points go."""
    line = _with_points(c, component)
    color = color or CURVE_COLORS["fixed_points"]
    for start, stop, stable in _runs(line.stable):
        sl = slice(start, stop + 1)
        ax.plot(px(line.s[sl]), py(line.v[sl]), color=color, lw=1.2, ls="-" if stable else "--", zorder=4)
    (name,) = c.along
    own = [p for p in c.special if name in p.params]
    xs = [p.params[name] for p in own]
    ys = [float(np.asarray(p.x, float).ravel()[component]) for p in own]
    return list(zip(own, px(xs), py(ys)))


def _diagrams(found: Curves, x: Optional[str], y: Optional[str]) -> list[tuple[str, ...]]:
    """The diagrams to draw: each parameter of the one-parameter branches, then each pair of the
    two-parameter curves, in the order met (filtered by ``x`` and ``y``)."""
    one: list[tuple[str, ...]] = list(dict.fromkeys(c.along for c in found.curves if len(c.along) == 1))
    two: list[tuple[str, ...]] = list(dict.fromkeys(c.along for c in found.curves if len(c.along) == 2))
    if y is not None:
        if x is None:
            raise PlotError("--y needs --x (the two parameters of a two-parameter diagram)")
        chosen = [a for a in two if set(a) == {x, y}]
        return [(x, y)] if chosen else []  # (x horizontal, whichever order the curve has)
    if x is not None:
        return [a for a in one if a == (x,)] + [a for a in two if a[0] == x]
    return one + two


def curves(
    source: CurveSource,
    x: Optional[str] = None,
    y: Optional[str] = None,
    component: int = 0,
):
    """One- and two-parameter bifurcation diagrams of the curves of ``source`` (a file path, a
    loaded result, or lists of curves and special points), one panel each.

    One-parameter panel (``along`` one parameter): ``x[component]`` against the parameter,
    stable solid, unstable dashed, special points labelled. Two-parameter panel: the LP, PD and
    NS curves in the plane, with every special point that has both parameters. ``x``: only the
    diagrams along ``x`` (and the planes whose first parameter it is); ``x`` and ``y``: the plane
    of ``x`` (horizontal) and ``y``.
    """
    found = read(source)
    diagrams = _diagrams(found, x, y)
    if not diagrams:
        have = ", ".join(" x ".join(a) for a in dict.fromkeys(c.along for c in found.curves))
        wanted = " x ".join(n for n in (x, y) if n)
        raise PlotError(f"{found.source} has no curves along {wanted}; curves along: {have}")
    fig = Figure(figsize=(7.5, 3.6 * len(diagrams) + 0.6), layout="constrained")
    axes = fig.subplots(len(diagrams), 1, squeeze=False)[:, 0]
    config = _config(source)
    for ax, along in zip(axes, diagrams):
        if len(along) == 1:
            _one_parameter(ax, found, along[0], component)
        else:
            _two_parameter(ax, found, *along)
    head = describe(config) if config.get("controller") or config.get("map") else str(config.get("name", ""))
    fig.suptitle((f"{head}\n" if head else "") + f"continued curves of {found.source}", fontsize=9)
    return fig


def _one_parameter(ax, found: Curves, name: str, component: int) -> None:
    branches = [c for c in found.curves if c.along == (name,)]
    dims = {int(np.shape(c.x)[1]) for c in branches}
    if component >= min(dims):
        raise PlotError(f"component {component} out of range: the state has {min(dims)} component(s)")
    marks = [m for c in branches for m in _branch(ax, c, component, np.asarray, np.asarray)]
    ax.autoscale_view()
    _mark(ax, marks)
    ax.set_xlabel(name)
    ax.set_ylabel(f"x[{component}]" if max(dims) > 1 else "x")
    ax.legend(
        handles=[
            Line2D([], [], color=CURVE_COLORS["fixed_points"], ls="-", label="stable"),
            Line2D([], [], color=CURVE_COLORS["fixed_points"], ls="--", label="unstable"),
        ],
        fontsize=7,
        loc="best",
    )
    ax.set_title(f"one-parameter diagram along {name}", fontsize=8)


def _two_parameter(ax, found: Curves, x: str, y: str) -> None:
    ax.autoscale(True)
    handles = {}
    for c in _plane_curves(found, x, y):
        color = CURVE_COLORS.get(c.type, "k")
        ax.plot(c.params[x], c.params[y], color=color, lw=1.4)
        label = f"{c.type} curve, period {c.period}"
        handles[label] = Line2D([], [], color=color, lw=1.4, label=label)
    points = _in_plane(found.points, x, y)
    ax.autoscale_view()
    _mark(ax, [(p, p.params[x], p.params[y]) for p in points])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.legend(handles=list(handles.values()), fontsize=7, loc="best")
    ax.set_title(f"two-parameter diagram in ({x}, {y})", fontsize=8)


def _config(source) -> dict:
    if isinstance(source, (str, Path)):
        import yaml

        with open_file(source) as f:
            try:
                return yaml.safe_load(f.attrs.get("config", "")) or {}
            except yaml.YAMLError:
                return {}
    return dict(getattr(source, "config", None) or {})
