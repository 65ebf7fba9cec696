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
# # 06 The Brusselator plants (thesis sections 3.2.3 - 3.2.8)
#
# Three closed-loop settings, each a shipped config :
#
# * **decoupled dosing** (3.2.3, Figs 3.26 - 3.28, `configs/brusselator.yaml`): (3.8) with exact
#   `k = 1` and model `k~ = (0.8, 0.9, 0.7, 0.6)`, 2nd-order control of `(X, Y)` through the dosing
#   rates `u_A, u_B >= 0` (the model inverse is truncated at 0), PID `Lam = 6/s`, 10 ms cycle with
#   1 ms Euler, bounded RFPT `K_c = 600, K_s = 5, B_c = -1`, the six voted `A_c` of appendix A.3, adaptivity
#   from 5 s; nominal `1 + H sin 3t`, `1 + H cos 3t` (ours);
# * **input coupling in a CSTR** (3.2.4 - 3.2.6, Figs 3.29 - 3.33, `configs/brusselator_cstr.yaml`):
#   (3.16) with dilution, the inverse quadratic in `W_A` (derived again in place of the garbled
#   (3.17) - (3.23)), `Lam = 1/s`, 25 ms cycle, `K_c = 225, K_s = 10`, adaptivity from 2.5 s; `V = 1`,
#   `rho = 10` and the slow nominal are ours;
# * **fractional kinematic block** (3.2.7 - 3.2.8, Figs 3.36 - 3.47, `configs/brusselator_fractional.yaml`):
#   (3.26), `3 Lam^1.2 D^0.8 e` from the 6-term series of `(1 - z^-1)^0.8`, `K = 150`, sampling
#   0.08 s and 0.05 s; `Lam = 1/s` is ours.
#
# With voting (`tuning.rule: voting`, our design: the thesis's weighting rule of [42] is not in
# it) the grid axis `A_c` shifts the whole six-value grid; its shipped value is the grid's
# geometric centre. `RFPT_TINY=1` runs short simulations on tiny grids (CI).

# %%
import os
import tempfile
from pathlib import Path

import h5py
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import rfpt_jax
from rfpt_jax import plot
from rfpt_jax.config.schema import load_config
from rfpt_jax.controllers.kinematics import fractional_coefficients
from rfpt_jax.io.traces import read_trace
from rfpt_jax.sweep.driver import Grid
from rfpt_jax.sweep.runner import sweep_to_file
from rfpt_jax.sweep.traces import compute_trace, write_traces

TINY = os.environ.get("RFPT_TINY") == "1"
CONFIGS = Path(rfpt_jax.__file__).resolve().parents[1] / "configs"
OUT = Path(tempfile.mkdtemp(prefix="nb06-"))
np.set_printoptions(formatter={"float_kind": "{:.3g}".format})


def sweep(config, name, *overrides):
    """Sweep a shipped config (with ``--set``-style overrides) into a result file; returns the
    resolved config, the file (for plot.trace) and its SweepData (for the maps)."""
    resolved = load_config(CONFIGS / config, list(overrides))
    out = OUT / f"{name}.h5"
    print(sweep_to_file(resolved, out, force=True).text())
    return resolved, out, plot.load(out)


def rms(a, axis=0):
    return np.sqrt(np.mean(np.asarray(a) ** 2, axis=axis))


def summary(t, run="adaptive", t0=0.0):
    """RMS tracking error of one run of a trace for ``t >= t0``, or the time it diverged."""
    sfx = "" if run == "adaptive" else "_baseline"
    frozen = t[f"frozen{sfx}"]
    if frozen.any():
        return f"{run} diverged at t = {t['t'][np.argmax(frozen)]:.2f} s"
    return f"{run} RMS {rms((t['y_nominal'] - t['y' + sfx])[t['t'] >= t0])}"


