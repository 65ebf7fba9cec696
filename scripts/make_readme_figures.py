"""Regenerate the README pictures in docs/img/ at full size (about a minute on 2 cores).

.venv/bin/python scripts/make_readme_figures.py
"""

from pathlib import Path

import numpy as np

import rfpt_jax  # noqa: F401  (float64)
from rfpt_jax import plot
from rfpt_jax.config.schema import load_config
from rfpt_jax.sweep.driver import Grid, configure_cpu_devices, sweep_to_arrays

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "img"


def run(config, overrides=()):
    resolved = load_config(ROOT / "configs" / config, list(overrides))
    axes = resolved.axes
    return plot.from_arrays(axes, sweep_to_arrays(resolved.problem, Grid(axes, resolved.base)), config)


def main():
    configure_cpu_devices()
    OUT.mkdir(parents=True, exist_ok=True)
    rmap = run("affine.yaml", ["grid.K_c={linspace: [-20, -5, 61]}"])
    fig = plot.regime_map(rmap, "A_c", "K_c")
    K = np.linspace(-20, -5, 200)
    for g, style in ((0.0, "w--"), (-1.0, "k--")):
        fig.axes[0].plot((1 - g) / (1.9 * np.abs(4 + K)), K, style, lw=1.2, label=f"G'(r*) = {g:g}")
    fig.axes[0].legend(loc="lower left", fontsize=8)
    fig.axes[0].set_title(
        "thesis 4.1: regimes of (2.1) on f(r) = r + 1, r0 = -10, analytic boundaries dashed", fontsize=9
    )
    fig.savefig(OUT / "affine_regimes.png", dpi=110)

    bif = run("affine.yaml", ["grid={A_c: {linspace: [0.05, 3.0, 1200]}}", "run.store_tail=true", "run.tail=300"])
    fig = plot.bifurcation_diagram(bif, "A_c")
    fig.axes[0].set_title("thesis 4.1: orbit diagram over A_c (K_c = -6), largest Lyapunov exponent below", fontsize=9)
    fig.savefig(OUT / "affine_bifurcation.png", dpi=110)

    basins = run("affine_basins.yaml")
    fig = plot.regime_map(basins, "r0", "A_c")
    fig.axes[0].axvline(6.0, color="w", lw=1)
    fig.axes[0].set_title(
        "basins (truncated sigmoid, eps = 1): r0 > -K_c = 6 diverges; saturated starts lock on 6", fontsize=9
    )
    fig.savefig(OUT / "affine_basins.png", dpi=110)
    for p in sorted(OUT.glob("*.png")):
        print(p.relative_to(ROOT))


if __name__ == "__main__":
    main()
