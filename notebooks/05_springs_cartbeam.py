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
# # 05 Chaos and its reduction: 2-DoF springs (3.1.1-3.1.2, 5.1.2) and the 3-DoF cart-beam MRAC (3.1.3-3.1.4)
#
# **2-DoF springs** (`configs/springs2dof*.yaml`): exact plant (3.2) with cubic
# springs, rough model (3.3) with 5th powers (`df/dr = diag(2, 4/3)` at every state), MIMO
# RFPT with `B = -1`, `K = 1e6` and the three `A_c` values `10^{-7.5, -6.5, -5.5}` combined by
# our voting rule (the thesis's weighting of [42] is not in the thesis), PID with `Lam = 6/s`
# (ours), 10^4 cycles of 1 ms. Figs 3.2-3.6 (the unbounded map in its non-convergent regime: the
# "strange attractor" of the required accelerations), 3.7-3.14 (bounded map (3.5),
# `K_s = 15 m/s^2`), 5.1-5.21 (truncated sigmoid (5.1), `eps = 1, 1.6, 2.4`). The bounded map with
# `K_s = 1.5e9` is the unbounded (2.3) to rounding, so one compiled problem serves both.
#
# **3-DoF cart + beam + hamper** (`configs/cartbeam3dof.yaml`): fully actuated,
# reference model (`M^ = 60, m^ = 20, L^ = 2.5, Th^ = 50, g^ = 8`) as the MRAC inverse model,
# bounded RFPT `K_s = 600, K_c = 7000, B_c = -1`, fixed `A_c = 3e-5` (the thesis tunes "in case
# of necessity", rule not given), the response observed with zero-mean Gaussian noise (0.1, ours).
# Figs 3.16-3.25 and a sweep over `(A_c, noise)`. Runs go through
# `rfpt_jax.sweep.runner.sweep_to_file` (as `rfpt-sweep`) with the traces stored in the result files.
# `RFPT_TINY=1` runs 2.5 s and small grids.

# %%
import json
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import rfpt_jax
from rfpt_jax import plot
from rfpt_jax.config.schema import load_config
from rfpt_jax.sweep.runner import sweep_to_file
from rfpt_jax.sweep.traces import trace_run

TINY = os.environ.get("RFPT_TINY") == "1"
CONFIGS = Path(rfpt_jax.__file__).resolve().parents[1] / "configs"
OUT = Path(tempfile.mkdtemp(prefix="rfpt_nb05_"))
A_THESIS, A_SHIFT = 10**-6.5, 1e-5  # centre of the thesis grid; the grid shifted up by 10^1.5
SHORT = ["simulation.duration=2.5"] if TINY else []


def run(config, name, grid, traces, *extra):
    """Sweep ``config`` (with ``grid`` and ``traces`` replaced) into OUT/name.h5; returns the
    resolved config, the sweep data and the stored traces (series, parameters, per-point results)."""
    res = load_config(CONFIGS / config, SHORT + [f"grid={json.dumps(grid)}", f"traces={json.dumps(traces)}", *extra])
    path = OUT / f"{name}.h5"
    print(sweep_to_file(res, path, force=True).text())
    data = plot.load(path)
    out = []
    for i in range(len(traces)):
        _, tr, attrs = plot.load_trace(path, name=str(i))
        idx = np.unravel_index(int(attrs["grid_index"]), data.fields["regime"].shape)
        out.append((tr, json.loads(attrs["params"]), {k: v[idx] for k, v in data.fields.items()}))
    return res, data, path, out


def g2(a):
    return np.array2string(np.asarray(a), formatter={"float_kind": lambda v: f"{v:.2g}"})


def jumps(x):
    """RMS of the second difference per column: the size of the cycle-to-cycle chattering."""
    return np.sqrt(np.mean(np.diff(x, 2, axis=0) ** 2, axis=0))


# %% [markdown]
# ## Springs: unbounded (K_s = 1.5e9) and bounded (K_s = 15) on the thesis grid and the shifted grid