def nominal_xy(H):
    """The decoupled-dosing nominal with amplitude H (an override of kinematics.nominal)."""
    return (
        f"kinematics.nominal=[{{constant: 1.0, sines: [{{amplitude: {H}, omega: 3.0}}]}}, "
        f"{{constant: 1.0, sines: [{{amplitude: {H}, omega: 3.0, phase: 1.5707963267948966}}]}}]"
    )


# %% [markdown]
# ## 1. Decoupled dosing, large amplitude H = 0.5 mole/L: the truncated PID fails
# The thesis: the PID tracks "nicely" only with physically impossible `u < 0`; with the
# truncation the decreasing phases run "without active control with long `u = 0` sessions".

# %%
DUR = 8.0 if TINY else 15.0
big_cfg = load_config(
    CONFIGS / "brusselator.yaml", ["grid={}", "traces=[]", f"simulation.duration={DUR}", nominal_xy(0.5)]
)
big = compute_trace(big_cfg.problem(), big_cfg.base)
on = big["t"] >= 6.0
print(
    "H = 0.5, t >= 6 s: RMS error (X, Y) non-adaptive",
    rms((big["y_nominal"] - big["y_baseline"])[on]),
    ", adaptive",
    rms((big["y_nominal"] - big["y"])[on]),
)
print(
    "  cycles with u = 0 (u_A, u_B): non-adaptive",
    np.mean(big["u_exerted_baseline"][on] <= 0, axis=0),
    ", adaptive",
    np.mean(big["u_exerted"][on] <= 0, axis=0),
)
fig, axes = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
for i, name in enumerate("XY"):
    axes[0].plot(big["t"], big["y_nominal"][:, i], "k--", lw=0.8)
    axes[0].plot(big["t"], big["y_baseline"][:, i], lw=0.9, label=f"{name} non-adaptive")
    axes[1].plot(big["t"], big["u_exerted_baseline"][:, i], lw=0.8, label=f"u_{'AB'[i]} non-adaptive")
axes[0].set(ylabel="mole/L", title="H = 0.5: nominal (dashed) and the truncated PID")
axes[1].set(xlabel="t [s]", ylabel="mole/(L s)")
for ax in axes:
    ax.legend(fontsize=7)

# %% [markdown]
# ## 2. Decoupled dosing, H = 0.05 mole/L: adaptive against non-adaptive (Figs 3.26 - 3.28)
# Sweep over the voted grid's centre `A_c` and the kinematic `Lam`; the trace is the thesis
# setting (`A_c` = centre of `(1/600) 10^{-2..0.5}`, `Lam = 6`).

# %%
A_DOSING = 2.9637e-4
lc = np.log10(A_DOSING)  # log grids centred on the thesis value, so that the trace is at it
grid = (
    f"{{A_c: [1.0e-5, {A_DOSING}, 3.0e-3], Lam: [3.0, 6.0]}}"
    if TINY
    else f"{{A_c: {{logspace: [{lc - 1.5}, {lc + 1.5}, 13]}}, Lam: [3.0, 6.0, 12.0]}}"
)
dos_cfg, dos_file, dos = sweep(
    "brusselator.yaml",
    "dosing",
    f"simulation.duration={DUR}",
    f"grid={grid}",
    f"traces=[{{A_c: {A_DOSING}, Lam: 6.0}}]",
)
plot.trace(dos_file, panels=("tracking error", "response", "force", "weights"))

# %%
A = dos.axes["A_c"]
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
for ax, (i, name) in zip(axes, enumerate("XY")):
    for j, lam in enumerate(dos.axes["Lam"]):
        ok = dos.fields["regime"][:, j] != 4  # divergent points left out
        (line,) = ax.loglog(A[ok], dos.fields["tracking_rms"][ok, j, i], "o-", ms=3, label=f"adaptive, Lam = {lam:g}")
        ax.axhline(dos.fields["tracking_rms_baseline"][0, j, i], color=line.get_color(), ls="--", lw=0.8)
    ax.axvline(A_DOSING, color="grey", lw=0.5)
    ax.set(xlabel="A_c (centre of the voted grid)", title=f"{name}: RMS tracking error (dashed: non-adaptive)")
