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
# # 04 TORA: RFPT-based MRAC tuned by precursor oscillations (thesis 4.1.1, 5.1.3)
#
# The 2-DoF underactuated TORA-like plant (4.1) with `Q3 = 0` (outputs `q2` [rad], `q3` [m],
# inputs `Q1, Q2` [N m]), the reference model (4.4) as the MRAC inverse model, MIMO RFPT (2.3),
# PID kinematics with `Lam = 10/s`, `dt = 1 ms`, adaptivity on at `t = 0.2 s`, `A_c_ini = 1e-7`
# tuned by the asymmetric rule (4.5) (`v_plus = 1e-4`, `c_v = 3`, `F_thr = 1e-4`, `beta = 0.1`)
# for the two sign settings `{K_c = -1e4, B_c = 1}` (4.1.1.2) and `{K_c = 1e4, B_c = -1}`
# (4.1.1.3, 5.1.3). Everything comes from `configs/tora.yaml` (its comments list our
# choices for what the thesis leaves open: `g = 9.81`, the spline nominal, and the reading
# of (4.5): `A_c' ` is a rate and the cap is raised to `A_c_max = 1e4 A_c_ini`, because the
# printed `10 A_c_ini = 1e-6` diverges), swept through `rfpt_jax.sweep.runner.sweep_to_file` exactly
# as `rfpt-sweep configs/tora.yaml` does, with our own list of stored traces.
#
# Analogues of Figs 4.5-4.12 (trajectories, tracking errors, desired / exerted / recalculated
# forces, excerpts, `A_c(t)` and the forgetting integral, both sign settings) and 5.22-5.35
# (non-adaptive vs adaptive, the switch-on at 0.2 s, `c_v = 6`, the truncated sigmoid (5.1) against
# `x/(1+|x|)`), the adaptive vs non-adaptive tracking over the grid, a too large fixed `A_c`, and the
# regime map over `(A_c, Lam)`. `RFPT_TINY=1` runs 3 s instead of 15 s on a small grid.

# %%
import json
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import SymmetricalLogLocator

import rfpt_jax
from rfpt_jax import plot
from rfpt_jax.config.schema import load_config
from rfpt_jax.sweep.runner import sweep_to_file
from rfpt_jax.sweep.traces import trace_run

TINY = os.environ.get("RFPT_TINY") == "1"
CONFIG = Path(rfpt_jax.__file__).resolve().parents[1] / "configs" / "tora.yaml"
OUT = Path(tempfile.mkdtemp(prefix="rfpt_nb04_"))
BIG = 10**-3.75  # 1.78e-4, a grid value of A_c: too large as a fixed value
SIGNS = {"K_c=-1e4, B_c=1": dict(K_c=-1.0e4, B_c=1.0), "K_c=1e4, B_c=-1": dict(K_c=1.0e4, B_c=-1.0)}
TRACES = [  # names "0".."3" in the result file
    dict(A_c=1e-7, v_plus=1e-4, Lam=10.0, K_c=-1.0e4, B_c=1.0),  # 4.1.1.2
    dict(A_c=1e-7, v_plus=1e-4, Lam=10.0, K_c=1.0e4, B_c=-1.0),  # 4.1.1.3 / 5.1.3
    dict(A_c=BIG, v_plus=0.0, Lam=10.0, K_c=-1.0e4, B_c=1.0),  # fixed, too large
    dict(A_c=BIG, v_plus=1e-4, Lam=10.0, K_c=-1.0e4, B_c=1.0),  # (4.5) started there
]
overrides = [f"traces={json.dumps(TRACES)}"]
if TINY:
    overrides += ["simulation.duration=3.0", "grid.A_c={logspace: [-7, -3, 17]}", "grid.Lam=[10.0, 20.0]"]
