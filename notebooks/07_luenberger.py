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
# # 07 Nonlinear oscillator with a Luenberger observer (thesis section 5.2)
#
# `configs/luenberger.yaml`: exact plant (5.3)
# `q'' = -k q - b q' - c q'^2 + u` (`k = 100`, `b = 10`), the linear model (5.4)/(5.5), only `q`
# measured, the Luenberger observer (5.10) with scalar `L = 24` inside the plant state, linear
# state feedback (5.6)/(5.7) with `lambda_1 = -12` on the *estimate* (= PD kinematics with
# `Lam = 12` and no nominal feed-forward), MIMO RFPT `K_c = 1e6`, `B_c = -1`, `A_c = 1e-6` fixed
# (`df/dr = 1`: `G'(r*) = 1 - 1e6 A_c`, deadbeat at the thesis value). The adaptive controller
# deforms "the response of the approximate linear model". Thesis figures: 5.36 (`c = 0`),
# "6.56" (really 5.37, non-adaptive `c = 3`), 5.38 (adaptive `c = 3`), 5.39 (adaptive `c = 6`),
# 5.40/5.41 (control signals). Ours: the observer is driven by the *applied* input `u`,
# 1 ms Euler, a clamped cubic spline nominal with a smooth start, 10 s.
# `RFPT_TINY=1` runs a short simulation on a tiny grid (CI).

# %%
import os
import tempfile
from pathlib import Path

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import rfpt_jax
from rfpt_jax import plot
from rfpt_jax.config.schema import load_config
from rfpt_jax.sweep.runner import sweep_to_file

TINY = os.environ.get("RFPT_TINY") == "1"
CONFIGS = Path(rfpt_jax.__file__).resolve().parents[1] / "configs"
OUT = Path(tempfile.mkdtemp(prefix="nb07-"))
np.set_printoptions(formatter={"float_kind": "{:.3g}".format})
DUR = 3.0 if TINY else 10.0
C_AXIS = [0.0, 3.0, 6.0, 10.0] if TINY else [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0]
A_AXIS = [1.0e-6, 1.5e-6] if TINY else [1.0e-7, 3.0e-7, 1.0e-6, 1.5e-6, 1.9e-6, 2.5e-6]


def rms(a, axis=0):
    return np.sqrt(np.mean(np.asarray(a) ** 2, axis=axis))


# %% [markdown]
# ## Feedback gains and observer poles (5.8), (5.12)
# `K1 = lambda_1^2 - k`, `K2 = -b - 2 lambda_1` (5.8); the estimation error obeys
# `e' = (A - L I) e` (5.11) for `c = 0`, poles from (5.12) `mu^2 + (b + 2L) mu + L(b + L) + k = 0`.

# %%
res = load_config(
    CONFIGS / "luenberger.yaml",
    [
        f"simulation.duration={DUR}",
        f"grid={{c: {C_AXIS}, A_c: {A_AXIS}}}",
        "traces=[{c: 3.0, A_c: 1.0e-6}, {c: 6.0, A_c: 1.0e-6}]",
    ],
)
p = {k: float(v) for k, v in res.base.items()}
k, b, L, lam1 = p["k"], p["b"], p["L_obs"], -p["Lam"]
print("K1, K2 =", lam1**2 - k, -b - 2 * lam1)
print("observer poles from (5.12):", np.roots([1.0, b + 2 * L, L * (b + L) + k]))
pl = res.plant
J = np.asarray(jax.jacfwd(lambda x: pl.dynamics(x, jnp.zeros(1), dict(p, c=0.0)))(jnp.zeros(4)))
T = np.array([[1, 0, -1, 0], [0, 1, 0, -1]], float)  # e = T x; at x^ = 0, x = e: e' = T J (e, 0)
E = np.array([[1, 0], [0, 1], [0, 0], [0, 0]], float)
print("poles of the plant's estimation-error dynamics (c = 0):", np.linalg.eigvals(T @ J @ E))

# %% [markdown]
# ## Working regions over the drag coefficient c and A_c

# %%
out = OUT / "luenberger.h5"
print(sweep_to_file(res, out, force=True).text())
data = plot.load(out)
display(plot.regime_map(data, "c", "A_c"))  # noqa: F821
plot.lyapunov_map(data, "c", "A_c")

# %%
c_ax, a_ax = data.axes["c"], data.axes["A_c"]
track, base = data.fields["tracking_rms"][..., 0], data.fields["tracking_rms_baseline"][:, 0, 0]
divergent = data.fields["regime"] == 4
fig, ax = plt.subplots(figsize=(7.5, 4))
for j, A in enumerate(a_ax):
    ax.semilogy(c_ax, np.where(divergent[:, j], np.nan, track[:, j]), "o-", ms=3, label=f"adaptive, A_c = {A:g}")
