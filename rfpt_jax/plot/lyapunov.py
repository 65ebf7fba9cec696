"""The Lyapunov map: the largest exponent over two grid axes on a two-slope colour scale centred
on 0."""

from __future__ import annotations

from typing import Optional

import matplotlib
import numpy as np
from matplotlib.colors import TwoSlopeNorm

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.plot.continuation import overlay_map
from rfpt_jax.plot.data import Data, as_data, select_indices
from rfpt_jax.plot.layout import draw_map, grid_image, map_axes
from rfpt_jax.plot.style import LYAPUNOV_PERCENTILES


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
    data: Data,
    x: Optional[str] = None,
    y: Optional[str] = None,
    select: Optional[dict] = None,
    nearest: bool = False,
    curves=None,
):
    """Largest Lyapunov exponent over ``x`` and ``y``: blue < 0 < red on a two-slope scale whose
    ends are robust percentiles of the bounded points (:func:`lyapunov_range`; values beyond
    them saturate), divergent points grey; ``curves`` as for
    :func:`~rfpt_jax.plot.regime.regime_map`."""
    given, data = data, as_data(data)
    lam = data.need("lyapunov").astype(float)
    reg = data.fields.get("regime")
    x_, y_ = map_axes(data, x, y)
    idx, _ = select_indices(data, [x_] + ([y_] if y_ else []), select, nearest)
    _, _, lam2 = grid_image(data, lam, x_, y_, idx)
    reg2 = grid_image(data, reg, x_, y_, idx)[2] if reg is not None else None
    vmin, vmax = lyapunov_range(lam2, reg2)
    cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad="#808080")
    norm = TwoSlopeNorm(vcenter=0.0, vmin=vmin, vmax=vmax)

    def draw(ax, xe, ye, z):
        return ax.pcolormesh(xe, ye, np.ma.masked_invalid(z), cmap=cmap, norm=norm, shading="flat")

    fig, ax, mesh, plane = draw_map(data, lam, x, y, select, draw, nearest, "largest Lyapunov exponent")
    overlay_map(ax, plane, curves, given, data)
    unit = data.units.get("lyapunov")
    label = "largest Lyapunov exponent" + (f" [{unit}]" if unit else "")
    fig.colorbar(mesh, ax=ax, extend="both", label=f"{label}\n(grey: divergent; ends: percentiles of bounded points)")
    return fig