resolved = load_config(CONFIG, overrides)
PATH = OUT / "tora.h5"
print(sweep_to_file(resolved, PATH, force=True).text())
data = plot.load(PATH)
problem, T_EVAL = resolved.problem(), resolved.cfg.simulation.transient
print("axes:", {k: len(v) for k, v in data.axes.items()}, "; evaluation window t >=", T_EVAL, "s")


def stored(name):
    """Series, parameters and per-point results (from the sweep) of a stored trace."""
    _, tr, attrs = plot.load_trace(PATH, name=name)
    idx = np.unravel_index(int(attrs["grid_index"]), data.fields["regime"].shape)
    return tr, json.loads(attrs["params"]), {k: v[idx] for k, v in data.fields.items()}


traces = {n: stored(n) for n in ("0", "1", "2", "3")}
tr0, params0, res0 = traces["0"]
t = tr0["t"]
# the non-adaptive run in full (the file keeps y, r_des, f, u_exerted of it): recalculated forces, q1
base = trace_run(problem, params0, adaptive=False)  # compiled when the traces were stored
print("non-adaptive: exerted == desired exactly:", bool(np.array_equal(base["u_exerted"], base["u_desired"])))

# %% [markdown]
# ## Trajectories (Figs 4.5, 4.10, 5.22, 5.25, 5.31)

# %%
fig, ax = plt.subplots(1, 3, figsize=(14, 3.6))
for j, (lab, c) in enumerate((("q2 [rad]", "k"), ("q3 [m]", "g"))):
    ax[0].plot(t, tr0["y_nominal"][:, j], color="r" if j == 0 else "orange", lw=2.5, alpha=0.5, label=f"{lab} nominal")
    ax[0].plot(t, tr0["y"][:, j], color=c, lw=0.8, label=f"{lab} adaptive")
    ax[1].plot(t, base["y"][:, j], color=c, lw=0.8, label=f"{lab} non-adaptive")
    ax[1].plot(t, tr0["y_nominal"][:, j], ":", color="grey", lw=0.8)
ax[2].plot(t, tr0["state"][:, 0], "k", lw=0.8, label="adaptive, K_c < 0")
ax[2].plot(t, traces["1"][0]["state"][:, 0], "b--", lw=0.8, label="adaptive, K_c > 0")
ax[2].plot(t, base["state"][:, 0], "r:", lw=1, label="non-adaptive")
for a, title in zip(ax, ("adaptive (Fig 4.5 LHS)", "non-adaptive (Fig 5.22)", "q1 [rad] (Figs 4.5 RHS, 5.25, 5.31)")):
    a.set(title=title, xlabel="t [s]")
    a.legend(fontsize=7)
print(
    "max |q1| adaptive / non-adaptive:",
    float(np.max(np.abs(tr0["state"][:, 0]))),
    float(np.max(np.abs(base["state"][:, 0]))),
    "; max |q1 adaptive - q1 non-adaptive|:",
    float(np.max(np.abs(tr0["state"][:, 0] - base["state"][:, 0]))),
)

# %% [markdown]
# ## Tracking errors, non-adaptive vs adaptive (Figs 4.6, 4.10 RHS, 5.23, 5.26)

# %%
fig, ax = plt.subplots(1, 3, figsize=(14, 3.4))
err_base = base["y_nominal"] - base["y"]
for j, (lab, c) in enumerate((("q2 [rad]", "k"), ("q3 [m]", "g"))):
    ax[0].plot(t, err_base[:, j], color=c, lw=0.8, label=lab)
    for a, n in zip(ax[1:], ("0", "1")):
        tr = traces[n][0]
        a.plot(t, tr["y_nominal"][:, j] - tr["y"][:, j], color=c, lw=0.8, label=lab)
for a, title in zip(ax, ["non-adaptive"] + [f"adaptive, {s}" for s in SIGNS]):
    a.set(title=title, xlabel="t [s]")
    a.legend(fontsize=7)