ax.semilogy(c_ax, base, "k--", marker="x", label="non-adaptive")
ax.set(xlabel="drag coefficient c", ylabel="RMS tracking error (t >= 1 s)", title="missing points: divergent")
ax.legend(fontsize=7)
print("non-adaptive works for c in", c_ax[np.isfinite(base)], "; diverges for c in", c_ax[~np.isfinite(base)])
for j, A in enumerate(a_ax):
    ok = ~divergent[:, j]
    print(
        f"A_c = {A:g}: slope 1 - 1e6 A_c = {1 - 1e6 * A:+.2f}, measured {np.nanmedian(data.fields['deformation_slope'][:, j]):+.3f}; "
        f"adaptive works up to c = {c_ax[ok].max() if ok.any() else '-'}; RMS at c = 3: {track[c_ax == 3.0, j]}"
    )
i0 = int(np.argmin(np.abs(c_ax)))
print(
    "c = 0 (exact model): response error adaptive",
    data.fields["response_error_rms"][i0],
    ", non-adaptive",
    data.fields["response_error_rms_baseline"][i0],
    "-> regimes",
    [data.codes[int(r)] for r in data.fields["regime"][i0]],
)

# %% [markdown]
# ## Traces at c = 3 and c = 6 (Figs 5.37 - 5.41)

# %%
display(plot.trace(out, {"c": 3.0}, panels=("trajectory", "tracking error", "force")))  # noqa: F821
plot.trace(out, {"c": 6.0}, panels=("tracking error", "force", "diverged (frozen)"))

# %% [markdown]
# ## State estimation: adaptive against non-adaptive
# The result file holds the adaptive run's whole state `(q, q', q^, q^')`; the non-adaptive
# state comes from `ClosedLoop.trace(params, adaptive=False)`.

# %%
problem = res.problem()
run_trace = {
    name: jax.jit(lambda q, a=adaptive: problem.trace(q, a))
    for name, adaptive in (("adaptive", True), ("non-adaptive", False))
}
runs = {}
for c in (0.0, 3.0, 6.0):
    for name, fn in run_trace.items():
        runs[c, name] = tr = {key: np.asarray(v) for key, v in fn(dict(p, c=c)).items()}
        s, on = tr["state"], tr["t"] >= 1.0
        if tr["frozen"].any():
            print(f"c = {c:g} {name:>12}: diverged at t = {tr['t'][np.argmax(tr['frozen'])]:.2f} s")
            continue
        print(
            f"c = {c:g} {name:>12}: RMS estimation error q - q^ {rms(s[on, 0] - s[on, 2]):.4g}, "
            f"q' - q^' {rms(s[on, 1] - s[on, 3]):.4g}; tracking {rms(tr['y_nominal'][on, 0] - s[on, 0]):.4g}"
        )
ad3, bs3 = runs[3.0, "adaptive"], runs[3.0, "non-adaptive"]
du = ad3["u_exerted"][:, 0] - bs3["u_exerted"][:, 0]
print(f"c = 3: RMS(u_adaptive - u_non-adaptive) / RMS(u_non-adaptive) = {rms(du) / rms(bs3['u_exerted'][:, 0]):.3g}")

fig, axes = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
for name, tr in (("non-adaptive", bs3), ("adaptive", ad3)):
    axes[0].plot(tr["t"], tr["state"][:, 0] - tr["state"][:, 2], lw=0.8, label=f"q - q^, {name}")
    axes[1].plot(tr["t"], tr["y_nominal"][:, 0] - tr["state"][:, 0], lw=0.8, label=f"q_N - q, {name}")
axes[0].set(ylabel="estimation error", title="c = 3 (Fig 5.38)")
axes[1].set(xlabel="t [s]", ylabel="tracking error")
for ax in axes:
    ax.legend(fontsize=7)

# %% [markdown]
# ### Why the estimate cannot improve here, and what the printed (5.10) would do
# With the observer driven by the applied `u` (our choice), `e = x - x^` obeys
# `e' = (A - L I) e - [0, c q'^2]`: `u` cancels, the controller can change the estimation error
# only through the trajectory `q'(t)`. The printed (5.10) drives the observer with the *linear*
# control `u_lin = u^N + K (x^N - x^)` (the un-deformed one, `u_desired` in the trace); then
# `e' = (A - L I) e + [0, u - u_lin - c q'^2]`, and an adaptive loop that makes the realized
# `q''` the linear model's has `u - u_lin ~ c q'^2`. An offline replay of both observers along
# the recorded c = 3 runs (the true `q, q'` and the inputs of each cycle, the same Euler step)
# shows the size of that effect; it is open loop (the controller used the applied-`u` estimate).


