"""Where the cells of a map go: categorical, linear or logarithmic axes, the pcolormesh of one
field over two grid axes, and the hatching of points a sweep has not computed yet."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from rfpt_jax.plot.data import PlotError, SweepData, select_indices, slice_grid, title_of
from rfpt_jax.plot.style import CATEGORICAL_MAX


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
class PlotAxis:
    """Where the cells of one plotted axis go: ``centres``, ``edges``, and how it is drawn."""

    values: np.ndarray
    centres: np.ndarray
    edges: np.ndarray
    categorical: bool
    log: bool

    @classmethod
    def of(cls, values) -> "PlotAxis":
        values = np.asarray(values, float)
        if is_categorical(values):
            pos = np.arange(len(values), dtype=float)
            return cls(values, pos, np.arange(len(values) + 1) - 0.5, True, False)
        log = is_log_spaced(values)
        return cls(values, values, _edges(values, log), False, log)

    def position(self, values) -> np.ndarray:
        """Where parameter ``values`` are drawn: themselves, or on a categorical axis the cell
        positions interpolated linearly between (and beyond) the grid values."""
        v = np.asarray(values, float)
        if not self.categorical or len(self.values) < 2:
            return v if not self.categorical else np.zeros_like(v) + self.centres[0]
        order = np.argsort(self.values)
        grid, pos = self.values[order], self.centres[order]
        inside = np.interp(v, grid, pos)
        below = pos[0] + (v - grid[0]) * (pos[1] - pos[0]) / (grid[1] - grid[0])
        above = pos[-1] + (v - grid[-1]) * (pos[-1] - pos[-2]) / (grid[-1] - grid[-2])
        return np.where(v < grid[0], below, np.where(v > grid[-1], above, inside))

    def apply(self, ax, which: str, label: str):
        """Scale, ticks and label of the ``which`` ("x" or "y") axis of ``ax``."""
        getattr(ax, f"set_{which}label")(label)
        if self.categorical:
            labels = [f"{v:.3g}" for v in self.values]
            crowded = which == "x" and sum(len(t) for t in labels) > 40
            getattr(ax, f"set_{which}ticks")(self.centres, labels, rotation=30 if crowded else 0)
        elif self.log:
            getattr(ax, f"set_{which}scale")("log")


class MapPlane(NamedTuple):
    """The plotted axes of a map: their names (``y`` None for a one-axis map) and cells."""

    x: str
    y: Optional[str]
    xa: PlotAxis
    ya: Optional[PlotAxis]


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


def grid_image(data: SweepData, values: np.ndarray, x, y, idx):
    plotted = [x] if y is None else [x, y]
    z = slice_grid(data, values, plotted, idx)
    xv = data.axes[x]
    yv = data.axes[y] if y else np.array([0.0])
    return xv, yv, z.reshape(len(xv), len(yv))


def _missing(data: SweepData, x, y, idx) -> Optional[np.ndarray]:
    """Mask (x, y) of the points not computed yet (regime -1), ``None`` where every point is."""
    if "regime" not in data.fields:
        return None
    _, _, reg = grid_image(data, data.fields["regime"], x, y, idx)
    missing = reg < 0
    return missing if missing.any() else None


def _hatch_missing(fig, ax, xa: PlotAxis, ya: PlotAxis, missing: np.ndarray):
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


def draw_map(data, field_values, x, y, select, draw, nearest=False, extra_title=""):
    x, y = map_axes(data, x, y)
    idx, _ = select_indices(data, [x] + ([y] if y else []), select, nearest)
    xv, yv, z = grid_image(data, field_values, x, y, idx)
    fig = Figure(figsize=(7.5, 5), layout="constrained")
    ax = fig.subplots()
    xa = PlotAxis.of(xv)
    ya = PlotAxis.of(yv) if y else PlotAxis(yv, np.zeros(1), np.array([-0.5, 0.5]), True, False)
    mesh = draw(ax, xa.edges, ya.edges, z.T)
    xa.apply(ax, "x", data.label(x))
    if y:
        ya.apply(ax, "y", data.label(y))
    else:
        ax.set_yticks([])
    missing = _missing(data, x, y, idx)
    if missing is not None:
        _hatch_missing(fig, ax, xa, ya, missing)
    ax.set_title(title_of(data, idx, extra_title), fontsize=9)
    return fig, ax, mesh, MapPlane(x, y, xa, ya if y else None)