print("tracking RMS (q2 [rad], q3 [m]) over t >= transient, from the sweep results:")
for n, sign in zip(("0", "1"), SIGNS):
    r = traces[n][2]
    ad, nad = r["tracking_rms"], r["tracking_rms_baseline"]
    print(
        f"  {sign}: adaptive {np.round(ad, 7)}, non-adaptive {np.round(nad, 7)}, ratio per output "
        f"{np.round(nad / ad, 1)}, of the norms {np.linalg.norm(nad) / np.linalg.norm(ad):.1f}x; "
        f"regime {data.codes[int(r['regime'])]}"
    )
T_LATE = min(3.0, 0.7 * t[-1])  # after (4.5) has lifted A_c from 1e-7 to the precursor edge (about 2 s)
late = t >= T_LATE
for lab, tr in (("non-adaptive", base), ("adaptive, K_c < 0", tr0), ("adaptive, K_c > 0", traces["1"][0])):
    e = tr["y_nominal"] - tr["y"]
    print(
        f"  {lab}, t >= {T_LATE:g} s: RMS {np.round(np.sqrt(np.mean(e[late] ** 2, axis=0)), 7)}; "
        f"max |error| before {T_LATE:g} s {np.round(np.abs(e[~late]).max(axis=0), 5)}"
    )

# %% [markdown]
# ## The MRAC illusion: desired, exerted, recalculated forces (Figs 4.7, 4.12, 5.24, 5.27)
# Desired `Q_Des = ref. model(r_Des)`, exerted `Q = ref. model(r)` (the deformed `r`),
# recalculated `Q_Rec = ref. model(f)` at the realized response `f`.

# %%
STYLE = {"u_desired": ("Des", "k", "-"), "u_exerted": ("Exerted", "r", "-."), "u_recalculated": ("Rec", "brown", "--")}


def forces(ax, tr, window=None, comps=(0, 1)):
    on = slice(None) if window is None else (tr["t"] >= window[0]) & (tr["t"] <= window[1])
    for k, (lab, c, ls) in STYLE.items():
        for i in comps:
            ax.plot(
                tr["t"][on],
                tr[k][on, i],
                ls,
                color=c if i == 0 else {"k": "g", "r": "orange", "brown": "navy"}[c],
                lw=0.8,
                label=f"Q{i + 1}^{lab}",
            )
    ax.set(xlabel="t [s]", ylabel="[N m]")
    ax.legend(fontsize=6, ncol=3)


fig, ax = plt.subplots(1, 3, figsize=(15, 3.6))
forces(ax[0], base)
forces(ax[1], tr0)
forces(ax[2], traces["1"][0])
for a, title in zip(ax, ["non-adaptive (Fig 5.24)"] + [f"adaptive, {s}" for s in SIGNS]):
    a.set_title(title)
print("mean |Q_Rec - Q_Des| and |Q - Q_Des| (Q1, Q2) [N m] over t >= transient:")
for lab, tr in [("non-adaptive", base)] + [(s, traces[n][0]) for n, s in zip(("0", "1"), SIGNS)]:
    w = tr["t"] >= T_EVAL
    rec = np.mean(np.abs(tr["u_recalculated"] - tr["u_desired"])[w], axis=0)
    exe = np.mean(np.abs(tr["u_exerted"] - tr["u_desired"])[w], axis=0)
    rms = np.sqrt(np.mean(tr["u_exerted"][w] ** 2, axis=0))
    print(
        f"  {lab}: recalculated {np.round(rec, 2)}, exerted {np.round(exe, 2)}, RMS of the exerted {np.round(rms, 1)}"
    )

# %% [markdown]
# ## The switch-on at t = 0.2 s (Fig 5.29) and precursor episodes (Figs 4.8, 4.12, 5.30)
# Episodes: runs of cycles with a negative forgetting integral after the switch-on; the
# longest one, and the one nearest to the 14.33 s of Fig 5.30.