axes[0].set_ylabel("mole/L")
axes[0].legend(fontsize=7)
k = (int(np.argmin(np.abs(A - A_DOSING))), int(np.argmin(np.abs(dos.axes["Lam"] - 6.0))))
print(
    f"A_c = {A[k[0]]:.3g}, Lam = 6: RMS (X, Y) adaptive",
    dos.fields["tracking_rms"][k],
    ", non-adaptive",
    dos.fields["tracking_rms_baseline"][k],
    f", ratio {np.mean(dos.fields['tracking_rms_baseline'][k] / dos.fields['tracking_rms'][k]):.1f}x",
)

# %% [markdown]
# ### Regime map and largest Lyapunov exponent over (A_c, Lam)

# %%
display(plot.regime_map(dos, "A_c", "Lam"))  # noqa: F821
plot.lyapunov_map(dos, "A_c", "Lam")

# %%
for j, lam in enumerate(dos.axes["Lam"]):
    names = [dos.codes[int(c)] for c in dos.fields["regime"][:, j]]
    print(f"Lam = {lam:g}:", ", ".join(f"{a:.2g} {n}" for a, n in zip(A, names)))
    ok = dos.fields["regime"][:, j] != 4
    print(
        f"   RMS (X, Y) at A_c = {A[k[0]]:.3g}: adaptive {dos.fields['tracking_rms'][k[0], j]}, non-adaptive "
        f"{dos.fields['tracking_rms_baseline'][k[0], j]}; adaptive X over A_c {np.where(ok, dos.fields['tracking_rms'][:, j, 0], np.nan)}"
    )
print("largest exponent [1/s] at Lam = 6:", dos.fields["lyapunov"][:, k[1]])

# %% [markdown]
# ## 3. Input coupling in a CSTR (Figs 3.29 - 3.33)
# `Y X'' - X Y''` is affine in the inflows `(W_A, W_B)`; the `W_A` quadratic (3.22) must keep
# real roots; "desired" and "realized" second derivatives close, both far from "required".

# %%
CDUR = 8.0 if TINY else 30.0
A_CSTR = 7.9032e-4
lc = np.log10(A_CSTR)
grid = (
    f"{{A_c: [1.0e-5, {A_CSTR}, 3.0e-3], rho_A: [10.0]}}"
    if TINY
    else f"{{A_c: {{logspace: [{lc - 2.0}, {lc + 1.0}, 13]}}, rho_A: [5.0, 10.0, 20.0]}}"
)
cstr_cfg, cstr_file, cstr = sweep(
    "brusselator_cstr.yaml",
    "cstr",
    f"simulation.duration={CDUR}",
    f"grid={grid}",
    f"traces=[{{A_c: {A_CSTR}, rho_A: 10.0}}]",
)
plot.trace(cstr_file, panels=("trajectory", "tracking error", "response", "force"))

# %%
pl, p = cstr_cfg.plant, {k: jnp.asarray(v) for k, v in cstr_cfg.base.items()}
x = jnp.array([0.6, 0.1, 0.5, 0.2, 0.0, 0.0])
model_response = jax.jit(lambda W: pl.model_response(x, W, p))


def comb(W):
    f = model_response(jnp.asarray(W))
    return float(x[3] * f[0] - x[2] * f[1])


