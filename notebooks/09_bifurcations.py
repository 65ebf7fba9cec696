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
# # 09 Bifurcations of the RFPT map (thesis section 4.1, Theses 1 and 3)
#
# The map of notebook 01, `G(r) = (r + K_c)(1 + s(A_c h)) - K_c` with `h = 1.9 (r - 4)` and
# `s(x) = x/(1+|x|)`, continued instead of sampled: the branch of `r* = 4` and its flip, the
# trivial fixed point `-K_c`, the period-doubling cascade to chaos, the period-3 window, and the
# flip curve in (`A_c`, `K_c`), drawn over the regime map. Every special point is confirmed by
# brute force (the attractor's period just below and above it). `RFPT_TINY=1` runs small grids.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import rfpt_jax as rj

TINY = os.environ.get("RFPT_TINY") == "1"
N_A, N_K, STEPS = (30, 7, 800) if TINY else (121, 19, 4000)
K_C = -6.0
BASE = {
    "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0},
    "controller": {"variant": "siso", "sigmoid": "rational", "K_c": K_C, "B_c": 1.0, "A_c": 0.2, "Lam": 0.9},
    "run": {"steps": STEPS, "tail": STEPS // 4},
}
BOUNDS = {"A_c": [0.01, 10.0]}
CURVES = [
    {"type": "fixed_points", "along": "A_c", "bounds": BOUNDS},  # r* = 4
    {"type": "fixed_points", "along": "A_c", "from": {"x": [6.0]}, "bounds": BOUNDS},  # -K_c
    {"type": "cascade", "along": "A_c", "depth": 5 if TINY else 7, "bounds": BOUNDS},
    {"type": "PD", "along": ["A_c", "K_c"], "bounds": {**BOUNDS, "K_c": [-20.0, -4.2]}},
    {"type": "fixed_points", "period": 3, "along": "A_c", "from": {"A_c": 1.7}, "bounds": {"A_c": [1.4, 2.2]}},
]
plan = rj.parse_config({**BASE, "curves": CURVES})
curves = rj.sweep_in_memory(plan)  # no grid: the curves alone
by_request = {i: [c for c in curves.curves if c.request == i] for i in range(len(CURVES))}
points = curves.special_points


def G(r, A_c, K_c=K_C):
    """The 4.1 map in NumPy (an independent reference for the brute-force checks)."""
    x = 1.9 * A_c * (r - 4.0)
    return (r + K_c) * (1.0 + x / (1.0 + np.abs(x))) - K_c


def attractor_period(A_c, K_c=K_C, transient=20000, max_period=64, tol=1e-8):
    """The period of the attractor reached from r0 = -10 (0: none up to max_period)."""
    r = -10.0
    for _ in range(transient):
        r = G(r, A_c, K_c)
    orbit = [r]
    for _ in range(2 * max_period):
        orbit.append(G(orbit[-1], A_c, K_c))
    orbit = np.array(orbit)
    for p in range(1, max_period + 1):
        if np.max(np.abs(orbit[p:] - orbit[:-p])) < tol:
            return p
    return 0


# %% [markdown]
# ## The branch of r* and its flip
# `G'(r*) = 1 - 3.8 A_c` at `K_c = -6`: the flip `G'(r*) = -1` is at `A_c = 2/3.8`. The sigmoid
# is `C^1` but not `C^2` at `r*`, so the engine labels the flip non-smooth (no normal form).

# %%
(branch,) = by_request[0]
flip = next(sp for sp in points if sp["label"] == "PD" and sp["period"] == 1 and abs(sp["x"][0] - 4.0) < 1e-9)
print(f"flip of r*: A_c = {flip['A_c']:.12f} (closed form {2 / 3.8:.12f}), smooth: {flip['smooth']}")
assert abs(flip["A_c"] - 2 / 3.8) < 1e-10 and not flip["smooth"]
assert np.allclose(branch.x[:, 0], 4.0, atol=1e-12)
A_branch = branch.params["A_c"]
inside = (A_branch >= BOUNDS["A_c"][0]) & (A_branch <= BOUNDS["A_c"][1])  # (the ends step just past a bound)
stable = branch.stable[inside]
A_inside = A_branch[inside]
assert stable[A_inside < 2 / 3.8 - 1e-6].all() and not stable[A_inside > 2 / 3.8 + 1e-6].any()
assert attractor_period(2 / 3.8 - 0.01) == 1 and attractor_period(2 / 3.8 + 0.01) == 2

# %% [markdown]
# ## The trivial fixed point -K_c repels for every A_c (Thesis 1)
# `G'(-K_c) = 1 + s(A_c h(-K_c)) > 1`, and `r < -K_c` implies `G(r) < -K_c` (the factor
# `1 + s` lies in (0, 2)): the orbit can never cross `-K_c`, which bounds the chaos from above.

# %%
(trivial,) = by_request[1]
assert np.allclose(trivial.x[:, 0], 6.0, atol=1e-12)
A_trivial = trivial.params["A_c"]
multiplier = trivial.multipliers[:, 0].real[(A_trivial >= BOUNDS["A_c"][0]) & (A_trivial <= BOUNDS["A_c"][1])]
assert (multiplier > 1.0).all()
print(f"-K_c = 6: multiplier from {multiplier.min():.4f} to {multiplier.max():.4f} over A_c in {BOUNDS['A_c']}")

# %% [markdown]
# ## The cascade to chaos (Thesis 3)

# %%
(cascade,) = curves.cascades
flips = cascade.flips
print("flips a_k:", np.array2string(flips, precision=10))
print("Feigenbaum ratio estimates delta_k:", np.array2string(cascade.deltas, precision=4))
print(f"accumulation point: A_c = {cascade.accumulation:.8f}")
assert abs(flips[0] - 2 / 3.8) < 1e-10 and np.all(np.diff(flips) > 0)
for k, a in enumerate(flips[:4]):  # brute force: period 2^k below the k-th flip, 2^(k+1) above
    gap = 0.2 * (flips[k + 1] - a) if k + 1 < len(flips) else 1e-4
    below, above = attractor_period(a - gap), attractor_period(a + gap)
    print(f"a_{k + 1} = {a:.10f}: period {below} below, {above} above")
    assert (below, above) == (2**k, 2 ** (k + 1))

# %% [markdown]
# ## The period-3 window
# A 3-cycle is born in a fold (LP) inside the chaos and loses stability in a flip; the thesis's
# `A_c = 2` (called chaotic in 4.1) lies just past that flip, on the stable 6-cycle.

# %%
window = [sp for sp in points if sp["period"] == 3 and sp["label"] in ("LP", "PD")]
fold = min((sp for sp in window if sp["label"] == "LP"), key=lambda sp: sp["A_c"])
flip3 = min((sp for sp in window if sp["label"] == "PD"), key=lambda sp: sp["A_c"])
print(f"period-3 fold at A_c = {fold['A_c']:.10f}, flip at A_c = {flip3['A_c']:.10f}")
assert attractor_period(fold["A_c"] + 1e-3) == 3 and attractor_period(fold["A_c"] - 1e-3) != 3
# (5e-3 off the flip: closer, the 3-cycle converges too slowly, |multiplier| ~ 1, to be told apart)
assert attractor_period(flip3["A_c"] - 5e-3) == 3 and attractor_period(flip3["A_c"] + 5e-3) == 6
assert flip3["A_c"] < 2.0 and attractor_period(2.0) == 6

# %% [markdown]
# ## The flip curve in (A_c, K_c)
# `G'(r*) = 1 + 1.9 A_c (4 + K_c) = -1`: the hyperbola `A_c (4 + K_c) = -2/1.9`.

# %%
(pd_curve,) = [c for c in by_request[3] if c.type == "PD"]
A_pd, K_pd = pd_curve.params["A_c"], pd_curve.params["K_c"]
err = np.max(np.abs(A_pd * (4 + K_pd) + 2 / 1.9))
print(f"flip curve: {len(pd_curve)} points, K_c from {K_pd.min():.2f} to {K_pd.max():.2f}, max error {err:.2e}")
assert err < 1e-9 and K_pd.min() < -19.9 and pd_curve.ends != ("newton_failed", "newton_failed")

# %% [markdown]
# ## The curves over the regime map

# %%
grid = {"A_c": {"logspace": [-2, 1, N_A]}, "K_c": {"linspace": [-20, -2, N_K]}}
rmap = rj.sweep_in_memory(rj.parse_config({**BASE, "grid": grid}))
fig = rj.plot.regime_map(rmap, "A_c", "K_c")
ax = fig.axes[0]
K = np.linspace(-20, -4.2, 200)
ax.plot(1 / (1.9 * np.abs(4 + K)), K, "w:", lw=2, label="G'(r*) = 0 (closed form)")
ax.plot(A_pd, K_pd, "k-", lw=2, label="flip curve (continued)")
ax.plot(flips, np.full(len(flips), K_C), "k|", ms=12, label="cascade flips")
ax.plot([fold["A_c"], flip3["A_c"]], [K_C, K_C], "m^", label="period-3 fold, flip")
ax.set_xlim(0.01, 10)
ax.legend(loc="lower left", fontsize=7)
A_grid, K_grid = np.meshgrid(rmap.axes["A_c"], rmap.axes["K_c"], indexing="ij")
slope = 1 + 1.9 * A_grid * (4 + K_grid)
assert (rmap.regime[(slope > 0.05) & (slope < 0.9)] == rj.Regime.MONOTONE).all()
assert (rmap.regime[(slope < -0.05) & (slope > -0.95)] == rj.Regime.PRECURSOR).all()
assert not np.isin(rmap.regime[slope < -1.05], [rj.Regime.MONOTONE, rj.Regime.PRECURSOR]).any()
fig

# %% [markdown]
# ## Bounded chaos between the repulsive fixed points (Thesis 1)

# %%
A_chaos = 1.45  # beyond the accumulation point, between the windows of periods 7 and 10
r = -10.0
for _ in range(5000):
    r = G(r, A_chaos)
orbit = [r]
for _ in range(5000):
    orbit.append(G(orbit[-1], A_chaos))
orbit = np.array(orbit)
lyap = np.mean(np.log(np.abs(np.gradient(orbit))))  # rough; the sweep's exponent below
chaos = rj.sweep_in_memory(rj.parse_config({**BASE, "grid": {"A_c": [A_chaos]}}))
print(
    f"A_c = {A_chaos:.4f}: orbit in [{orbit.min():.4f}, {orbit.max():.4f}], exponent {chaos.fields['lyapunov'][0]:.4f}"
)
assert orbit.max() < 6.0 and orbit.min() < 4.0 < orbit.max() and chaos.fields["lyapunov"][0] > 0
fig, ax = plt.subplots(figsize=(7, 2.5))
ax.plot(orbit[:200], ".-", lw=0.5, ms=2)
for level, name in ((4.0, "r* (repulsive)"), (6.0, "-K_c (repulsive)")):
    ax.axhline(level, color="grey", lw=0.8)
    ax.annotate(name, (0, level), fontsize=7)
ax.set(xlabel="n", ylabel="r_n", title=f"A_c = {A_chaos:.3f}: bounded chaos")

# %% [markdown]
# ## What we see
#
# * Thesis 3 as bifurcations: `G'(r*) = 0` is not a bifurcation (nothing changes stability; the
#   convergence only turns oscillating), so continuation cannot see it and it is drawn from its
#   closed form. The flip `G'(r*) = -1` is where `r*` loses stability, exactly on the hyperbola
#   `A_c (4 + K_c) = -2/1.9`. Past it the map does not turn chaotic at once: a cascade of
#   period doublings accumulates at the printed `A_c`, and only beyond it is the attractor chaotic,
#   interleaved with windows such as the period-3 one (which holds the thesis's `A_c = 2`).
# * Thesis 1: both fixed points repel beyond the flip, and the chaotic orbit stays below the
#   trivial fixed point `-K_c` (which it can never cross) while visiting both sides of `r*`.