# %%
def replay_observer(tr, u, dt):
    """Euler integration of x^' = A x^ + B u + L (x - x^) along the recorded true state."""
    xh = np.empty((len(u), 2))
    xh[0] = tr["state"][0, 2:4]
    for n in range(len(u) - 1):
        q, qd = tr["state"][n, :2]
        e = np.array([q, qd]) - xh[n]
        xh[n + 1] = xh[n] + dt * np.array([xh[n, 1] + L * e[0], -k * xh[n, 0] - b * xh[n, 1] + u[n] + L * e[1]])
    return xh


dt = problem.dt
on = ad3["t"] >= 1.0
same = replay_observer(ad3, ad3["u_exerted"][:, 0], dt)
print(
    "replay with the applied u reproduces the adaptive run's estimate: max |diff| =",
    f"{np.abs(same - ad3['state'][:, 2:4]).max():.2g}",
)
for name, tr in (("adaptive", ad3), ("non-adaptive", bs3)):
    xh = replay_observer(tr, tr["u_desired"][:, 0], dt)
    print(
        f"(5.10) reading, {name:>12}: RMS q - q^ {rms(tr['state'][on, 0] - xh[on, 0]):.4g}, "
        f"q' - q^' {rms(tr['state'][on, 1] - xh[on, 1]):.4g}"
    )

# %% [markdown]
# ## What we see
#
# Numbers from the full-size run (`RFPT_TINY` unset); the cells above print them.
#
# * **Gains and poles reproduced**: `K = (44, 14)`, observer poles `-29 +- 8.66i` from (5.12)
#   and from the plant's own error dynamics (the printed "L(b+l)" typo aside).
# * **Working regions: tracking part of 5.2 reproduced, the boundaries are wider.** The
#   non-adaptive controller works for `c <= 4` (RMS 0.062 at `c = 3`) and diverges from `c = 5`
#   (at 2.1 s for `c = 6`; the thesis: "for higher values of c"). Adaptive at the thesis's
#   `A_c = 1e-6` tracks better at `c = 3` (RMS 0.0375 vs 0.062) and works up to `c = 9` (the
#   thesis: up to `c = 6`), diverging at `c = 10` after about 5 s. The measured deformation slope
#   equals `1 - 1e6 A_c` exactly (0.9, 0.7, 0, -0.5, -0.9), the tracking error hardly depends on
#   `A_c` in the convergent range (0.0374 - 0.0375 at `c = 3`), and `A_c = 2.5e-6` (slope -1.5)
#   diverges for every `c > 0` (bounded chattering at `c = 0`).
# * **Not reproduced: the estimation is not improved** by adaptivity: RMS `q - q^` 6.95e-3
#   adaptive vs 6.99e-3 non-adaptive at `c = 3`, `q' - q^'` 0.167 vs 0.168, although the thesis
#   calls both "evidently improved" (Fig 5.38). With the observer driven by the applied input the
#   control cancels from the error equation, so this is structural, not a tuning issue. The
#   offline replay of the printed (5.10) observer (driven by the un-deformed linear control)
#   along the same adaptive run gives RMS 2.6e-3 / 0.062, **2.7x smaller** (the non-adaptive run
#   is unchanged: there `u = u_lin`). That would explain the thesis's statement; testing it in
#   closed loop needs the observer input as a plant option (the plant's dynamics do not see
#   `u_desired` today).
# * The control signals of the two runs differ by 4 % RMS at `c = 3` (Figs 5.40/5.41: "the
#   relative differences are small").
# * Classification artefact: at `c = 0` the model is exact, the non-adaptive response error is at
#   the rounding level (5e-15) and the adaptive one is not: the map with slope `s` follows the
#   moving `r_Des` with a lag, `r_n - r_Des_n = s (r_{n-1} - r_Des_n)`, an error of about
#   `s / (1 - s)` times the change of `r_Des` per cycle (0.06 at `A_c = 1e-7`, `s = 0.9`; 1.8e-8,
#   only the sigmoid's curvature, at the deadbeat `A_c = 1e-6`). The ratio triggers the `spurious`
#   label although the tracking is identical (RMS 0.0179 in both runs).