W0, dW = np.array([0.05, 0.02]), np.array([[0.03, 0.0], [0.0, 0.03], [0.03, -0.02]])
print(
    "second differences of Y X'' - X Y'' along W (affine: zero):",
    [comb(W0 + d) - 2 * comb(W0) + comb(W0 - d) for d in dW],
)
tr = read_trace(cstr_file)
disc = jax.jit(jax.vmap(lambda s, r: pl.discriminant(s, r, p)))(tr["state"], tr["r"])
on = tr["t"] >= 5.0
print(
    f"min discriminant of (3.22) along the adaptive run: {float(disc.min()):.3g}; "
    f"min inflow adaptive {tr['u_exerted'].min():.3g}, non-adaptive {tr['u_exerted_baseline'].min():.3g}"
)
print(
    "t >= 5 s, RMS (X, Y): adaptive",
    rms((tr["y_nominal"] - tr["y"])[on]),
    ", non-adaptive",
    rms((tr["y_nominal"] - tr["y_baseline"])[on]),
)
print(
    "  max |error| X: adaptive",
    np.abs(tr["y_nominal"] - tr["y"])[on, 0].max(),
    ", non-adaptive",
    np.abs(tr["y_nominal"] - tr["y_baseline"])[on, 0].max(),
)
print(
    "  RMS realized - desired",
    rms((tr["f"] - tr["r_des"])[on]),
    ", required - desired",
    rms((tr["r"] - tr["r_des"])[on]),
)

# %%
display(plot.regime_map(cstr, "A_c", "rho_A"))  # noqa: F821
fig, ax = plt.subplots(figsize=(7, 3.6))
for j, rho in enumerate(cstr.axes["rho_A"]):
    ok = cstr.fields["regime"][:, j] != 4
    (line,) = ax.loglog(
        cstr.axes["A_c"][ok], cstr.fields["tracking_rms"][ok, j, 0], "o-", ms=3, label=f"X, rho_A = {rho:g}"
    )
    ax.axhline(cstr.fields["tracking_rms_baseline"][0, j, 0], color=line.get_color(), ls="--", lw=0.8)
ax.set(xlabel="A_c (centre of the voted grid)", ylabel="RMS error X [mole/L]", title="CSTR (dashed: non-adaptive)")
ax.legend(fontsize=7)
j = int(np.argmin(np.abs(cstr.axes["rho_A"] - 10)))
print(
    "rho_A = 10:",
    ", ".join(f"{a:.2g} {cstr.codes[int(c)]}" for a, c in zip(cstr.axes["A_c"], cstr.fields["regime"][:, j])),
)
print(
    "   RMS X adaptive",
    cstr.fields["tracking_rms"][:, j, 0],
    "non-adaptive",
    cstr.fields["tracking_rms_baseline"][0, j, 0],
)
print("   largest exponent [1/s]", cstr.fields["lyapunov"][:, j])

# %% [markdown]
# ## 4. Fractional kinematic block (3.26), sampling 0.08 s and 0.05 s (Figs 3.36 - 3.47)

# %% [markdown]
# Traces only (no sweep): the sampling time is part of the compiled structure, `Lam` (not given
# in the thesis) is a parameter; each sampling time writes its three `Lam` traces into a file.

# %%
print("(1 - z^-1)^0.8 coefficients:", fractional_coefficients(0.8, 6))
LAMS = (0.5, 1.0, 2.0)
frac_files = {}
for dt in (0.08,) if TINY else (0.08, 0.05, 0.025):
    c = load_config(
        CONFIGS / "brusselator_fractional.yaml",
        [
            f"simulation.duration={CDUR}",
            f"simulation.dt={dt}",
            f"simulation.substeps={round(dt / 1e-3)}",
            f"grid={{Lam: {list(LAMS)}}}",
            "traces=[" + ", ".join(f"{{Lam: {lam}}}" for lam in LAMS) + "]",
        ],
    )
    frac_files[dt] = OUT / f"fractional_{dt}.h5"
    with h5py.File(frac_files[dt], "w") as f:
        write_traces(f, c.problem(), Grid(c.cfg.axes(), c.base), c.cfg.traces)
    for i, lam in enumerate(LAMS):
        t = read_trace(frac_files[dt], i)
        print(f"dt = {dt}, Lam = {lam}: " + "; ".join(summary(t, run, 5.0) for run in ("adaptive", "non-adaptive")))
        if not t["frozen"].any():
            late = t["t"] >= CDUR / 2
            print(
                f"    2nd half, adaptive: largest |realized - desired| X'', Y'' {np.abs(t['f'] - t['r_des'])[late].max(axis=0)}"
                f", largest 2nd difference of the realized {np.abs(np.diff(t['f'][late], 2, axis=0)).max(axis=0)}"
            )