# %%
tr1 = traces["1"][0]
neg = (tr1["F_hat"] < 0) & (t >= 0.2)
edges = np.flatnonzero(np.diff(np.r_[0, neg.astype(int), 0]))
episodes = list(zip(edges[::2], edges[1::2]))  # [start, stop) cycle ranges with F_hat < 0
longest = max(episodes, key=lambda e: e[1] - e[0]) if episodes else (len(t) // 2, len(t) // 2 + 1)
fig5_30 = min(episodes, key=lambda e: abs(t[e[0]] - 14.33)) if episodes else longest
windows = [
    (0.1, min(2.5, t[-1])),
    (t[longest[0]] - 0.02, t[longest[0]] + 0.16),
    (t[fig5_30[0]] - 0.02, t[fig5_30[0]] + 0.16),
]
fig, ax = plt.subplots(2, 3, figsize=(16, 6), sharex="col", height_ratios=[2, 1])
for j, win in enumerate(windows):
    forces(ax[0, j], tr1, win)
    on = (t >= win[0]) & (t <= win[1])
    ax[1, j].plot(t[on], tr1["A_c"][on], "k", lw=0.8)
    ax[1, j].set(ylabel="A_c", yscale="log" if j == 0 else "linear")
    b = ax[1, j].twinx()
    b.plot(t[on], tr1["F_hat"][on], "m", lw=0.8)
    b.set_yscale("symlog", linthresh=1e-4)
    b.yaxis.set_major_locator(SymmetricalLogLocator(linthresh=1e-4, base=1e4))
    b.set_ylabel("forgetting integral", color="m", fontsize=8)
    for a in (ax[1, j], b):
        a.tick_params(labelsize=7)
ax[0, 0].set_title("K_c = 1e4, B_c = -1: switch-on at 0.2 s (Fig 5.29)")
ax[0, 1].set_title(f"longest F_hat < 0 episode, t = {t[longest[0]]:.3f} s (Fig 4.8)")
ax[0, 2].set_title(f"episode nearest 14.33 s: t = {t[fig5_30[0]]:.3f} s (Fig 5.30)")
print("after the switch-on, mean |Q_Rec - Q_Des| vs |Q - Q_Des| of Q1 [N m], and A_c at the window's end:")
for a, b_ in ((0.2, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, t[-1])):
    w = (t >= a) & (t < b_)
    if w.any():
        print(
            f"  {a:4.1f} .. {b_:4.1f} s: recalculated {np.mean(np.abs(tr1['u_recalculated'] - tr1['u_desired'])[w, 0]):7.2f}, "
            f"exerted {np.mean(np.abs(tr1['u_exerted'] - tr1['u_desired'])[w, 0]):7.2f}, A_c {tr1['A_c'][w][-1]:.2g}"
        )
lengths = np.array([b - a for a, b in episodes]) if episodes else np.zeros(1, int)
dA = np.diff(tr1["A_c"])
jump = np.abs(np.diff(tr1["u_exerted"], axis=0)).max(axis=1)
in_ep, calm = jump[neg[1:]], jump[~neg[1:] & (t[1:] >= T_EVAL)]
print(
    f"K_c > 0 run: {len(episodes)} episodes with F_hat < 0 after 0.2 s ({100 * neg.mean():.1f} % of the cycles), "
    f"median / longest {np.median(lengths):.0f} / {lengths.max()} cycles"
)
print(
    "A_c falls in every cycle with F_hat < 0:",
    bool(np.all(dA[neg[:-1]] <= 0)),
    f"; A_c max {tr1['A_c'].max():.3g}, final {tr1['A_c'][-1]:.3g}",
)
if in_ep.size and calm.size:
    print(
        f"cycle-to-cycle torque change max_i |Q_i(n) - Q_i(n-1)|: median {np.median(in_ep):.3g} / max {in_ep.max():.3g} N m "
        f"in the episodes, median {np.median(calm):.3g} / max {calm.max():.3g} N m outside them"
    )

# %% [markdown]
# ## A_c(t) and the forgetting integral, both sign settings (Figs 4.9, 4.11, 5.28, 5.32)

# %%
fig, ax = plt.subplots(1, 2, figsize=(13, 3.4))
for n, sign in zip(("0", "1"), SIGNS):
    tr = traces[n][0]
    ax[0].semilogy(t, tr["A_c"], lw=0.9, label=sign)
    ax[1].plot(t, tr["F_hat"], lw=0.6, label=sign)
ax[0].set(xlabel="t [s]", ylabel="A_c", title="tuned A_c (4.5)")
ax[1].set(xlabel="t [s]", ylabel="F_hat", title="forgetting integral", yscale="symlog")
ax[1].set_yscale("symlog", linthresh=1e-4)
for a in ax:
    a.legend(fontsize=7)
for n, sign in zip(("0", "1"), SIGNS):
    tr, _, r = traces[n]
    print(
        f"{sign}: A_c 1e-7 -> max {r['A_c_max']:.3g} (t = {t[np.argmax(tr['A_c'])]:.2f} s) -> final {r['A_c_final']:.3g}; "
        f"F_hat < 0 in {100 * np.mean(tr['F_hat'][t >= 0.2] < 0):.1f} % of the cycles; chatter index {r['chatter_index']:.3f}"
    )

# %%
plot.trace(PATH, name="1", datasets=["y_nominal", "y", "r_des", "r", "f", "A_c", "F_hat"])

# %% [markdown]
# ## A too large fixed A_c (1.78e-4): persistent chattering; (4.5) started there

# %%
fig, ax = plt.subplots(1, 2, figsize=(13, 3.4))
tw = (T_EVAL + 0.5, T_EVAL + 0.6)
forces(ax[0], traces["2"][0], tw)
forces(ax[1], traces["3"][0], tw)
ax[0].set_title("fixed A_c = 1.78e-4")
ax[1].set_title("A_c_ini = 1.78e-4 tuned by (4.5)")
for n, lab in (("0", "tuned from 1e-7"), ("2", "fixed 1.78e-4"), ("3", "tuned from 1.78e-4")):
    r = traces[n][2]
    print(
        f"{lab}: regime {data.codes[int(r['regime'])]}, chatter index {r['chatter_index']:.3f}, force 2nd-difference RMS "
        f"{r['fluctuation_rms']:.3g} N m, tracking RMS {np.round(r['tracking_rms'], 7)}, A_c final {r['A_c_final']:.3g}, "
        f"deformation slope {r['deformation_slope']:.2f}"
    )

# %% [markdown]
# ## Adaptive vs non-adaptive over the grid (Lam = 10)

# %%
A = data.axes["A_c"]
fig, ax = plt.subplots(figsize=(8, 4))
for sign, sel in SIGNS.items():
    for vp, ls in ((0.0, "-"), (1e-4, "--")):
        ix, _ = plot.select_indices(data, ["A_c"], {"Lam": 10.0, "v_plus": vp, **sel})
        key = tuple(slice(None) if k == "A_c" else ix[k] for k in data.axes)
        ax.loglog(
            A,
            np.linalg.norm(data.fields["tracking_rms"][key], axis=-1),
            ls,
            marker=".",
            label=f"{sign}, {'fixed A_c' if vp == 0 else '(4.5) from A_c_ini'}",
        )
base_rms = float(np.linalg.norm(res0["tracking_rms_baseline"]))
ax.axhline(base_rms, color="k", lw=1, label="non-adaptive")
ax.set(
    xlabel="A_c (fixed) or A_c_ini (tuned)", ylabel="|tracking RMS| (q2, q3)", ylim=(base_rms * 1e-3, base_rms * 1e3)
)
ax.legend(fontsize=7)
ix, _ = plot.select_indices(data, ["A_c"], {"Lam": 10.0, "v_plus": 1e-4, "K_c": -1e4, "B_c": 1.0})
key = tuple(slice(None) if k == "A_c" else ix[k] for k in data.axes)
ok = data.fields["regime"][key] != 4
ratio = base_rms / np.linalg.norm(data.fields["tracking_rms"][key], axis=-1)
print(
    f"tuned, K_c = -1e4: not divergent for A_c_ini in [{A[ok].min():.2g}, {A[ok].max():.2g}]; "
    f"non-adaptive / adaptive tracking RMS {ratio[ok].min():.1f} .. {ratio[ok].max():.1f}x there"
)

# %% [markdown]
# ## Regime maps over (A_c, Lam): fixed A_c, and A_c_ini tuned by (4.5) (K_c = -1e4, B_c = 1)

# %%
for vp in (0.0, 1e-4):
    fig = plot.regime_map(data, "A_c", "Lam", {"v_plus": vp, "K_c": -1e4, "B_c": 1.0})
    fig.axes[0].set_title(f"{'fixed A_c' if vp == 0 else 'A_c_ini tuned by (4.5)'}, K_c = -1e4, B_c = 1")
    fig.axes[0].axvline(1 / (1.43e4), color="w", ls="--", lw=1)  # linear precursor onset 1/(|K_c| 1.43)
    display(fig)  # noqa: F821  (IPython)
plot.lyapunov_map(data, "A_c", "Lam", {"v_plus": 0.0, "K_c": -1e4, "B_c": 1.0})

# %%
reg = data.fields["regime"]


def regime_row(L, vp, sel):
    ix, _ = plot.select_indices(data, ["A_c"], {"Lam": L, "v_plus": vp, **sel})
    return reg[tuple(slice(None) if k == "A_c" else ix[k] for k in data.axes)]


def ranges(row):
    out = []
    for c in np.unique(row):
        lo, hi = A[row == c].min(), A[row == c].max()
        out.append(f"{data.codes[int(c)]} {lo:.2g}" + (f"..{hi:.2g}" if hi > lo else ""))
    return "; ".join(out)


for vp in (0.0, 1e-4):
    for L in data.axes["Lam"]:
        row, other = regime_row(L, vp, SIGNS["K_c=-1e4, B_c=1"]), regime_row(L, vp, SIGNS["K_c=1e4, B_c=-1"])
        diff = ", ".join(f"{data.codes[int(other[k])]} at {A[k]:.2g}" for k in np.flatnonzero(row != other)) or "none"
        print(f"{'fixed A_c' if vp == 0 else 'tuned    '}, Lam = {L:4g}: {ranges(row)}  (K_c > 0 differs: {diff})")
kc, bc = data.axes["K_c"], data.axes["B_c"]
wrong = [reg[..., i, j] for i in range(len(kc)) for j in range(len(bc)) if kc[i] * bc[j] > 0]  # r* repulsive
print(
    "K_c B_c > 0 (wrong sign): divergent at",
    int(sum(np.sum(w == 4) for w in wrong)),
    "of",
    int(sum(w.size for w in wrong)),
    "points",
)

# %% [markdown]
# ## x/(1+|x|) against the truncated sigmoid (5.1), c_v = 6 (5.1.3, Figs 5.26-5.35)
# 5.1.3 runs `K_c = 1e4, B_c = -1`, `c_v = 6` with the truncated sigmoid (`eps` not given; we take `eps = 1`, the
# slope of `x/(1+|x|)` at 0) and compares it with `x/(1+|x|)`.

# %%
res_s2 = load_config(CONFIG, overrides + ["controller.sigmoid=truncated", "controller.eps=1.0", "grid={}", "traces=[]"])
p56 = dict(params0, K_c=1.0e4, B_c=-1.0, c_v=6.0)
runs = {
    "x/(1+|x|)": trace_run(problem, p56),
    "truncated, eps = 1": trace_run(res_s2.problem(), dict(p56, eps=res_s2.base["eps"])),
}
fig, ax = plt.subplots(1, 2, figsize=(13, 3.4))
for lab, tr in runs.items():
    w = tr["t"] >= T_EVAL
    e = tr["y_nominal"] - tr["y"]
    ax[0].plot(tr["t"], e[:, 1], lw=0.7, label=f"q3 error, {lab}")
    ax[1].semilogy(tr["t"], tr["A_c"], lw=0.9, label=lab)
    print(
        f"{lab}, c_v = 6: tracking RMS {np.round(np.sqrt(np.mean(e[w] ** 2, axis=0)), 7)}, "
        f"A_c max {tr['A_c'].max():.3g}, F_hat < 0 in {100 * np.mean(tr['F_hat'][tr['t'] >= 0.2] < 0):.1f} % of the cycles"
    )
    x = tr["A_c"][1:] * np.linalg.norm(tr["f"][:-1] - tr["r_des"][1:], axis=1)  # the sigmoid's argument A_c |h|
    print(f"   sigmoid argument A_c |h| after 0.2 s: median {np.median(x[tr['t'][1:] >= 0.2]):.2g}, max {x.max():.2g}")
ax[0].set(xlabel="t [s]", title="Figs 5.26 / 5.33")
ax[1].set(xlabel="t [s]", ylabel="A_c", title="Figs 5.32 / 5.35")
for a in ax:
    a.legend(fontsize=7)

# %% [markdown]
# ## What we see
#
# Numbers of the full run (`RFPT_TINY` unset: 15 s, the whole `tora.yaml` grid of 1056 points;
# the tiny run's printed numbers differ: 3 s is mostly the switch-on transient).
#
# * **Adaptive beats non-adaptive, both sign settings** (Figs 4.6, 4.10, 5.23 vs 5.26):
#   with `A_c_ini = 1e-7` tuned by (4.5) the tracking RMS over `t >= 1 s` is
#   `(1.95e-4 rad, 5.1e-5 m)` against `(4.5e-4, 2.1e-3)` non-adaptive: 2.3x (`q2`), 41x (`q3`),
#   10.7x for the norm; after `t = 3 s`, once `A_c` has climbed to the precursor edge,
#   `(1.7e-5, 7.4e-6)`: 27x and 290x. Not said in the text: before that the adaptive loop is
#   *worse* (largest `q2` error 9.7e-3 rad at about 0.6 s against 8e-4 non-adaptive; see the
#   switch-on below). `{K_c = 1e4, B_c = -1}` gives the same numbers to three
#   digits as `{K_c = -1e4, B_c = 1}` (4.1.1.3: "similar"). Over the grid (`Lam = 10`) (4.5) is
#   10-107x better than the non-adaptive loop for every `A_c_ini` from 1e-7 to 5.6e-4.
# * **MRAC illusion** (Figs 4.7, 4.12, 5.24, 5.27): without adaptation exerted = desired bit
#   for bit (Fig 5.24) and the recalculated `Q1` is 52 N m (mean) away from the desired one: the
#   reference model is wrong. Adaptive: recalculated 4.5 N m from desired, exerted 53 N m (`Q1`):
#   reproduced for `Q1`. For `Q2` the three forces stay close (5.2 vs 6.8 N m; `Theta_ref = 16` vs
#   `Theta = 20` is a mild mismatch), so "both differ considerably from the exerted" holds for `Q1`
#   only. "Of the same order, the adaptive ones smaller" (5.1.3): same order yes (RMS `Q1` 74 vs
#   74 N m), smaller **no**: `Q2` is 17.5-28.6 N m RMS adaptive against 7.7, inflated by the bursts.
# * **Precursor episodes** (Figs 4.8, 4.9, 4.11, 5.28, 5.30, 5.32): `A_c` climbs from 1e-7
#   to 1.6e-4 in about 2 s and then saw-tooths between ~1.2e-4 and 1.6e-4 (the edge: the linear
#   onset `1/(1.43 |K_c|) = 7e-5`, the fixed-`A_c` precursor band 1.3e-4); each time the exerted
#   torques start alternating the forgetting integral goes negative (30 episodes, 20 % of the
#   cycles) and `A_c` falls in **every** such cycle; an episode lasts 114 cycles (median), at most
#   129, i.e. the oscillation ceases ~0.1 s after it starts, as the thesis says. The coincidence
#   itself is structural (`F_hat` *is* the filtered alternation of the exerted torque). Not
#   reproduced: the fluctuations are not "little": the cycle-to-cycle torque change is 11 N m
#   (median) and up to 965 N m in an episode (bursts of +-600 N m at 2.84 s) against 0.09 N m
#   outside. This needs our reading of (4.5): with the printed cap `A_c_max = 10 A_c_ini = 1e-6`
#   every fixed `A_c <= 2.4e-6` diverges at `Lam = 10` (map below), and so does the tuned loop.
# * **Switch-on** (Fig 5.29): at 0.2 s desired and exerted split, as described; but (4.5) first
#   *lowers* `A_c` to our floor `0.1 A_c_ini` (the torques barely change, `F_hat < F_thr`), the
#   deformation then does nothing and the recalculated force stays with the exerted one
#   (0.2-0.5 s: 15.6 vs 16.4 N m from desired); it approaches the desired force only after
#   `A_c` has grown (0.5-1 s: 5.6 vs 20.6; 1-2 s: 0.09 vs 73). At the end (nominal at rest from
#   14 s) the same happens: `A_c` drops to the floor 1e-8. The text says neither.
# * `q1` differs little between adaptive and non-adaptive runs (Figs 5.25, 5.31): at most 0.0046
#   rad on a motion of +-0.32 rad.
# * **Too large fixed A_c = 1.78e-4**: bounded persistent chattering (regime periodic, chatter
#   index 0.985, dominant deformation multiplier -0.64, torques alternating by +-15 kN m), yet it
#   still tracks (`2e-4`): the plant filters the alternation. (4.5) started at the same value:
#   chatter index 0.22 and tracking `(1.9e-5, 7.9e-6)`, 10x better than (4.5) from 1e-7,
#   whose first 2 s of climbing dominate its RMS: the printed `A_c_ini = 1e-7` is a poor start.
# * **Regime maps** (fixed `A_c`; the two sign settings agree except at the chattering edge,
#   where `K_c > 0` diverges instead of chattering): divergent (the deformation is too
#   slow, a lagging integrator inside the kinematic loop) up to 2.4e-6 at `Lam = 10`, monotone
#   3.2e-6 .. 1e-4, precursor at 1.3e-4, periodic chattering at 1.8e-4, divergent from 2.4e-4.
#   The lower edge moves with `Lam` (1.8e-6 at 5, 7.5e-6 at 20, with a spurious point just
#   below it), the upper one does not. Tuned: precursor from every `A_c_ini` up to ~4e-4, then
#   periodic and divergent ((4.5) comes down at `c_v v_plus = 3e-4/s`: too slow from 1e-3).
#   `K_c B_c > 0` diverges at all 528 points (r* repulsive).
# * **`x/(1+|x|)` vs truncated** (5.1.3, Figs 5.33-5.35, `c_v = 6`, `eps = 1`): tracking `(1.962e-4, 5.19e-5)` vs
#   `(1.956e-4, 5.14e-5)`, `A_c` max 1.64e-4 both: "no significant differences" is reproduced,
#   but trivially: the sigmoid's argument `A_c |h|` never exceeds 1.1e-4 (median 2.6e-7), where
#   both sigmoids are the identity. Only an `eps` of order 1e-4 or less (not given) would matter.
