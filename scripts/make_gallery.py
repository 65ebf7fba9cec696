"""Regenerate the docs gallery (docs/gallery.md and docs/img/gallery/*.png) from small sweeps.

Every plot kind of ``rfpt-plot`` for the open-loop maps (thesis 4.1: the affine plant with the
SISO map (2.1); thesis 3.3: a vector affine plant for the attractor) and for two closed-loop
plants (thesis 4.1.1 TORA with the precursor rule (4.5); thesis 4.3 the Van der Pol oscillator
with the bounded map). The grids are small so that the docs build stays fast (about a minute).

Run by hand: ``python scripts/make_gallery.py [OUT_DIR]`` (default: ``docs``). As a MkDocs hook
(``hooks: [scripts/make_gallery.py]`` in ``mkdocs.yml``) it runs before every build; set
``RFPT_GALLERY=skip`` to keep the existing images (e.g. for ``mkdocs serve``).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

OPEN_LOOP = [
    # (file, config, overrides)
    (
        "affine_map",
        "configs/affine.yaml",
        ["grid.A_c={logspace: [-2, 1, 61]}", "grid.K_c={linspace: [-20, -2, 10]}", "run.steps=800", "run.tail=200"],
    ),
    (
        "affine_bifurcation",
        "configs/affine.yaml",
        [
            "grid.A_c={logspace: [-1, 0.6, 240]}",
            "grid.K_c=[-6.0]",
            "run.steps=1200",
            "run.tail=200",
            "run.store_tail=true",
        ],
    ),
    (
        "affine_vector",
        "configs/affine.yaml",
        [
            "plant.M=[[1.0, 0.3], [-0.2, 1.0]]",
            "plant.r0=[-10.0, -8.0]",
            "grid.A_c=[0.2, 2.0]",
            "grid.K_c=[-6.0]",
            "run.steps=800",
            "run.tail=400",
            "run.store_tail=true",
        ],
    ),
]
CLOSED_LOOP = [
    (
        "tora",
        "configs/tora.yaml",
        [
            "grid.A_c={logspace: [-7, -3, 9]}",
            "grid.Lam=[5.0, 10.0, 20.0]",
            "grid.K_c=[-1.0e4]",
            "grid.B_c=[1.0]",
            "simulation.duration=4.0",
            "simulation.transient=1.0",
            "traces=[{A_c: 1.0e-7, v_plus: 1.0e-4, Lam: 10.0}]",
        ],
    ),
    (
        "vanderpol",
        "configs/vanderpol.yaml",
        [
            "grid.A_c={logspace: [-4, -2, 9]}",
            "grid.dA_c=[0.0]",
            "simulation.duration=6.0",
            "simulation.transient=1.0",
            "traces=[{K_s: 100.0, dA_c: 0.0, A_c: 5.0e-3}]",
        ],
    ),
]

#: (image, title, file, kind, options, what it shows)
FIGURES = [
    (
        "affine_regimes",
        "Regime map",
        "affine_map",
        "regime",
        {"x": "A_c", "y": "K_c"},
        "Thesis 4.1, (2.1): the six regimes over A_c and K_c.",
    ),
    (
        "affine_lyapunov",
        "Lyapunov map",
        "affine_map",
        "lyapunov",
        {"x": "A_c", "y": "K_c"},
        "Largest exponent per step; the colour range comes from percentiles of the bounded points, centred on 0.",
    ),
    (
        "affine_bifurcation",
        "Bifurcation diagram",
        "affine_bifurcation",
        "bifurcation",
        {"x": "A_c"},
        "Tail iterates against A_c at K_c = -6, coloured by regime, exponent underneath (thesis 4.1).",
    ),
    (
        "affine_attractor",
        "Attractor",
        "affine_vector",
        "attractor",
        {"point": {"A_c": 2.0}},
        "Tail of a vector affine plant (thesis 3.3) at A_c = 2.",
    ),
    (
        "tora_regimes",
        "TORA regime map",
        "tora",
        "regime",
        {"x": "A_c", "y": "v_plus", "select": {"Lam": 10.0}},
        "Thesis 4.1.1: fixed A_c (v_plus = 0) against the precursor rule (4.5); few-valued axes are drawn as categories.",
    ),
    (
        "tora_lyapunov",
        "TORA Lyapunov map",
        "tora",
        "lyapunov",
        {"x": "A_c", "y": "Lam", "select": {"v_plus": 0.0}},
        "Largest exponent per second over A_c and the kinematic block's Lambda.",
    ),
    (
        "tora_trace",
        "TORA trace",
        "tora",
        "trace",
        {},
        "The default six panels of thesis Figs 4.5-4.9: trajectories, |tracking error| (log), responses, forces, A_c and the forgetting integral.",
    ),
    (
        "vanderpol_regimes",
        "Van der Pol regime map",
        "vanderpol",
        "regime",
        {"x": "A_c", "y": "K_s"},
        "Thesis 4.3: the bounded map (3.5) with K_s = 100 against an effectively unbounded K_s = 1e9.",
    ),
    (
        "vanderpol_lyapunov",
        "Van der Pol Lyapunov map",
        "vanderpol",
        "lyapunov",
        {"x": "A_c", "y": "K_s"},
        "Largest exponent per second.",
    ),
    (
        "vanderpol_trace",
        "Van der Pol trace",
        "vanderpol",
        "trace",
        {},
        "Fixed A_c (no tuning): four panels, no A_c panel.",
    ),
]


def sweep_all(work: Path) -> dict[str, Path]:
    """Run every small sweep into ``work``; name -> result file."""
    from rfpt_jax.config.schema import load_config
    from rfpt_jax.sweep.runner import sweep_to_file

    out = {}
    for name, config, overrides in OPEN_LOOP + CLOSED_LOOP:
        out[name] = work / f"{name}.h5"
        sweep_to_file(load_config(REPO / config, overrides), out[name], force=True)
    return out


def draw(files: dict[str, Path], img: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from rfpt_jax import plot

    kinds = {
        "regime": lambda f, o: plot.regime_map(f, o.get("x"), o.get("y"), o.get("select")),
        "lyapunov": lambda f, o: plot.lyapunov_map(f, o.get("x"), o.get("y"), o.get("select")),
        "bifurcation": lambda f, o: plot.bifurcation_diagram(f, o.get("x"), o.get("select")),
        "attractor": lambda f, o: plot.attractor(f, o.get("point")),
        "trace": lambda f, o: plot.trace(f),
    }
    img.mkdir(parents=True, exist_ok=True)
    for image, _, source, kind, options, _ in FIGURES:
        fig = kinds[kind](files[source], options)
        fig.savefig(img / f"{image}.png", dpi=90)


def command(kind: str, source: str, options: dict) -> str:
    """The ``rfpt-plot`` call that draws the same figure."""
    parts = ["rfpt-plot", kind, f"sweeps/{source}.h5"]
    for key in ("x", "y"):
        if key in options:
            parts += [f"--{key}", options[key]]
    for key, flag in (("select", "--select"), ("point", "--point")):
        if options.get(key):
            parts += [flag, ",".join(f"{k}={v:g}" for k, v in options[key].items())]
    return " ".join(parts)


def page() -> str:
    lines = [
        "# Gallery",
        "",
        "Every kind of figure `rfpt-plot` draws, for the open-loop maps and two closed-loop plants. The",
        "images are regenerated by `scripts/make_gallery.py` on every docs build, from small sweeps of the",
        "shipped configs (the overrides are listed in the script), so they show what the current code draws.",
        "",
    ]
    for image, title, source, kind, options, text in FIGURES:
        lines += [f"## {title}", "", text, "", f"![{title}](img/gallery/{image}.png)", ""]
        lines += ["```bash", command(kind, source, options), "```", ""]
    lines += ["## The sweeps behind the figures", "", "```bash"]
    for name, config, overrides in OPEN_LOOP + CLOSED_LOOP:
        sets = " ".join(f"--set '{o}'" for o in overrides)
        lines.append(f"rfpt-sweep {config} {sets} -o sweeps/{name}.h5")
    lines += ["```", ""]
    return "\n".join(lines)


def main(out: Path = REPO / "docs") -> float:
    """Sweep, draw and write the page under ``out``; returns the seconds it took."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        files = sweep_all(Path(tmp))
        draw(files, out / "img" / "gallery")
    (out / "gallery.md").write_text(page())
    return time.perf_counter() - t0


def on_pre_build(config, **kwargs):
    """MkDocs hook: regenerate the gallery before the build (``RFPT_GALLERY=skip``: keep it)."""
    if os.environ.get("RFPT_GALLERY") == "skip" and (Path(config["docs_dir"]) / "gallery.md").exists():
        return
    main(Path(config["docs_dir"]))


if __name__ == "__main__":
    seconds = main(Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "docs")
    print(f"gallery written in {seconds:.0f} s")