# %%
for dt, path in frac_files.items():
    fig = plot.trace(path, {"Lam": 1.0}, panels=("tracking error", "response", "force", "weights"))
    fig.suptitle(f"fractional block, sampling time {dt} s, Lam = 1")
    display(fig)  # noqa: F821

# %% [markdown]
# ## What we see
#
# Numbers from the full-size run (`RFPT_TINY` unset); the cells above print them.
#
# * **3.2.3 reproduced.** With `H = 0.5` the truncated PID is useless: RMS errors 1.06 / 0.87
#   mole/L, `u = 0` in 97 % / 100 % of the cycles after 6 s; the adaptive controller cannot help
#   (the same inputs are cut at 0). With `H = 0.05` the PID works (RMS 1e-3) and the adaptive
#   controller switched on at 5 s is **14x more precise** (7.4e-5 / 6.5e-5 mole/L at `Lam = 6`).
# * Beyond the text: the improvement is flat in `A_c` over two decades (`1e-4 .. 1e-2`, the voted
#   grid shifted rigidly) and scales with `Lam`: at `Lam = 3` 1.4e-3 vs 3.6e-3, at `Lam = 12`
#   1.3e-5 vs 1.6e-4. Too small an `A_c` fails (`<= 1.7e-5` at `Lam = 6`, `<= 3e-5` at `Lam = 12`:
#   divergent, or chaotic with errors of 0.45 - 0.75 mole/L): the slow deformation acts as a
#   lagging integrator in the kinematic loop (as for TORA). The voted loop is mostly `precursor`
#   (negative deformation slope) with isolated chaotic points (e.g. `A_c = 3e-3`, exponent
#   +9.5 /s) that still track at the 1e-4 level.
# * **3.2.4 reproduced.** `Y X'' - X Y''` is affine in `W` (second differences 1e-17), the
#   discriminant of (3.22) stays >= 2.4 along the run, inflows are never cut. Adaptive improves
#   the CSTR tracking modestly (RMS X 7.4e-3 vs 8.8e-3, Y 1.4e-3 vs 2.3e-3) while the switch-on
#   transient raises the largest `X` error (0.035 vs 0.022, the "transients" of Figs 3.31/3.32);
#   realized - desired 2.4e-4 vs required - desired 0.038 (Fig 3.33). The gain is the same for
#   every `A_c` from 2.5e-5 to 8e-3; below that (`<= 1.4e-5`) the adaptive loop is 20x *worse*
#   than the PID (0.17 - 0.18).
# * **3.2.8 reproduced in part.** With `Lam = 1` the fractional block stays usable at the larger
#   sampling time: 0.08 s RMS 4.1e-3 / 6.0e-4 (non-adaptive 5.6e-3 / 1.25e-3), 0.05 s
#   3.4e-3 / 5.4e-4 (4.7e-3 / 1.1e-3): "approximately the same result" in both cases. At 25 ms
#   the same settings are *worse* than the PID alone (4.7e-3 / 3.7e-3 vs 3.7e-3 / 6.2e-4). The
#   growing fluctuation of the 2nd derivatives (Fig 3.37, up to 0.3 mol/(L s^2)) is not seen:
#   realized and desired `X''` stay within 1.3e-3 in the second half. The thesis does not give
#   `lambda`, and it matters: `Lam = 0.5` adaptive is worse than the PID at 0.08 s (0.019 vs
#   0.015), and `Lam = 2` fails at every sampling time (0.08 s: RMS 0.84, realized `X''` 61 away
#   from the desired one; 0.05 s and 0.025 s: diverges at 11.6 s and 17.7 s).
# * Regime labels at these cycle times: `chaotic` means an exponent above `lyap_tol / dt`, i.e.
#   0.4 /s at 25 ms and 1 /s at 10 ms (10 /s at 1 ms); exponents are printed per second.
