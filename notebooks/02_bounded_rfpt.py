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
# # 02 Bounded RFPT on the affine response (thesis section 4.2)
#
# `K_s = 10`, `K_c = +-1000`, `B_c = +-1`, P-type desired response, `r0 = 0`. The thesis writes
# the bounded law only in vector form (3.5); two 1-D readings exist:
# `bounded` (the literal formula with `e = sign(h)`) and `bounded_signed` (the signed
# SISO reading). Both are drawn side by side. `RFPT_TINY=1` runs tiny grids.

# %%
import os

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import rfpt_jax  # noqa: F401
from rfpt_jax import plot
from rfpt_jax.config.schema import parse_config
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays

TINY = os.environ.get("RFPT_TINY") == "1"
N_A, N_KS, STEPS, TAIL = (16, 4, 600, 100) if TINY else (281, 60, 4000, 1000)
VARIANTS = ("bounded", "bounded_signed")


def config(variant, grid, **ctrl):
    raw = {
        "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": 0.0},
        "controller": {
            "variant": variant,
            "sigmoid": "rational",
            "K_s": 10.0,
            "K_c": -1000.0,
            "B_c": 1.0,
            "A_c": 1e-3,
            "Lam": 0.9,
            **ctrl,
        },
        "run": {"steps": STEPS, "tail": TAIL},
        "grid": grid,
    }
    return parse_config(raw)


def G_of_r(variant, r, **ctrl):
    """The one-step map G(r) (response f(r) = r + 1, P-type r_des) evaluated on an array of r."""
    resolved = config(variant, {}, **ctrl)
    step = resolved.problem().map_fn({**resolved.base, **ctrl})
    return np.asarray(jax.vmap(lambda x: step(x[None])[0])(jnp.asarray(r)))


# %% [markdown]
# ## Global shape of G(r): the 4.2 settings and the dangerous one

# %%
r = np.linspace(-80, 60, 200 if TINY else 2000)
settings = [
    ("A_c=1e-4 (monotone)", dict(A_c=1e-4)),
    ("A_c=1e-3 (precursor)", dict(A_c=1e-3)),
    ("A_c=2e-3 (chattering)", dict(A_c=2e-3)),
    ("dangerous K_c=+1000, A_c=1e-2", dict(A_c=1e-2, K_c=1000.0)),
]
fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
for ax, variant in zip(axes, VARIANTS):
    for label, ctrl in settings:
        ax.plot(r, G_of_r(variant, r, **ctrl), lw=1, label=label)
    ax.plot(r, r, "k:", lw=0.7, label="G = r")
    ax.axvline(4.0, color="grey", lw=0.5)
    ax.set(title=f"{variant}", xlabel="r", ylim=(-120, 120))
axes[0].set_ylabel("G(r)")
axes[1].legend(fontsize=7)

# %% [markdown]
# ## Regimes over A_c for the four sign combinations, both readings

# %%
for variant in VARIANTS:
    resolved = config(variant, {"A_c": {"logspace": [-5, -1.5, N_A]}, "K_c": [-1000.0, 1000.0], "B_c": [-1.0, 1.0]})
    axes_ = resolved.cfg.axes()
    data = plot.from_arrays(axes_, sweep_to_arrays(resolved.problem(), Grid(axes_, resolved.base)), variant)
    for B in (-1.0, 1.0):
        fig = plot.regime_map(data, "A_c", "K_c", {"B_c": B})
        fig.axes[0].set_title(f"{variant}, B_c = {B:g}")
        display(fig)  # noqa: F821  (IPython)
    r_fin = data.fields["r_final"]
    print(
        variant,
        "dangerous (K_c=+1000, B_c=+1) at A_c~1e-2: regime",
        data.codes[int(data.fields["regime"][np.argmin(abs(axes_["A_c"] - 1e-2)), 1, 1])],
        ", r_final",
        float(r_fin[np.argmin(abs(axes_["A_c"] - 1e-2)), 1, 1]),
    )

# %% [markdown]
# ## The effect of K_s (K_c = -1000, B_c = 1)

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
for variant in VARIANTS:
    resolved = config(variant, {"A_c": {"logspace": [-5, -1.5, N_A]}, "K_s": {"logspace": [0, 2.5, N_KS]}})
    axes_ = resolved.cfg.axes()
    data = plot.from_arrays(axes_, sweep_to_arrays(resolved.problem(), Grid(axes_, resolved.base)), variant)
    fig = plot.regime_map(data, "A_c", "K_s")
    fig.axes[0].set_title(f"{variant}: regimes over (A_c, K_s)")
    display(fig)  # noqa: F821

# %% [markdown]
# ## What we see
#
# * With `K_c = -1000, B_c = 1` both readings reproduce the 4.2 sequence: monotone at 1e-4,
#   precursor at 1e-3, bounded chattering at 2e-3 (the bounded law keeps the orbit within
#   about `K_s` of `r*` where the unbounded (2.1) would diverge).
# * The "dangerous" setting `B_c K_c > 0` with large `A_c` never reaches `r*`. The signed reading
#   (`bounded_signed`) locks on a flat **spurious fixed point** near -26.5 (Fig 4.14 shows -53
#   at 2e-3); the literal reading (`bounded`) behaves differently there: the thesis does not say which
#   1-D reading its figures used, and the two pictures of `G(r)` show why they part: the literal one has a
#   jump at `r*` (`e = sign(h)`), the signed one is smooth.
# * `K_s` is the size of the largest correction the bounded law makes (`|G - r| <~ K_s`
#   far from `r*`): the `(A_c, K_s)` maps show how far the monotone / precursor / chattering
#   boundaries in `A_c` move with it for each reading (compare the two panels; the thesis
#   only uses `K_s = 10`).