# %%
A_AXIS = {"logspace": [-7.5, -4.5, 4 if TINY else 13]}
# K_s = 15 * 10^k up to 1.5e9 (= the unbounded (2.3) to rounding: |B~ K| stays below 1e3)
L15 = float(np.log10(15.0))
KS = {"logspace": [L15, L15 + 8, 3]} if TINY else {"logspace": [L15 - 1, L15 + 8, 10]}
SPR_TRACES = [dict(A_c=A_THESIS, K_s=1.5e9), dict(A_c=A_THESIS, K_s=15.0), dict(A_c=A_SHIFT, K_s=15.0)]
res_s, spr, spr_path, spr_tr = run("springs2dof_bounded.yaml", "springs", {"A_c": A_AXIS, "K_s": KS}, SPR_TRACES)
T_EVAL = res_s.cfg.simulation.transient
(unb, p_unb, r_unb), (bnd, _, r_bnd), (shf, _, r_shf) = spr_tr
t = unb["t"]
ev = t >= T_EVAL
for lab, (tr, _, r) in zip(("unbounded, thesis grid", "K_s = 15, thesis grid", "K_s = 15, grid x 10^1.5"), spr_tr):
    print(
        f"{lab}: regime {spr.codes[int(r['regime'])]}, exponent {r['lyapunov']:.1f}/s, tracking RMS "
        f"{np.round(1e3 * r['tracking_rms'], 2)} mm (non-adaptive: {r['tracking_rms_baseline']}), response error RMS "
        f"{r['response_error_rms']:.3g} m/s^2, jumps of r {np.round(jumps(tr['r'][ev]), 3)} m/s^2"
    )
# where the bound acts: |B~ K| = K sig(A_i |h|) against K_s, for the largest grid value A_3 = 10^-5.5
h = np.linalg.norm(unb["f"][:-1] - unb["r_des"][1:], axis=1)  # h of the map at cycle n: f_{n-1} - r_Des_n
grid = np.asarray(res_s.cfg.tuning.A_grid)
A_3 = p_unb["A_c"] * grid[-1] / np.exp(np.mean(np.log(grid)))  # the rigid grid around the point's A_c
y = abs(p_unb["K_c"]) * A_3 * h
y_ev = y[t[1:] >= T_EVAL]
print(
    f"unbounded, thesis grid: K A_3 |h| median {np.median(y_ev):.2g}, max {y_ev.max():.2g} for t >= {T_EVAL:g} s "
    f"(max {y.max():.3g} in the first cycles); with K_s = 15 the largest step would shrink by "
    f"{100 * (1 - 15 * (y_ev.max() / 15) / (1 + y_ev.max() / 15) / y_ev.max()):.0f} %"
)

# %% [markdown]
# ### Tracking, response error (Figs 3.2, 3.3, 3.6, 3.7)

# %%
fig, ax = plt.subplots(1, 3, figsize=(15, 3.4))
for j, c in enumerate("kb"):
    ax[0].plot(t, unb["y_nominal"][:, j], color="orange", lw=2.5, alpha=0.6)
    ax[0].plot(t, unb["y"][:, j], color=c, lw=0.8, label=f"q{j + 1}")
ax[1].semilogy(t, np.abs(unb["f"] - unb["r_des"]), lw=0.5)
for j in range(2):
    ax[2].plot(t, 1e3 * (unb["y_nominal"] - unb["y"])[:, j], lw=0.7, label=f"q{j + 1}, unbounded")
    ax[2].plot(t, 1e3 * (shf["y_nominal"] - shf["y"])[:, j], "--", lw=0.7, label=f"q{j + 1}, K_s = 15, shifted grid")
ax[0].set(title="tracking, unbounded (Fig 3.2)", xlabel="t [s]", ylabel="[m]")
ax[1].set(title="|response error| f - r_Des (Fig 3.3)", xlabel="t [s]", ylabel="[m/s^2]")
lim = 1.5e3 * max(np.abs((tr["y_nominal"] - tr["y"])[ev]).max() for tr in (unb, shf))
ax[2].set(title="tracking error (Figs 3.6, 3.7)", xlabel="t [s]", ylabel="[mm]", ylim=(-lim, lim))
for a in ax[::2]:
    a.legend(fontsize=7)
