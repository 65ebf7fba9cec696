"""The regime map: regime codes over two grid axes, categorical colours, a legend naming every
regime (the regime pictures of thesis sections 4.1 and 4.2); refined levels where the sweep used
``refine:``."""

from __future__ import annotations

from typing import Optional

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.plot.continuation import overlay_map
from rfpt_jax.plot.data import Data, PlotError, SweepData, as_data, open_file, select_indices
from rfpt_jax.plot.layout import draw_map, map_axes
from rfpt_jax.plot.style import REGIME_COLORS


def regime_map(
    data: Data,
    x: Optional[str] = None,
    y: Optional[str] = None,
    select: Optional[dict] = None,
    level: Optional[int] = None,
    nearest: bool = False,
    curves=None,
):
    """Regime codes over axes ``x`` and ``y`` (default: the first two grid axes); with
    ``curves`` (``True``: those of the file; or a path or a list of curves and special points)
    the continued curves in that plane and the labelled special points over the map
    (:func:`~rfpt_jax.plot.continuation.overlay_curves`).

    For a file with adaptive refinement (``refine:``) the map of refinement level ``level``
    (default: the finest complete one; 0: the coarse grid) over the plotted axes, the other axes
    held at their selected coarse values (:func:`rfpt_jax.io.levels.level_regime_map`).
    """
    given, data = data, as_data(data)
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
        fig, ax, _, plane = draw_map(fine, fine.fields["regime"].astype(float), x, y, None, draw, extra_title=extra)
    else:
        fig, ax, _, plane = draw_map(data, data.need("regime").astype(float), x, y, select, draw, nearest, "regimes")
    overlay_map(ax, plane, curves, given, data)
    handles = [Patch(color=REGIME_COLORS.get(n, "#cccccc"), label=f"{i} {n}") for i, n in enumerate(names)]
    fig.legend(handles=handles, loc="outside right center", fontsize=8, title="regime")
    return fig


def _refined_regimes(data: SweepData, x, y, select, level: int, nearest: bool) -> tuple[SweepData, str]:
    """The level-``level`` regime map over the plotted axes (others: length 1) and its title part."""
    from rfpt_jax.io.levels import level_regime_map as rasterise

    x, y = map_axes(data, x, y)
    idx, _ = select_indices(data, [x] + ([y] if y else []), select, nearest)
    reg, axes = rasterise(data.source, level, fixed=idx)
    with open_file(data.source) as f:
        k = int(f["refined"].attrs["factor"]) ** level
    extra = f"regimes refined {k}x ({level} level{'s' * (level > 1)})"
    return SweepData(axes, {"regime": reg}, data.codes, data.source, units=data.units, config=data.config), extra
