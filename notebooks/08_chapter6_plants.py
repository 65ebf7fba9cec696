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
# # 08 Chapter-6 plants: wing, 4th-order SISO and MIMO, DC-motor WMR, aeroplane, caster cart
#
# Four shipped closed-loop configs (1 ms cycle, explicit Euler, evaluation after the transient):
#
# * **aeroelastic wing** (6.1.1, Figs 6.2 - 6.12): (6.1) with the corrected
#   `k_a`, `I_b = 1e-5`, `c_bs = 4.182e-4`, `U = 14.1 m/s`, only the flap `beta` controlled through
#   the flap row of (6.2). `configs/wing.yaml`: RFPT-based MRAC (reference `I = 2 I_b`, `c = 1.1 c_bs`),
#   PID `Lam = 15/s`, `K_c = -1e3` (sign flipped, see the config), `A_c = 2.5e-4` (printed 2.5e4);
#   `configs/wing_pi.yaml`: plain RFPT (`0.8 I_b`, `0.8 c_bs`) with the PI block `[I, P, D] = [200, 1000, 0]`,
#   `K_c = -1e6`, `A_c = 1.25e-6`; the MRAC PI variant `A_c = 5e-7`;
# * **polynomial differentiator** (6.3.1.3, Figs 6.35 - 6.39) and the **4th-order SISO plant
#   driven through a spring** (6.3.1, Figs 6.40/6.41, `configs/spring4.yaml`): (6.14)
#   `(s + 1)^4`, model (6.15) `Omega_mod = 2`, `m~ = 3` (`df/dr = 3`), kinematic block (6.17)
#   `Lam = 10/s`, bounded RFPT `K_c = -1e9`, `K_s = 3e4`, `A_c = 1e-10`; only `q` measured, `q'..q''''`
#   from the 9-point polynomial differentiator;
# * **two point masses and a directional spring** (6.3.2, Figs 6.42 - 6.47,
#   `configs/twomass.yaml`): the (6.21) - (6.24) cascade with the model, MIMO RFPT (6.25)
#   `K = -1e5`, `B = 1`, `A = 1e-6`, tilted-ellipse nominal (ours);
# * **WMR with DC motors** (6.2, Figs 6.28 - 6.34, `configs/wmr_dc.yaml`): order-reduced
#   control, least-squares allocation (6.7) onto the wheel accelerations, `B_c = -1`, `K_c = 1e8`,
#   `A_c = 5e-9`, `Lam = 0.5` and `1/s`, a slalom nominal (ours).
#
# Sections 6 and 7: the small aeroplane (6.1.2, `configs/aeroplane.yaml`) and the
# caster-supported cart (6.4, `configs/caster_cart.yaml`).
# `RFPT_TINY=1` runs short simulations on tiny grids (CI).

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
from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.config.schema import load_config
from rfpt_jax.controllers.differentiator import (
    PolynomialDifferentiator,
    chained_differences,
)
from rfpt_jax.io.traces import read_trace
from rfpt_jax.sweep.runner import sweep_to_file

TINY = os.environ.get("RFPT_TINY") == "1"
CONFIGS = Path(rfpt_jax.__file__).resolve().parents[1] / "configs"
OUT = Path(tempfile.mkdtemp(prefix="nb08-"))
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


def jump_rms(u):
    """RMS of the second difference ``u_n - 2 u_{n-1} + u_{n-2}`` (cycle-to-cycle fluctuation)."""
    return rms(np.diff(u, 2, axis=0))


