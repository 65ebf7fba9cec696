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
# # 01 Affine response, unbounded SISO RFPT (thesis section 4.1)
#
# `f(r) = r + 1`, `r_nom = 5`, P-type desired response `r_des = r_nom + 0.9 (r_nom - f)`, map
# (2.1) with `K_c = -6`, `B_c = 1`, sigmoid `x/(1+|x|)`, `r0 = -10`. Solution `r* = 4`, analytic
# slope `G'(r*) = 1 + (r* + K_c) A_c (1 + Lam) = 1 - 3.8 A_c`. `RFPT_TINY=1` runs tiny grids (CI).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import rfpt_jax as rj

TINY = os.environ.get("RFPT_TINY") == "1"
N_A, N_K, STEPS, TAIL = (24, 6, 600, 100) if TINY else (600, 91, 4000, 1000)
BASE = {
    "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0},
    "controller": {"variant": "siso", "sigmoid": "rational", "K_c": -6.0, "B_c": 1.0, "A_c": 0.2, "Lam": 0.9},
    "run": {"steps": STEPS, "tail": TAIL},
}


def run(grid, **run_opts):
    """Sweep ``grid`` over BASE in memory; returns (plan, result)."""
    plan = rj.parse_config({**BASE, "run": {**BASE["run"], **run_opts}, "grid": grid})
    return plan, rj.sweep_in_memory(plan)


# %% [markdown]
# ## The 4.1 sequence: monotone (A_c = 0.2), precursor oscillation (0.4), "chaotic" (2)

# %%
resolved, sequence = run({"A_c": [0.2, 0.4, 2.0]})
problem = resolved.problem
fig, ax = plt.subplots(figsize=(8, 3.5))
for A in (0.2, 0.4, 2.0):
    step = problem.map_fn({**resolved.base, "A_c": A})
    r = [np.array([-10.0])]
    for _ in range(60):
        r.append(np.asarray(step(r[-1])))
    ax.plot(np.ravel(r), ".-", lw=0.7, ms=3, label=f"A_c = {A}")
ax.axhline(4.0, color="grey", lw=0.5)
ax.set(xlabel="iteration n", ylabel="r_n", title="thesis 4.1: r* = 4")
ax.legend()
assert list(sequence.regime[:2]) == [rj.Regime.MONOTONE, rj.Regime.PRECURSOR]
assert sequence.regime[2] not in (rj.Regime.MONOTONE, rj.Regime.PRECURSOR)

# %% [markdown]
# ## Analytic slope against the measured convergence rate

# %%
_, conv = run({"A_c": {"linspace": [0.01, 0.52, N_A]}})
A = conv.axes["A_c"]
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(A, np.abs(1 - 3.8 * A), "k-", lw=1, label="|G'(r*)| = |1 - 3.8 A_c|")
ax.plot(A, conv.fields["convergence_rate"], "o", ms=3, label="fitted contraction factor")
ax.plot(A, np.exp(conv.fields["lyapunov"]), "x", ms=3, label="exp(Lyapunov exponent)")
ax.set(xlabel="A_c", ylabel="rate")
ax.legend()
err = np.abs(conv.fields["convergence_rate"] - np.abs(1 - 3.8 * A))
rate_error = float(np.nanmax(err[np.abs(1 - 3.8 * A) > 0.3]))
print("max |rate - |G'(r*)|| where |G'| > 0.3:", rate_error)
assert rate_error < 1e-5

# %% [markdown]
# ## Bifurcation diagram over A_c, Lyapunov exponent underneath
# Independent starts at `r0 = -10`, and continuation (each A_c starts where the previous ended).

# %%
_, bif = run({"A_c": {"linspace": [0.05, 3.0, N_A * 2]}}, store_tail=True)
rj.plot.bifurcation_diagram(bif, "A_c")

# %%
from dataclasses import replace  # noqa: E402

res_up = rj.continuation(replace(resolved.problem, store_tail=True), resolved.base, "A_c", bif.axes["A_c"])
same = np.mean(bif.fields["regime"] == res_up["regime"])
print(f"continuation vs independent: same regime at {100 * same:.0f}% of the A_c values")
assert same > 0.7
rj.plot.bifurcation_diagram(rj.plot.from_arrays({"A_c": bif.axes["A_c"]}, res_up, "continuation"), "A_c")

# %% [markdown]
# ## (A_c, K_c) regime map with the analytic boundaries
# `G'(r*) = 1 + (4 + K_c) 1.9 A_c`: `= 0` at `A_c = 1/(1.9 |4 + K_c|)` (monotone | precursor),
# `= -1` at `A_c = 2/(1.9 |4 + K_c|)` (precursor | period doubling).

# %%
_, rmap = run({"A_c": {"logspace": [-2, 1, N_A * 2]}, "K_c": {"linspace": [-20, -5, N_K]}})
fig = rj.plot.regime_map(rmap, "A_c", "K_c")
K = np.linspace(-20, -5, 200)
for g, style in ((0.0, "w--"), (-1.0, "k--")):
    fig.axes[0].plot((1 - g) / (1.9 * np.abs(4 + K)), K, style, lw=1.2, label=f"G'(r*) = {g:g}")
fig.axes[0].legend(loc="lower left", fontsize=8)
A_grid, K_grid = np.meshgrid(rmap.axes["A_c"], rmap.axes["K_c"], indexing="ij")
slope = 1 + (4 + K_grid) * 1.9 * A_grid
assert (rmap.regime[(slope > 0.05) & (slope < 0.9)] == rj.Regime.MONOTONE).all()  # slower: not settled in 600 steps
assert (rmap.regime[(slope < -0.05) & (slope > -0.95)] == rj.Regime.PRECURSOR).all()
fig

# %%
rj.plot.lyapunov_map(rmap, "A_c", "K_c")

# %%
counts = rmap.counts()
p6 = run({"A_c": [2.0]})[1]
print("regime counts:", counts)
print(
    "A_c = 2, K_c = -6: period",
    int(p6.fields["period"][0]),
    ", exponent",
    float(p6.fields["lyapunov"][0]),
    ", 0-1 K",
    float(p6.fields["zero_one"][0]),
)
assert int(p6.fields["period"][0]) == 6 and p6.fields["lyapunov"][0] < 0 and abs(p6.fields["zero_one"][0]) < 0.2

# %% [markdown]
# ## What we see
#
# * The thesis's sequence holds: monotone convergence to `r* = 4` at `A_c = 0.2`, precursor
#   oscillations at 0.4, no convergence at 2. The regime boundaries follow the analytic slope
#   exactly (`G'(r*) = 0` and `-1` drawn over the map), and the measured contraction factor
#   equals `|1 - 3.8 A_c|` to about 1e-6 where `|G'| > 0.3` (1e-2 near `G' = 0`, where only a
#   few steps lie above the rounding floor).
# * Beyond what the text says: at `A_c = 2, K_c = -6`, `x/(1+|x|)`, `r0 = -10` the orbit is a
#   **stable period-6 cycle** (negative exponent, 0-1 statistic near 0), not chaos; the chaotic
#   range above `A_c ~ 0.6` is interleaved with **periodic windows** (period-doubling cascade
#   after `G'(r*) = -1`, windows visible as gaps in the bifurcation diagram and as blue stripes
#   in the exponent map).
# * Continuation along `A_c` follows the same attractors as the independent starts here (the
#   attractor is unique in most of the range); differences show where several attractors coexist.
