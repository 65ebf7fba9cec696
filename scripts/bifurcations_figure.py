"""The figures of the docs page "Bifurcations of the RFPT map" (docs/bifurcations-rfpt.md).

:func:`curves_map` and :func:`branches` draw them from a result file of
``configs/affine_curves.yaml`` (thesis 4.1; ``rfpt-sweep configs/affine_curves.yaml``);
:func:`make` writes both (``img/bifurcations/affine_curves.png`` and ``affine_branches.png``
under ``out_dir``): the regime map over (``A_c``, ``K_c``) with the line ``G'(r*) = 0`` (closed
form: it is not a bifurcation), the continued flip curve and, at ``K_c = -6``, the cascade's flips
and the period-3 window's fold and flip; and the orbit diagram at ``K_c = -6`` under the
continued branches (stable solid, unstable dashed).

Run by hand: ``python scripts/bifurcations_figure.py [OUT_DIR [RESULT_FILE]]`` (default ``docs``;
without a result file the config is swept on a reduced grid in memory). A docs build draws them
as two entries of its figure registry, each ``draw(result file of configs/affine_curves.yaml)``:
``curves_map`` and ``branches``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "affine_curves.yaml"
#: the reduced grid of the figure (the config's A_c axis at half the density)
GRID = ["grid.A_c={logspace: [-2, 1, 61]}", "grid.K_c={linspace: [-20, -2, 19]}", "run.steps=1500", "run.tail=300"]
K_C = -6.0  #: the thesis 4.1 gain of the one-parameter diagram


def zero_slope_A_c(K_c: np.ndarray) -> np.ndarray:
    """``A_c`` where ``G'(r*) = 1 + 1.9 A_c (4 + K_c) = 0`` (thesis 4.1, ``r* = 4``, ``Lam = 0.9``)."""
    return 1.0 / (1.9 * np.abs(4.0 + K_c))


def orbit_diagram(A_c: np.ndarray, K_c: float = K_C, transient: int = 2000, keep: int = 120) -> np.ndarray:
    """Brute force: the last ``keep`` iterates of the 4.1 map from ``r0 = -10`` per ``A_c`` (NumPy)."""
    r = np.full_like(A_c, -10.0)
    out = np.empty((keep, A_c.size))
    for n in range(transient + keep):
        x = 1.9 * A_c * (r - 4.0)
        r = (r + K_c) * (1.0 + x / (1.0 + np.abs(x))) - K_c
        if n >= transient:
            out[n - transient] = r
    return out


def curves_map(source):
    """The regime map over (``A_c``, ``K_c``) with ``G'(r*) = 0``, the continued flip curve, the
    cascade's flips and the period-3 window at ``K_c = -6``; ``source``: a result file of
    ``configs/affine_curves.yaml`` (or an in-memory result of it). Returns the Matplotlib figure."""
    import rfpt_jax as rj

    result = rj.load_result(source) if isinstance(source, (str, Path)) else source
    fig = rj.plot.regime_map(source, "A_c", "K_c")
    ax = fig.axes[0]
    K = np.linspace(-20.0, -4.2, 200)
    ax.plot(zero_slope_A_c(K), K, "w:", lw=2, label="G'(r*) = 0")
    for curve in result.curves:
        if curve.type == "PD":
            ax.plot(curve.params["A_c"], curve.params["K_c"], "k-", lw=2, label="flip curve G'(r*) = -1")
    for cascade in result.cascades:
        ax.plot(cascade.flips, np.full(len(cascade.flips), K_C), "k|", ms=12, label="cascade flips")
    windows = [sp for sp in result.special_points if sp["period"] == 3 and sp["label"] in ("LP", "PD")]
    ax.plot([sp["A_c"] for sp in windows], [K_C] * len(windows), "m^", label="period-3 fold, flip")
    ax.set_xlim(result.axes["A_c"][0], result.axes["A_c"][-1])
    ax.legend(loc="lower left", fontsize=7)
    return fig


def branches(source):
    """The orbit diagram at ``K_c = -6`` (brute force, NumPy) under the continued branches of
    ``source`` (stable solid, unstable dashed) with their special points. Returns the figure."""
    import matplotlib.pyplot as plt

    import rfpt_jax as rj

    result = rj.load_result(source) if isinstance(source, (str, Path)) else source
    fig, ax = plt.subplots(figsize=(7, 4))
    A = np.linspace(0.2, 2.2, 1200)
    ax.plot(np.broadcast_to(A, (120, A.size)).ravel(), orbit_diagram(A).ravel(), ",", color="0.5")
    for curve in result.curves:
        if curve.type == "fixed_points" and len(curve):
            a, x = curve.params["A_c"], curve.x[:, 0]
            ax.plot(np.where(curve.stable, a, np.nan), x, "b-", lw=1)
            ax.plot(np.where(curve.stable, np.nan, a), x, "r--", lw=0.8)
    for sp in result.special_points:
        if A[0] <= sp["A_c"] <= A[-1]:
            ax.annotate(sp["label"], (sp["A_c"], sp["x"][0]), fontsize=7)
    ax.set(xlim=(A[0], A[-1]), ylim=(2.5, 6.5), xlabel="A_c", ylabel="r", title=f"thesis 4.1 map at K_c = {K_C:g}")
    return fig


def make(out_dir: Path = REPO / "docs", source=None) -> list[Path]:
    """Both figures into ``out_dir/img/bifurcations/``, from the result file ``source`` (default:
    a sweep of the config on :data:`GRID` in memory). Returns the written paths."""
    import matplotlib

    matplotlib.use("Agg")
    import rfpt_jax as rj

    if source is None:
        source = rj.sweep_in_memory(rj.load_config(CONFIG, GRID))
    where = out_dir / "img" / "bifurcations"
    return [
        _save(curves_map(source), where / "affine_curves.png"),
        _save(branches(source), where / "affine_branches.png"),
    ]


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "docs"
    for p in make(out, sys.argv[2] if len(sys.argv) > 2 else None):
        print(p)