def tracking_plot(data, x, curve, title, unit=""):
    """RMS tracking error of output 0 against axis ``x`` for each value of axis ``curve``,
    non-adaptive dashed; divergent points left out."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for j, v in enumerate(data.axes[curve]):
        y = np.where(data.fields["regime"][:, j] == 4, np.nan, data.fields["tracking_rms"][:, j, 0])
        (line,) = ax.loglog(data.axes[x], y, "o-", ms=3, label=f"adaptive, {curve} = {v:g}")
        ax.axhline(data.fields["tracking_rms_baseline"][0, j, 0], color=line.get_color(), ls="--", lw=0.8)
    ax.set(xlabel=x, ylabel=f"RMS tracking error {unit}", title=title)
    ax.legend(fontsize=7)
    return fig


# %% [markdown]
# ## 1. Aeroelastic wing (6.1.1)
# With the corrected parameters the open loop is stable at 10 m/s and flutters at 14.1 m/s;
# `df/dr = [M^-1]_33 I~ = 0.8` for the plain-RFPT model.

# %%
WDUR = 3.0 if TINY else 10.0
w_cfg, w_file, wing = sweep(
    "wing.yaml",
    "wing",
    f"simulation.duration={WDUR}",
    "grid={A_c: [2.5e-5, 2.5e-4, 1.0e-3], U: [10.0, 14.1]}"
    if TINY
    else "grid={A_c: [1.0e-5, 2.5e-5, 5.0e-5, 1.0e-4, 2.5e-4, 5.0e-4, 1.0e-3, 2.0e-3], U: [10.0, 14.1]}",
    "traces=[{A_c: 2.5e-4, U: 14.1}]",
)
pl, p = w_cfg.plant, {k: jnp.asarray(v) for k, v in w_cfg.base.items()}
jac = jax.jit(lambda U: jax.jacfwd(lambda x: pl.dynamics(x, jnp.zeros(1), dict(p, U=U)))(jnp.zeros(6)))
for U in (5.0, 10.0, 14.1):
    print(
        f"U = {U:4.1f} m/s: largest real part of the open-loop eigenvalues {np.linalg.eigvals(np.asarray(jac(U))).real.max():+.3f} /s"
    )
x = jnp.array([0.01, 0.05, 0.02, 0.1, -0.2, 0.3])


@jax.jit
def dfdr(ratio):
    """d(realized beta'')/d(required beta'') of the model with I~ = ratio I_b, at the state x."""
    q = dict(p, I_b_ratio=ratio)
    return jax.grad(lambda r: pl.response(x, pl.dynamics(x, pl.control(x, jnp.stack([r]), q), q), q)[0])(1.0)


for ratio in (0.8, 2.0):
    print(f"df/dr with I~ = {ratio} I_b: {float(dfdr(ratio)):.4f}")

# %%
display(plot.trace(w_file, panels=("trajectory", "tracking error", "force")))  # noqa: F821
tr = read_trace(w_file)
late = tr["t"] >= 1.0
e, eb = (tr["y_nominal"] - tr["y"])[late, 0], (tr["y_nominal"] - tr["y_baseline"])[late, 0]
print(
    f"MRAC PID, A_c = 2.5e-4, U = 14.1: beta RMS adaptive {rms(e):.3g} rad, non-adaptive {rms(eb):.3g}; "
    f"mean error {e.mean():.2g} vs {eb.mean():.2g}"
)
print(
    f"  mean |u_rec - u_des| {np.abs(tr['u_recalculated'] - tr['u_desired'])[late].mean():.3g}, "
    f"mean |u - u_des| {np.abs(tr['u_exerted'] - tr['u_desired'])[late].mean():.3g} rad (Fig 6.8 / 6.12)"
)
print(
    "  plunge h, pitch alpha: largest |value| in the second half",
    np.abs(tr["state"][tr["t"] >= WDUR / 2, :2]).max(axis=0),
)

# %%
display(plot.regime_map(wing, "A_c", "U"))  # noqa: F821
for j, U in enumerate(wing.axes["U"]):
    print(
        f"U = {U:g}: regimes",
        [wing.codes[int(c)] for c in wing.fields["regime"][:, j]],
        "\n   exponents [1/s]",
        wing.fields["lyapunov"][:, j],
        "\n   chatter index",
        wing.fields["chatter_index"][:, j],
    )
tracking_plot(wing, "A_c", "U", "wing MRAC PID (dashed: non-adaptive)", "[rad]")

# %% [markdown]
# ### Plain RFPT with the PI block, and MRAC PI (Figs 6.2 - 6.7)
# One compiled problem (`wing_pi.yaml`), several parameter sets vmapped at once.

# %%
pi = load_config(CONFIGS / "wing_pi.yaml", [f"simulation.duration={WDUR}", "grid={}", "traces=[]"])
sets = [dict(A_c=a) for a in ((1.0e-6, 1.25e-6, 1.8e-6) if TINY else (3.2e-7, 5.6e-7, 1.0e-6, 1.25e-6, 1.8e-6, 3.2e-6))]
sets += [dict(A_c=1.25e-6, U=10.0), dict(A_c=5.0e-7, I_b_ratio=2.0, c_ratio=1.1)]
P = {k: np.array([s.get(k, v) for s in sets], float) for k, v in pi.base.items()}
pts = {k: np.asarray(v) for k, v in jax.jit(jax.vmap(pi.problem().point))(P).items()}
for i, s in enumerate(sets):
    what = "MRAC PI" if s.get("I_b_ratio") else "plain PI"
    div, base = int(pts["diverged_at"][i]), pts["tracking_rms_baseline"][i, 0]
    print(
        f"{what:8} {s}: {REGIME_NAMES[int(pts['regime'][i])]:>10}, adaptive "
        + (f"diverged at t = {div * 1e-3:.2f} s" if div >= 0 else f"RMS {pts['tracking_rms'][i, 0]:.3g}")
        + (f", non-adaptive RMS {base:.3g}" if np.isfinite(base) else ", non-adaptive diverged")
    )

# %% [markdown]
# ## 2. Polynomial differentiator (6.3.1.3)
# Degree 4 over 17 points at 1 ms (the figures' test) on `sin 2t`: amplitudes `2^k`. Then an
# Euler-integrated sine read with a resolution of 1e-10, differentiated four times by chained
# differences (Figs 6.36/6.37) and by the polynomial fit (Figs 6.38/6.39).

# %%
dt, w = 1e-3, 2.0
d17 = PolynomialDifferentiator(order=4, half_width=8, at="center")
t = np.arange(int(2 * np.pi / w / dt) + 40) * dt
print(
    "amplitudes of the estimates of sin(2t), derivatives 0..4:",
    np.abs(np.asarray(d17.apply(np.sin(w * t), dt))).max(axis=0),
)
n = 2000 if TINY else 6000
t = np.arange(n) * dt
y = np.concatenate([[0.0], np.cumsum(dt * w * np.cos(w * t[:-1]))])  # Euler: y_i = y_{i-1} + dt y'(t_{i-1})
y = np.round(y / 1e-10) * 1e-10
true4 = w**4 * np.sin(w * t)
chained = np.asarray(chained_differences(y, dt, 4)[4])
poly = np.asarray(d17.apply(y, dt))[:, 4]
tp = t[d17.half_width : d17.half_width + len(poly)]
print(
    f"4th derivative RMS error: chained differences {rms(chained - true4[4:]):.3g}, "
    f"polynomial (17 points, centre) {rms(poly - true4[d17.half_width : d17.half_width + len(poly)]):.3g}"
)
fig, ax = plt.subplots(figsize=(8, 3.2))
ax.plot(t[4:], chained, lw=0.4, color="0.6", label="chained differences")
ax.plot(tp, poly, lw=1, label="polynomial differentiator")
ax.plot(t, true4, "k--", lw=0.8, label="16 sin 2t")
ax.set(ylim=(-400, 400), xlabel="t [s]", title="4th derivative of an Euler-integrated, quantised sine")
ax.legend(fontsize=7)

# %% [markdown]
# ## 3. 4th-order SISO plant through a spring (6.3.1)

# %%
SDUR = 2.5 if TINY else 10.0
s_cfg, s_file, spring = sweep(
    "spring4.yaml",
    "spring4",
    f"simulation.duration={SDUR}",
    "grid={A_c: [1.0e-10, 5.6e-10], Lam: [10.0]}" if TINY else "grid={A_c: {logspace: [-11, -9, 9]}, Lam: [5.0, 10.0]}",
    "traces=[{A_c: 1.0e-10, Lam: 10.0}]",
)
display(plot.trace(s_file, panels=("tracking error", "response", "force")))  # noqa: F821
tr = read_trace(s_file)
late = tr["t"] > 1.0
i, j = int(np.argmin(np.abs(spring.axes["A_c"] - 1e-10))), int(np.argmin(np.abs(spring.axes["Lam"] - 10.0)))
print(
    f"A_c = 1e-10, Lam = 10: RMS adaptive {spring.fields['tracking_rms'][i, j, 0]:.3g}, non-adaptive "
    f"{spring.fields['tracking_rms_baseline'][i, j, 0]:.3g}; deformation slope {spring.fields['deformation_slope'][i, j]:.3f} "
    f"(1 - 1e-10 1e9 3 = 0.7)"
)
print(
    f"  mean |realized - desired| q'''' {np.abs(tr['f'] - tr['r_des'])[late].mean():.3g}, "
    f"mean |deformed - desired| {np.abs(tr['r'] - tr['r_des'])[late].mean():.3g} (Fig 6.41)"
)

# %%
display(plot.regime_map(spring, "A_c", "Lam"))  # noqa: F821
print("spring4 regimes at Lam = 10:", [spring.codes[int(c)] for c in spring.fields["regime"][:, j]])
tracking_plot(spring, "A_c", "Lam", "spring4 (dashed: non-adaptive)", "[m]")

# %% [markdown]
# ## 4. Two point masses and a directional spring (6.3.2)

# %%
TDUR = 2.5 if TINY else 20.0
t_cfg, t_file, two = sweep(
    "twomass.yaml",
    "twomass",
    f"simulation.duration={TDUR}",
    f"simulation.transient={1.0 if TINY else 2.0}",
    "grid={A_c: [1.0e-7, 1.0e-6], Lam_y: [12.0]}"
    if TINY
    else "grid={A_c: {logspace: [-7, -5, 9]}, Lam_y: [12.0, 20.0]}",
    "traces=[{A_c: 1.0e-6, Lam_y: 12.0}]",
)
display(plot.trace(t_file, panels=("tracking error", "force", "non-adaptive force")))  # noqa: F821
tr = read_trace(t_file)
late = tr["t"] >= t_cfg.cfg.simulation.transient
print(
    "A_c = 1e-6: RMS (x1, x2, x3) adaptive",
    rms((tr["y_nominal"] - tr["y"])[late]),
    "m, non-adaptive",
    rms((tr["y_nominal"] - tr["y_baseline"])[late]),
)
edges = np.linspace(t_cfg.cfg.simulation.transient, TDUR, 4)
for a, b in zip(edges[:-1], edges[1:]):
    m = (tr["t"] >= a) & (tr["t"] < b)
    print(
        f"  non-adaptive, t in [{a:g}, {b:g}) s: largest |error| {np.abs(tr['y_nominal'] - tr['y_baseline'])[m].max():.3g} m"
    )
print(
    f"force 2nd-difference RMS: adaptive {jump_rms(tr['u_exerted'][late]).max():.3g} N, "
    f"non-adaptive {jump_rms(tr['u_exerted_baseline'][late]).max():.3g} N (force RMS {rms(tr['u_exerted'][late]).max():.3g} N)"
)

# %%
display(plot.regime_map(two, "A_c", "Lam_y"))  # noqa: F821
plot.lyapunov_map(two, "A_c", "Lam_y")

# %%
print(
    "deformation slope at Lam_y = 12:",
    two.fields["deformation_slope"][:, 0],
    "; exponents [1/s]:",
    two.fields["lyapunov"][:, 0],
)

# %% [markdown]
# ## 5. WMR with DC motors, order reduction (6.2)
# The least-squares wheel accelerations of (6.7) do not depend on `kappa`; checked against a
# direct weighted least-squares solve. Then the adaptive claim (Figs 6.28 - 6.34).

# %%
WMR = 6.0 if TINY else 25.0
m_cfg, m_file, wmr = sweep(
    "wmr_dc.yaml",
    "wmr_dc",
    f"simulation.duration={WMR}",
    f"simulation.transient={3.0 if TINY else 5.0}",
    "grid={A_c: [1.0e-9, 5.0e-9], Lam: [0.5, 1.0]}"
    if TINY
    else "grid={A_c: {logspace: [-10, -8, 9]}, Lam: [0.5, 1.0]}",
    "traces=[{A_c: 1.0e-9, Lam: 0.5}, {A_c: 1.0e-9, Lam: 1.0}]",
)
pl, p = m_cfg.plant, {k: jnp.asarray(v) for k, v in m_cfg.base.items()}
s = jnp.array([0.3, -0.2, 0.7, 4.0, -2.0, 0.0, 0.0])
X2 = jnp.array([0.4, -0.3, 0.2])
th, wv, r, D = 0.7, np.array([4.0, -2.0]), float(p["r"]), float(p["D"])
Jm = np.array([[r / 2 * np.cos(th)] * 2, [r / 2 * np.sin(th)] * 2, [r / (2 * D), -r / (2 * D)]])
vs, om = r / 2 * wv.sum(), r / (2 * D) * (wv[0] - wv[1])
cen = np.array([-vs * np.sin(th) * om, vs * np.cos(th) * om, 0.0])  # X'' = Jm q'' + cen (6.5)
for kappa in (0.1, 1.0, 10.0):
    Wt = np.diag([1.0, 1.0, kappa])
    ls = np.linalg.solve(Jm.T @ Wt @ Jm, Jm.T @ Wt @ (np.asarray(X2) - cen))
    print(f"kappa = {kappa:4}: weighted LS {ls}, plant.allocate {np.asarray(pl.allocate(s, X2, p))}")

# %%
display(plot.regime_map(wmr, "A_c", "Lam"))  # noqa: F821
display(tracking_plot(wmr, "A_c", "Lam", "WMR: x (dashed: non-adaptive)", "[m]"))  # noqa: F821
for j, lam in enumerate(wmr.axes["Lam"]):
    print(f"Lam = {lam:g}: regimes", [wmr.codes[int(c)] for c in wmr.fields["regime"][:, j]])
    print("   non-adaptive RMS (x, y, theta)", wmr.fields["tracking_rms_baseline"][0, j])
    for a, v, d in zip(wmr.axes["A_c"], wmr.fields["tracking_rms"][:, j], wmr.fields["diverged_at"][:, j]):
        print(f"   A_c = {a:.2g}: adaptive", f"diverged at t = {d * 1e-3:.2f} s" if d >= 0 else f"RMS {v}")

# %%
for i in (0, 1):
    tr = read_trace(m_file, i)
    print(
        f"trace {tr['point']}:",
        "diverged at t = %.2f s" % tr["t"][np.argmax(tr["frozen"])] if tr["frozen"].any() else "bounded",
    )
    for a in np.arange(0.0, WMR, WMR / 5):
        m = (tr["t"] >= a) & (tr["t"] < a + WMR / 5) & ~tr["frozen"]
        if m.any():
            print(
                f"  t in [{a:4.1f}, {a + WMR / 5:4.1f}): RMS error adaptive {rms((tr['y_nominal'] - tr['y'])[m])}, "
                f"non-adaptive {rms((tr['y_nominal'] - tr['y_baseline'])[m])}; voltage RMS {rms(tr['u_exerted'][m]).max():.3g} V "
                f"(non-adaptive {rms(tr['u_exerted_baseline'][m]).max():.3g} V)"
            )
plot.trace(m_file, {"A_c": 1.0e-9, "Lam": 0.5}, panels=("trajectory", "tracking error", "force"))

# %% [markdown]
# ## 6. Small aeroplane, longitudinal (6.1.2)
# `configs/aeroplane.yaml`: the column-block `A_long` (open-loop eigenvalues about -4.43 +- 10.1i, -0.055 +- 0.57i, -2.90 and ~0), model
# matrices 0.8x, `u` of response order 2 (3rd-order PID block) and `w` of order 1 (2nd order),
# `Lam = 12/s`, a throttle disturbance. The claim: adaptivity cuts the longitudinal tracking error
# by more than an order of magnitude.

# %%
a_cfg, a_file, plane = sweep(
    "aeroplane.yaml",
    "aeroplane",
    *(
        ["simulation.duration=4.0", "simulation.transient=1.0", "grid={A_c: [1.0e-8, 1.0e-7, 1.0e-6], Lam: [12.0]}"]
        if TINY
        else []
    ),
)
pl, p = a_cfg.plant, {k: jnp.asarray(v) for k, v in a_cfg.base.items()}
from rfpt_jax.plants.aeroplane import longitudinal_matrix  # noqa: E402

print("open-loop eigenvalues of the column-block A_long:", np.sort_complex(np.linalg.eigvals(longitudinal_matrix())))
j = list(plane.axes["Lam"]).index(12.0)
print("non-adaptive RMS (u, w):", plane.fields["tracking_rms_baseline"][0, j])
for a, v, reg in zip(plane.axes["A_c"], plane.fields["tracking_rms"][:, j], plane.fields["regime"][:, j]):
    gain = "" if reg == 4 else f", gain {plane.fields['tracking_rms_baseline'][0, j] / v}"
    print(f"  A_c = {a:.2g}: {plane.codes[int(reg)]:10s}" + ("" if reg == 4 else f" adaptive RMS {v}") + gain)
display(tracking_plot(plane, "A_c", "Lam", "aeroplane: u (dashed: non-adaptive)", "[m/s]"))  # noqa: F821

# %% [markdown]
# ## 7. Caster-supported cart with an offset mass centre and DC motors (6.4)
# `configs/caster_cart.yaml`: the axle midpoint is tracked (the mass centre is 0.5 m away), order
# reduced from 3 to 2 (PD block, `Lam = 3/s`), `K_c = 1e4`, `B_c = -1`, a circle nominal with
# increasing speed; the grid crosses `A_c` with the coil inductance `L` (printed 0.5 H).

# %%
c_cfg, c_file, cart = sweep(
    "caster_cart.yaml",
    "caster_cart",
    *(
        [
            "simulation.duration=4.0",
            "simulation.transient=1.0",
            "grid={A_c: [1.0e-6, 1.0e-5], L: [0.1, 0.5]}",
            "traces=[]",
        ]
        if TINY
        else []
    ),
)
for j, L in enumerate(cart.axes["L"]):
    print(f"L = {L:g} H: non-adaptive RMS (qv, R1, R2) {cart.fields['tracking_rms_baseline'][0, j]}")
    for a, v, reg, u in zip(
        cart.axes["A_c"],
        cart.fields["tracking_rms"][:, j],
        cart.fields["regime"][:, j],
        cart.fields["control_rms"][:, j],
    ):
        print(f"   A_c = {a:.2g}: {cart.codes[int(reg)]:10s} adaptive RMS {v}, voltage RMS {float(u):.3g} V")

# %% [markdown]
# ## What we see
#
# Numbers from the full-size run (`RFPT_TINY` unset); the cells above print them.
#
# **Wing (6.1.1)**
#
# * **6.1.1 reproduced** with the corrected parameters: largest open-loop real part -0.72 /s at
#   5 m/s, -0.03 /s at 10 m/s, +0.99 /s at 14.1 m/s (flutter); `df/dr = 0.800` for the plain
#   model, 2.000 in the MRAC reference's acceleration space.
# * **MRAC PID (Figs 6.10 - 6.12) reproduced**: beta RMS 2.7e-3 rad adaptive vs 3.3e-2
#   non-adaptive (12x), error centred on 0 (mean 8e-6 vs 1.2e-4); the MRAC illusion: mean
#   `|u_rec - u_des|` 5.5e-3 against `|u - u_des|` 5.2e-2 rad. Beyond the text: only the flap is
#   controlled, and plunge and pitch keep swinging in a limit cycle (alpha up to 0.35 rad,
#   h 0.026 m in the second half). The map is monotone for `A_c` 2.5e-5 .. 2.5e-4 at 14.1 m/s,
#   precursor at 5e-4, alternating control (`periodic`, chatter index 0.85 - 1) from 1e-3;
#   1e-5 is too slow (divergent at 14.1 m/s). The largest exponent is +0.5 .. 1 /s everywhere,
#   below the 10 /s chaos threshold at 1 ms (labelled stable).
# * **Plain PI (Figs 6.2 - 6.4)**: better damped, reproduced in a **narrow window of `A_c`**:
#   RMS 0.060 / 0.0275 / 0.0105 at `A_c` = 1e-6 / 1.25e-6 (the thesis value) / 1.8e-6 against
#   0.116 non-adaptive; 3.2e-6 diverges at once, and 5.6e-7 and below diverge late (6 - 9 s). Not
#   in the text: at 10 m/s the same adaptive PI is *worse* than the PI alone (0.052 vs 0.015).
#   The offset of the non-adaptive PI run (error centred in the negative region) is not checked here.
# * **MRAC PI (Fig 6.7) reproduced**: the non-adaptive run diverges, the adaptive one tracks
#   (RMS 0.021).
#
# **Polynomial differentiator reproduced**: amplitudes 1, 2, 4, 8, 16 on `sin 2t`; on the
# Euler-integrated, quantised sine the 4th-derivative RMS error is 0.44 against 240 for chained
# differences (Figs 6.36 - 6.39).
#
# **4th-order SISO reproduced**: RMS 2.1e-4 adaptive vs 2.9e-3 non-adaptive (14x) with
# `q'..q''''` estimated from `q` alone; deformation slope 0.700 = `1 - 1e-10 1e9 3`; realized
# `q''''` close to the desired one (mean gap 5.1) while the deformed one differs (88), Fig 6.41.
# The map stays monotone up to `A_c = 3.2e-10`, precursor at 5.6e-10 (the most precise, 5e-5),
# periodic chattering at 1e-9.
#
# **Two masses**: the tracking part is **reproduced** (RMS (1.8, 1.1, 1.4)e-5 m adaptive vs
# (6.9, 4.1, 5.4)e-4 m, about 40x). **Not reproduced**: the non-adaptive run does not diverge
# (its largest error settles at 9e-4 m in the last two thirds) and neither run shows hectic force
# fluctuations (second-difference RMS 1.5e-6 N in both, forces of 39 N). The regime is `periodic`
# only because `df/dr = 0` within a cycle (slope exactly 1); `A_c = 1e-7` and `>= 1.8e-6` are
# chaotic (exponents 46 - 83 /s), `>= 5.6e-6` diverges within 0.1 s. Beyond the text: the chaotic
# `A_c = 1e-7` point is sensitive to rounding: in a sweep with another grid shape and evaluation
# window the same point diverged at 14.8 s instead of staying bounded (a property of the chaotic
# loop, not a defect of the grid; the plant is flagged `chaotic_startup`).
#
# **WMR with DC motors**
#
# * **Allocation checked**: the allocation equals the weighted least-squares solution for every `kappa`.
#   The non-adaptive order-reduced controller tracks, tighter with the larger `Lam` (RMS
#   (0.12, 0.13, 0.14) at 0.5, (0.062, 0.047, 0.055) at 1; Figs 6.28/6.29).
# * **Adaptive: not reproduced at the printed settings.** At `Lam = 1` every `A_c` from 1e-10 to
#   1e-8 diverges (after 3.5 - 16.7 s; the printed 5e-9 lies between 3.2e-9, 7.9 s, and 5.6e-9,
#   5.5 s). At `Lam = 0.5` the printed 5e-9 diverges too (5.6e-9: 13 s).
# * Not said before (the plant's docstring and the README state divergence for every `A_c`):
#   at `Lam = 0.5` and **`A_c = 1e-9`** (5x below the printed value) the adaptive loop stays
#   bounded over 25 s and tracks **25 - 75x better** than the non-adaptive one (RMS
#   (1.6, 3.2, 4.8)e-3 vs (0.12, 0.13, 0.14)), at the cost of large voltages that decay slowly
#   (RMS 1.8e4 V in the first 5 s, 2.0e3 V in the last 5 s, against ~500 V non-adaptive): "hectic
#   initially, then smooth" in the thesis's words, but kV with these motor constants. It is
#   labelled `spurious` because its wheel-acceleration response error exceeds twice the
#   non-adaptive one. The window is narrow: 3.2e-9 is still bounded at 25 s but its error grows.
#
# **Small aeroplane, longitudinal (6.1.2)**: the column-block `A_long` has the eigenvalues
# (-4.43 +- 10.1i, -2.90, -0.055 +- 0.57i, ~0). **Reproduced**: at the config's `A_c = 1e-7`
# (`Lam = 12/s`, model 0.8x, throttle disturbance) the RMS errors of `(u, w)` are
# (4.3e-6, 2.6e-6) against (3.2e-4, 1.1e-4) non-adaptive: 75x and 41x, more than the order of
# magnitude the thesis reports. The gain grows with `A_c` (monotone up to 5.6e-7, 216x / 331x),
# precursor oscillations at 1e-6 (242x / 1000x), divergence from 1.8e-6 and below 1e-8 (too slow
# to follow the disturbance), the window the linear theory of the map gives (`df/dr` 1.5625 and
# 1.25). The lateral subsystem with the precursor rule is `configs/aeroplane_lat.yaml`
# (`tests/test_aeroplane.py`).
#
# **Caster cart (6.4)**: **not reproduced with the printed coil inductance `L = 0.5 H`**: up to
# `A_c = 3.2e-5` the adaptive cart is lost (`spurious`, errors of metres) and from 1e-4 it tracks
# (qv error 1.5e-3 .. 6.5e-5 against 2.4e-3) only with 5e4 - 7e4 V RMS. **Reproduced with a faster
# coil** (`L` = 0.05 .. 0.1 H): for `A_c` 3.2e-7 .. 3.2e-5 the loop is monotone at about 27 V and
# tracks the axle midpoint (0.5 m from the mass centre) with the order reduced from 3 to 2: qv
# error 5e-6 .. 6e-5 rad against 2.3e-3, R1 and R2 about 40x smaller than non-adaptive.
