# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 03 The truncated linear sigmoid (thesis section 5.1)
#
# `s(x) = clip(x / eps, -1, 1)` (5.1), slope `s'(0) = 1/eps`, on the 4.1 problem (`K_c = -6`,
# `B_c = 1`, `Lam = 0.9`). Analytic slope `G'(r*) = 1 - 3.8 A_c / eps`. Regime maps over
# `(A_c, eps)` for a start inside the linear zone (`r0 = 3`) and far outside (`r0 = -10`), and
# the basins over `r0`. `RFPT_TINY=1` runs tiny grids.

# %%
import os

import numpy as np

import rfpt_jax as rj

TINY = os.environ.get("RFPT_TINY") == "1"
N, STEPS, TAIL = (16, 600, 100) if TINY else (241, 4000, 1000)


def run(grid, **plant):
    raw = {
        "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0, **plant},
        "controller": {"variant": "siso", "sigmoid": "truncated", "eps": 1.0, "K_c": -6.0, "B_c": 1.0, "Lam": 0.9},
        "run": {"steps": STEPS, "tail": TAIL},
        "grid": grid,
    }
    return rj.sweep_in_memory(rj.parse_config(raw))


GRID = {"A_c": {"logspace": [-2, 1, N]}, "eps": {"logspace": [-1, 1, N]}}
eps = np.logspace(-1, 1, 200)

# %%
maps = {}
for r0 in (3.0, -10.0):
    maps[r0] = data = run(GRID, r0=r0)
    fig = rj.plot.regime_map(data, "A_c", "eps")
    for g, style in ((0.0, "w--"), (-1.0, "k--")):
        fig.axes[0].plot((1 - g) * eps / 3.8, eps, style, lw=1.2, label=f"G'(r*) = {g:g}")
    fig.axes[0].set_title(f"truncated sigmoid, r0 = {r0:g}")
    fig.axes[0].legend(loc="lower right", fontsize=8)
    display(fig)  # noqa: F821

# %%
for r0, data in maps.items():
    spur = data.regime == rj.Regime.SPURIOUS
    print(
        f"r0 = {r0:g}: {data.counts()}; spurious points end exactly on -K_c = 6:",
        bool(np.all(data.fields["r_final"][spur] == 6.0)) if spur.any() else "none",
    )
A_grid, eps_grid = np.meshgrid(maps[3.0].axes["A_c"], maps[3.0].axes["eps"], indexing="ij")
slope = 1 - 3.8 * A_grid / eps_grid  # G'(r*) inside the linear zone
assert (maps[3.0].regime[(slope > 0.05) & (slope < 0.9)] == rj.Regime.MONOTONE).all()
assert (maps[3.0].regime[(slope < -0.05) & (slope > -0.95)] == rj.Regime.PRECURSOR).all()
spur = maps[-10.0].regime == rj.Regime.SPURIOUS
assert spur.any() and np.all(maps[-10.0].fields["r_final"][spur] == 6.0)

# %% [markdown]
# ## Basins over r0 (the thesis condition r_ini << -K_c), eps = 1

# %%
basins = run(
    {"r0": {"linspace": [-30, 15, N * 2]}, "A_c": {"logspace": [-2, 0.5, N]}},
)
fig = rj.plot.regime_map(basins, "r0", "A_c", {})
fig.axes[0].axvline(6.0, color="w", lw=1)
above = basins.axes["r0"] > 6.0
assert (basins.regime[above] == rj.Regime.DIVERGENT).all() and not (basins.regime[~above] == rj.Regime.DIVERGENT).any()
fig

# %% [markdown]
# ## What we see
#
# * Inside the linear zone (`r0 = 3`) the boundaries are those of `G'(r*) = 1 - 3.8 A_c / eps`,
#   as for the smooth sigmoids with `s'(0) = 1/eps` (section 5.1: the truncated sigmoid only
#   rescales `A_c` near the solution).
# * Something the thesis text does not say: from `r0 = -10` every setting with
#   `A_c |h(r0)| > eps` saturates at the first step, and a saturated step gives
#   `G = (r + K_c)(1 - 1) - K_c = -K_c` **exactly**: the orbit lands on the repulsive trivial
#   fixed point 6 and stays there in floating point (regime `spurious`), although `G'(r*)`
#   predicts convergence. The start matters as much as `A_c`.
# * The basins confirm "r_ini << -K_c": every start above `-K_c = 6` diverges; below it the
#   orbit stays bounded (solution, cycle, or the exact lock on 6 when saturated).
