"""The attractor of one grid point: its tail as a 2-D scatter of ``r`` (thesis Figs 3.4, 3.13),
or the return map ``r_{n+1}`` against ``r_n`` for scalar ``r``."""

from __future__ import annotations

from typing import Optional

import numpy as np
from matplotlib.figure import Figure

from rfpt_jax.plot.data import Data, as_data, describe, select_indices, state_name
from rfpt_jax.plot.style import REGIME_COLORS


def attractor(data: Data, point: Optional[dict] = None, components: tuple[int, int] = (0, 1), nearest: bool = False):
    """Tail of one grid point: ``r[i]`` against ``r[j]`` for vector ``r`` (thesis Figs 3.4, 3.13),
    the return map ``r_{n+1}`` against ``r_n`` for scalar ``r``."""
    data = as_data(data)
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
