"""The orbit (bifurcation) diagram: tail iterates against one grid axis coloured by regime, with
the Lyapunov exponent underneath (the thesis section 4.1 picture)."""

from __future__ import annotations

from typing import Optional

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.plot.continuation import curve_source, overlay_curves
from rfpt_jax.plot.data import Data, PlotError, as_data, select_indices, slice_grid, state_name, title_of
from rfpt_jax.plot.layout import PlotAxis
from rfpt_jax.plot.style import REGIME_COLORS, regime_colors


def bifurcation_diagram(
    data: Data,
    x: Optional[str] = None,
    select: Optional[dict] = None,
    component: int = 0,
    lyapunov: bool = True,
    nearest: bool = False,
    curves=None,
):
    """Tail iterates of ``r[component]`` against axis ``x``, coloured by regime (thesis 4.1),
    with the largest Lyapunov exponent underneath. Divergent points are left out. ``curves``
    (``True``: those of the file; or a path or a list of curves): the continued branches along
    ``x`` over the iterates, stable solid, unstable dashed, special points labelled (the stored
    point of each cycle)."""
    given, data = data, as_data(data)
    tail = data.need_tail()
    x = x or next(iter(data.axes), None)
    if x is None:
        raise PlotError(f"{data.source} has no grid axes to plot against")
    idx, _ = select_indices(data, [x], select, nearest)
    if not 0 <= component < tail.shape[-1]:
        raise PlotError(f"component {component} out of range: r has {tail.shape[-1]} component(s)")
    xa = PlotAxis.of(data.axes[x])
    it = slice_grid(data, tail, [x], idx)[..., component]  # (n_x, tail_step)
    reg = slice_grid(data, data.need("regime"), [x], idx)
    show_lyap = lyapunov and "lyapunov" in data.fields
    fig = Figure(figsize=(7.5, 6 if show_lyap else 4), layout="constrained")
    axes = fig.subplots(
        2 if show_lyap else 1, 1, sharex=True, squeeze=False, height_ratios=[3, 1] if show_lyap else [1]
    )
    ax = axes[0, 0]
    keep = reg != int(Regime.DIVERGENT)
    xs = np.repeat(xa.centres[keep], it.shape[1])
    cols = np.repeat(np.array(regime_colors(reg[keep], data.codes), dtype=object), it.shape[1])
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
    ax.set_title(title_of(data, idx, "bifurcation diagram"), fontsize=9)
    if show_lyap:
        lam = slice_grid(data, data.fields["lyapunov"], [x], idx)
        axes[1, 0].plot(xa.centres, lam, lw=0.8, color="k", marker="o" if xa.categorical else None, ms=3)
        axes[1, 0].axhline(0.0, color="grey", lw=0.5)
        lu = data.units.get("lyapunov")
        axes[1, 0].set_ylabel("Lyapunov exp." + (f" [{lu}]" if lu else ""))
    xa.apply(axes[-1, 0], "x", data.label(x))
    if curves is not None and curves is not False:  # (after the scale: the overlay keeps the limits)
        overlay_curves(ax, curve_source(curves, given, data), x, None, component, xaxis=xa if xa.categorical else None)
    return fig