sec = np.floor(t).astype(int)
print(
    "|response error| RMS per second [m/s^2], unbounded:",
    [
        round(float(np.sqrt(np.mean(np.sum((unb["f"] - unb["r_des"])[sec == k] ** 2, axis=1)))), 3)
        for k in np.unique(sec)
    ],
)

# %% [markdown]
# ### The "strange attractor" of the required accelerations (Figs 3.4, 3.5, 3.13, 3.14)
# `r_n = q''Req(n)` over the evaluation window; the excerpt joins 40 consecutive points.


# %%
def fine(r, n=25):
    """``r`` minus its centred moving mean over ``n`` cycles: the fine structure without the slow drift."""
    k = np.ones(n) / n
    return np.stack([c[n // 2 : len(c) - n // 2] - np.convolve(c, k, "valid") for c in r.T], axis=1)


fig, ax = plt.subplots(2, 3, figsize=(15, 9), layout="constrained")
for j, (tr, lab) in enumerate(
    (
        (unb, "unbounded, thesis grid (Fig 3.4)"),
        (bnd, "K_s = 15, thesis grid (Fig 3.13)"),
        (shf, "K_s = 15, shifted grid"),
    )
):
    r = tr["r"][ev]
    ax[0, j].scatter(r[:, 0], r[:, 1], s=0.5, c=tr["t"][ev], cmap="viridis", linewidths=0)
    ax[0, j].set(title=lab, xlabel="q1''Req [m/s^2]", ylabel="q2''Req [m/s^2]")
    ex = r[len(r) // 2 : len(r) // 2 + 40]
    inset = ax[0, j].inset_axes([0.62, 0.62, 0.36, 0.36])
    inset.plot(ex[:, 0], ex[:, 1], ".-", lw=0.4, ms=2, color="r")
    inset.tick_params(labelsize=5)
    d = fine(r)
    ax[1, j].scatter(d[:, 0], d[:, 1], s=0.5, c=tr["t"][ev][12:-12], cmap="viridis", linewidths=0)
    ax[1, j].set(title="r - 25-cycle moving mean (Figs 3.5, 3.14)", xlabel="q1''Req [m/s^2]", ylabel="q2''Req [m/s^2]")
for lab, tr in (("unbounded", unb), ("K_s = 15", bnd), ("K_s = 15 shifted", shf)):
    print(
        f"{lab}: median |r_n - r_(n-1)| {np.median(np.linalg.norm(np.diff(tr['r'][ev], axis=0), axis=1)):.3g} m/s^2, "
        f"fine-structure RMS (q1'', q2'') {g2(np.sqrt(np.mean(fine(tr['r'][ev]) ** 2, axis=0)))} m/s^2"
    )

# %% [markdown]
# ### Accelerations, voting weights and forces with K_s = 15 (Figs 3.8-3.12)

# %%
fig, ax = plt.subplots(2, 2, figsize=(14, 7), layout="constrained")
zoom = (t >= T_EVAL + 0.5) & (t <= T_EVAL + 0.7)
for k, (lab, ls) in {"r_des": ("desired", "-"), "f": ("realized", "--"), "r": ("required", ":")}.items():
    for j in range(2):
        ax[0, 0].plot(t, shf[k][:, j], ls, lw=0.8, label=f"q{j + 1}'' {lab}")
ax[0, 0].set(xlabel="t [s]", ylabel="[m/s^2]", ylim=np.percentile(shf["r"][ev], [0.5, 99.5]) * 1.3)
req = ax[0, 1].twinx()
for j, c in enumerate("kb"):
    ax[0, 1].plot(t[zoom], shf["r_des"][zoom, j], "-", color=c, lw=0.8, label=f"q{j + 1}'' desired")
    ax[0, 1].plot(t[zoom], shf["f"][zoom, j], "--", color=c, lw=0.8, label=f"q{j + 1}'' realized")
    req.plot(
        t[zoom], shf["r"][zoom, j], ":", color="r" if j == 0 else "m", lw=0.8, label=f"q{j + 1}'' required (right)"
    )
ax[0, 1].set(xlabel="t [s]", ylabel="desired, realized [m/s^2]")
req.set_ylabel("required [m/s^2]")
req.legend(fontsize=6, loc="lower right")
ax[0, 0].set_title("K_s = 15, shifted grid: accelerations (Fig 3.10)")
ax[0, 1].set_title("zoomed (Fig 3.11)")
ax[0, 1].legend(fontsize=6, ncol=2, loc="upper left")
for i, c in enumerate("kbg"):
    ax[1, 0].plot(t, bnd["weights"][:, i], color=c, lw=0.4, label=f"A_{i + 1}, thesis grid")
ax[1, 0].set(title="voting weights, K_s = 15 (Fig 3.12)", xlabel="t [s]")
ax[1, 0].legend(fontsize=7)
ax[1, 1].plot(t, shf["u_exerted"], lw=0.7)
ax[1, 1].set(
    title="driving forces, K_s = 15, shifted grid (Fig 3.9)",
    xlabel="t [s]",
    ylabel="[N]",
    ylim=np.percentile(shf["u_exerted"][ev], [0, 100]) * 1.2,
)
print("mean voting weights (thesis grid, K_s = 15):", np.round(bnd["weights"][ev].mean(axis=0), 3))
for lab, tr in (("unbounded, thesis grid", unb), ("K_s = 15, thesis grid", bnd), ("K_s = 15, shifted grid", shf)):
    Q = tr["u_exerted"][ev]
    print(f"{lab}: force 2nd-difference RMS / force RMS (Q1, Q2) {g2(jumps(Q) / np.sqrt(np.mean(Q**2, axis=0)))}")

# %% [markdown]
# ### Regimes over (A_c, K_s): the bound acts only where the deformation is large

# %%
display(plot.regime_map(spr, "A_c", "K_s"))  # noqa: F821  (IPython)
plot.lyapunov_map(spr, "A_c", "K_s")

# %%
A, Ks = spr.axes["A_c"], spr.axes["K_s"]
for j, k in enumerate(Ks):
    reg = spr.fields["regime"][:, j]
    print(
        f"K_s = {k:g}: "
        + ", ".join(
            f"{a:.2g}: {spr.codes[int(c)]} ({lam:+.0f}/s)" for a, c, lam in zip(A, reg, spr.fields["lyapunov"][:, j])
        )
    )

# %% [markdown]
# ## Springs, truncated sigmoid (5.1) (5.1.2): eps = 1, 1.6, 2.4 against x/(1+|x|) (K_s = 15)

# %%
EPS = [1.0, 1.6, 2.4]
res_t = load_config(CONFIGS / "springs2dof_truncated.yaml", SHORT + ["grid={}", "traces=[]"])
p_t = dict(res_t.base, A_c=A_THESIS, K_s=15.0)  # as the stored K_s = 15 trace of the thesis grid
trc_tr = [(trace_run(res_t.problem(), dict(p_t, eps=e)), None, None) for e in EPS]  # one compilation
fig, ax = plt.subplots(1, 3, figsize=(15, 3.4), layout="constrained")
rows = [("rational", bnd)] + [(f"truncated eps = {e:g}", tr) for e, (tr, _, _) in zip(EPS, trc_tr)]
for lab, tr in rows:
    ax[0].plot(t, 1e3 * (tr["y_nominal"] - tr["y"])[:, 0], lw=0.7, label=lab)
    ax[2].plot(t, tr["weights"][:, 2], lw=0.5, label=lab)
    w = tr["t"] >= T_EVAL
    print(
        f"{lab}: tracking RMS {np.round(1e3 * np.sqrt(np.mean((tr['y_nominal'] - tr['y'])[w] ** 2, axis=0)), 2)} mm, "
        f"response error RMS {np.round(np.sqrt(np.mean((tr['f'] - tr['r_des'])[w] ** 2, axis=0)), 3)} m/s^2, "
        f"weights' 2nd-difference RMS {np.linalg.norm(jumps(tr['weights'][w])):.2g}, "
        f"forces' {g2(jumps(tr['u_exerted'][w]))} N"
    )
for e, (tr, _, _) in zip(EPS, trc_tr):
    ax[1].plot(t, tr["weights"][:, 0], lw=0.5, label=f"eps = {e:g}")
ax[0].set(title="q1 tracking error (Figs 5.x)", xlabel="t [s]", ylabel="[mm]", ylim=(-12, 12))
ax[1].set(title="weight of A_1 = 10^-7.5", xlabel="t [s]")
ax[2].set(title="weight of A_3 = 10^-5.5", xlabel="t [s]")
for a in ax:
    a.legend(fontsize=7)

# %% [markdown]
# ## 3-DoF cart-beam MRAC under observation noise (Figs 3.16-3.25)

# %%
CB_GRID = (
    {"A_c": {"logspace": [-6, -4, 3]}, "noise": [0.0, 0.1]}
    if TINY
    else {"A_c": {"logspace": [-6, -4, 9]}, "noise": [0.0, 0.1, 0.3, 1.0]}
)
res_c, cb, _, cb_tr = run(
    "cartbeam3dof.yaml", "cartbeam", CB_GRID, [dict(A_c=3e-5, noise=0.1), dict(A_c=3e-5, noise=0.0)]
)
(cbt, _, r_cb), (cbq, _, r_q) = cb_tr
tc, evc = cbt["t"], cbt["t"] >= res_c.cfg.simulation.transient
print(
    f"A_c = {cbt['A_c'][0]:.2g}, noise 0.1: regime {cb.codes[int(r_cb['regime'])]} (chatter index {r_cb['chatter_index']:.2f}; "
    f"noise 0: {cb.codes[int(r_q['regime'])]}, {r_q['chatter_index']:.2f}), exponent {r_cb['lyapunov']:.1f}/s, tracking RMS "
    f"{r_cb['tracking_rms']} against {r_cb['tracking_rms_baseline']} non-adaptive "
    f"({np.round(r_cb['tracking_rms_baseline'] / r_cb['tracking_rms'], 0)}x)"
)
rec = np.mean(np.abs(cbt["u_recalculated"] - cbt["u_desired"])[evc], axis=0)
exe = np.mean(np.abs(cbt["u_exerted"] - cbt["u_desired"])[evc], axis=0)
print("mean |Q_Rec - Q_Des|", np.round(rec, 1), "vs |Q - Q_Des|", np.round(exe, 1), "[N m, N m, N]")
for lab, tr in (("noise 0.1", cbt), ("noise 0", cbq)):
    Q = tr["u_exerted"][evc]
    print(f"{lab}: force 2nd-difference RMS / force RMS {g2(jumps(Q) / np.sqrt(np.mean(Q**2, axis=0)))}")

# %%
fig, ax = plt.subplots(2, 3, figsize=(16, 7.5), layout="constrained")
for j, c in enumerate("kbg"):
    ax[0, 0].plot(tc, cbt["y_nominal"][:, j], color=c, lw=2.5, alpha=0.4)
    ax[0, 0].plot(tc, cbt["y"][:, j], color=c, lw=0.8, label=f"q{j + 1}")
    ax[0, 1].plot(cbt["y"][:, j], cbt["state"][:, 3 + j], color=c, lw=0.8, label=f"q{j + 1}")
    ax[0, 2].plot(tc, 1e3 * (cbt["y_nominal"] - cbt["y"])[:, j], color=c, lw=0.6, label=f"q{j + 1}")
    ax[1, 0].plot(tc, cbt["f"][:, j], color=c, lw=0.3, alpha=0.5)
    ax[1, 0].plot(tc, cbt["r_des"][:, j], color=c, lw=0.8, label=f"q{j + 1}'' desired (observed: thin)")
ax[0, 0].set(title="nominal (thick) and simulated (Fig 3.16)", xlabel="t [s]")
ax[0, 1].set(title="phase trajectories (Fig 3.17)", xlabel="q", ylabel="q'")
ax[0, 2].set(title="tracking error (Fig 3.22)", xlabel="t [s]", ylabel="[mrad, mm]")
ax[1, 0].set(title="accelerations (Fig 3.19)", xlabel="t [s]")
zoom = (tc >= 5.0) & (tc <= 5.2) if not TINY else (tc >= 1.5) & (tc <= 1.7)
for k, (lab, ls) in {
    "u_desired": ("reference", "-"),
    "u_recalculated": ("recalculated", ":"),
    "u_exerted": ("exerted", "--"),
}.items():
    for j, c in enumerate("kbg"):
        ax[1, 1].plot(tc, cbt[k][:, j], ls, color=c, lw=0.7, label=f"Q{j + 1} {lab}")
        ax[1, 2].plot(tc[zoom], cbt[k][zoom, j], ls, color=c, lw=0.8)
ax[1, 1].set(title="forces (Fig 3.21)", xlabel="t [s]")
ax[1, 2].set(title="zoomed (Fig 3.20)", xlabel="t [s]")
for a in (ax[0, 0], ax[0, 1], ax[0, 2], ax[1, 0]):
    a.legend(fontsize=6)
ax[1, 1].legend(fontsize=5, ncol=3)

# %%
fig, ax = plt.subplots(1, 3, figsize=(15, 4.3))
Q = cbt["u_exerted"][evc]
for a, (i, j) in zip(ax, ((0, 1), (1, 2), (2, 0))):
    a.plot(Q[:, i], Q[:, j], lw=0.3, color="k")
    a.set(xlabel=f"Q{i + 1}", ylabel=f"Q{j + 1}", title=f"Q{i + 1}-Q{j + 1} projection (Figs 3.23-3.25)")
    ex = Q[len(Q) // 2 : len(Q) // 2 + 60]
    inset = a.inset_axes([0.6, 0.6, 0.38, 0.38])
    inset.plot(ex[:, i], ex[:, j], ".-", lw=0.4, ms=2, color="r")
    inset.tick_params(labelsize=5)

# %%
display(plot.regime_map(cb, "A_c", "noise"))  # noqa: F821
A_cb, noise = cb.axes["A_c"], cb.axes["noise"]
trk = np.linalg.norm(cb.fields["tracking_rms"], axis=-1)
fig, ax = plt.subplots(figsize=(7, 3.5))
for j, nz in enumerate(noise):
    ax.loglog(A_cb, trk[:, j], "o-", ms=3, label=f"noise {nz:g}")
ax.axhline(float(np.linalg.norm(cb.fields["tracking_rms_baseline"][0, 0])), color="k", lw=1, label="non-adaptive")
ax.set(xlabel="A_c", ylabel="|tracking RMS|")
ax.legend(fontsize=7)
for j, nz in enumerate(noise):
    print(
        f"noise {nz:g}: |tracking RMS| " + ", ".join(f"{a:.2g}: {v:.2g}" for a, v in zip(A_cb, trk[:, j])),
        "; regimes",
        [cb.codes[int(c)] for c in cb.fields["regime"][:, j]],
    )

# %% [markdown]
# ## What we see
#
# Numbers of the full run (`RFPT_TINY` unset: 10^4 cycles, 13 x 10 springs grid, 9 x 4 cart-beam
# grid); the tiny run's 2.5 s are mostly the start-up transient.
#
# **2-DoF springs**
#
# * **Non-convergent regime, chaotic but tracking** (Figs 3.2-3.6): on the thesis grid
#   (`A_c = 10^{-7.5, -6.5, -5.5}`, voted) the closed loop is chaotic (largest exponent +23..+26/s)
#   and tracks to 0.8 / 2.2 mm (nominal +-0.4 m); the PID with the rough model alone diverges
#   (non-adaptive NaN). The required accelerations follow a slowly drifting curve (the moving
#   fixed point, +-200 m/s^2) with a chaotic fine structure of ~0.05 m/s^2 on top of it (bottom
#   row): the "strange attractor" of Fig 3.4 is this fine structure; consecutive points are
#   0.056 m/s^2 apart (median). "The response error decreases in time" (Fig 3.3): only after
#   the first second (10.3 -> 0.06 m/s^2 RMS); afterwards it grows with the nominal's
#   accelerations (0.35 in the last second): not reproduced beyond the start.
# * **Chattering confined to q1''Req**: second-difference RMS 0.19 vs 0.036 m/s^2 (5.3x)
#   unbounded, 7x with `K_s = 15`, 460x on the shifted grid: reproduced, and explained by
#   `df/dr = diag(2, 4/3)`: the `q1` multiplier `1 - A K 2` leaves the unit disc first.
# * **K_s = 15 on the thesis grid: no effect** (not reproduced: "considerably improved the
#   tracking precision", "practically free of any chaos"): 0.81 / 2.11 mm against 0.83 / 2.24,
#   still chaotic (+33/s); the forces fluctuate by 3.3 % of the `Q1` RMS with or without the bound
#   ("small relative fluctuation", Fig 3.9, holds for both). Reason: `|B~ K| = K sig(A_3 |h|)` stays below 1.9 (median 0.2) in the
#   evaluation window, so `K_s sig(. / K_s)` shrinks the largest step by 11 % at most; the bound
#   acts only in the first cycles (336 there).
# * **Where the bound acts** (the `(A_c, K_s)` map): on the grid shifted to `A_c = 1e-5` the
#   unbounded loop diverges and `K_s = 15` keeps it bounded, non-chaotic (exponent -3/s,
#   periodic chattering of `q1''Req` by +-0.44 m/s^2; forces fluctuate by 31 % of the `Q1` RMS,
#   0.09 % for `Q2`), tracking 0.8 / 2.2 mm: this is the thesis's picture of a smoothed,
#   adaptive non-convergent controller, and the smaller `K_s`, the larger the `A_c` range it
#   rescues (`K_s = 15, 150`: up to 3.2e-5, the end of the grid; `1.5e3`: 1.8e-5; `1.5e4 ..
#   1.5e6`: 1e-5; from `1.5e7` none). The chaotic band `A_c = 3e-7 .. 6e-6` (with a periodic
#   window at 1.8e-6) is the same for every `K_s >= 15`. Too tight a bound (`K_s = 1.5`)
#   diverges everywhere: it cannot follow the start-up transient.
# * **Truncated sigmoid** (5.1.2, `K_s = 15`): `eps = 1` equals `x/(1+|x|)` (weights' second-difference
#   RMS 0.24 both, 0.83 / 2.18 mm); `eps = 1.6`: 0.0003 and 1.5 / 2.2 mm; `eps = 2.4`: 6e-5 and
#   3.4 / 2.5 mm, response error 0.53 / 0.24 vs 0.15 / 0.06 m/s^2: **much smoother voting weights
#   (and forces: second difference 7.7 N -> 7e-4 N) at a cost in precision**, reproduced; the
#   cost is 2-4x in `q1`, more than the thesis's "a bit", and `eps = 1.6` lies in between
#   (5.1.2 calls 1.6 both chosen and rejected: in our runs 1.6 is already smooth).
#
# **3-DoF cart-beam MRAC** (`A_c = 3.2e-5`, noise 0.1)
#
# * Precise tracking under noise (Figs 3.16, 3.17, 3.22): RMS 5.9e-5 / 6.8e-5 / 7.4e-5 against
#   6.2e-3 / 3.1e-3 / 3.3e-3 non-adaptive (105x, 45x, 44x); phase trajectories smooth.
# * MRAC illusion (Figs 3.20, 3.21): recalculated forces 18 / 6.6 / 8.6 (mean) from the
#   reference ones, exerted 106 / 21 / 26: reproduced; "quite significant adaptive deformation
#   but realized ~ desired accelerations" (Fig 3.19) also.
# * "Very much curbed chaos pattern" (Figs 3.23-3.25): the exponent is -4.3/s (no chaos); the
#   force projections are smooth curves with a noisy fuzz (second difference 8-17 % of the
#   force RMS) which is the observation noise passed through the deformation: without noise it
#   is 4e-6. The engine's classifier calls the noisy runs "periodic" (the torque alternates in
#   63 % of the cycles), the noise-free one monotone. We model the noise on the observed
#   response; the thesis's "noisy disturbance forces" (Fig 3.18) are not specified.
# * Over `(A_c, noise)`: the error falls with `A_c` up to about 5.6e-5 (7e-5 noise-free, 1.1e-4
#   at noise 0.1), rises at 1e-4 where the deformation alternates (the linear bound from
#   `df/dr` eigenvalues up to 3.23 is `2/(7000 * 3.23) = 8.8e-5`), and is limited by the noise
#   (about 9e-4 at noise 1 for every `A_c >= 3e-6`); every point beats the non-adaptive loop.
