"""Every image the docs use, drawn from the shipped configs: one registry, :data:`FIGURES`.

An entry names its image (a path under ``docs/``), the :class:`Sweep` it is drawn from (a shipped
config and the ``--set`` overrides that reduce its grid where the full sweep is slow; the caption
says so) and the function that draws it from the result file. ``docs/gallery.md`` is written from
the gallery's entries. Images a browser makes are declared by the script that makes them on
demand (:data:`ON_DEMAND_SCRIPTS`, each with a literal ``IMAGES`` tuple); ``tests/test_docs_figures.py``
checks that every image a page or the README references is declared here.

Caching: a sweep's result file is kept under its key (SHA-256 of the package source outside
``rfpt_jax/plot/``, the JAX/NumPy versions, the config text and the overrides), a drawn image
under its key (the sweep's key, the whole package and every script in ``scripts/``, the
Matplotlib version, the image's name and dpi), in ``.cache/docs-figures/``
(``$RFPT_FIGURE_CACHE``). A rebuild with nothing changed sweeps and draws nothing; a change to
the plotting code redraws without sweeping. A fresh clone has no cache and sweeps everything.

    python scripts/make_docs_figures.py            # draw what changed, copy every image into docs/
    python scripts/make_docs_figures.py --force    # ignore the cache
    python scripts/make_docs_figures.py --list     # the declared images

As a MkDocs hook (``hooks:`` in ``mkdocs.yml``) it runs before every build and warns (an error
under ``--strict``) about a page that references an image nothing makes; ``RFPT_FIGURES=skip``
keeps the images as they are (e.g. for ``mkdocs serve``).
"""

from __future__ import annotations

import argparse
import ast
import functools
import hashlib
import importlib.util
import logging
import os
import re
import shutil
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, Callable, Mapping, Optional

import yaml

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
README = REPO / "README.md"
NOTEBOOKS = REPO / "notebooks"  #: rendered as pages under docs/notebooks/ (docs/hooks.py)
CACHE_ENV = "RFPT_FIGURE_CACHE"  #: cache directory (default: .cache/docs-figures in the repository)
SKIP_ENV = "RFPT_FIGURES"  #: "skip": the hook leaves the images alone
#: scripts that make images on demand (a browser): each has a module-level literal ``IMAGES``
ON_DEMAND_SCRIPTS = ("scripts/explorer_screenshots.py",)

log = logging.getLogger("mkdocs.hooks.figures")


# ---------------------------------------------------------------------------------------------
# what a figure is drawn from


def flow(value: Any) -> str:
    """``value`` as one line of YAML (``1.0e-07``, ``{A_c: 0.2}``): what ``--set`` reads back."""
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()


def assignments(values: Mapping[str, float]) -> str:
    """``A_c = 1e-07, Lam = 10``."""
    return ", ".join(f"{k} = {v:g}" for k, v in values.items())


@dataclass(frozen=True)
class Sweep:
    """A shipped config swept with ``--set`` overrides into ``sweeps/<name>.h5``."""

    name: str
    config: str  #: relative to the repository
    overrides: tuple[str, ...] = ()

    def source(self) -> str:
        """The config and grid, for a caption."""
        if not self.overrides:
            return f"`{self.config}`, its shipped grid"
        return f"`{self.config}` with " + ", ".join(f"`{o}`" for o in self.overrides)

    def command(self) -> str:
        """The ``rfpt-sweep`` call that writes the same file."""
        sets = "".join(f" --set '{o}'" for o in self.overrides)
        return f"rfpt-sweep {self.config}{sets} -o sweeps/{self.name}.h5"


@functools.cache
def _plan(config: str):
    from rfpt_jax.config.schema import load_config

    return load_config(REPO / config)


def trace_point(config: str, index: int = 0) -> dict[str, float]:
    """Every axis value of the grid point where ``config``'s sweep computes trace ``index`` (its
    nearest grid values, as the sweep picks them)."""
    from rfpt_jax.sweep.traces import trace_points

    plan = _plan(config)
    return trace_points(plan.traces[index : index + 1], plan.grid.axes)[0][1]


def trace_sweep(config: str, index: int = 0) -> Sweep:
    """The config's grid reduced to the point of its trace ``index``: the same trace as the full
    sweep writes (a trace depends on its point only), without the rest of the grid."""
    point = trace_point(config, index)
    overrides = (*(f"grid.{k}=[{flow(v)}]" for k, v in point.items()), f"traces=[{flow(point)}]")
    return Sweep(f"{Path(config).stem}_trace{index}", config, overrides)


@dataclass(frozen=True)
class Plot:
    """An ``rfpt-plot KIND`` figure of a result file, with its options."""

    kind: str  #: regime, lyapunov, bifurcation, attractor or trace
    x: Optional[str] = None
    y: Optional[str] = None
    select: Optional[dict[str, float]] = None
    point: Optional[dict[str, float]] = None
    name: Optional[str] = None  #: trace group

    def __call__(self, path: Path):
        from rfpt_jax import plot

        kinds = {
            "regime": lambda: plot.regime_map(path, self.x, self.y, self.select),
            "lyapunov": lambda: plot.lyapunov_map(path, self.x, self.y, self.select),
            "bifurcation": lambda: plot.bifurcation_diagram(path, self.x, self.select),
            "attractor": lambda: plot.attractor(path, self.point),
            "trace": lambda: plot.trace(path, self.point, self.name),
        }
        return kinds[self.kind]()

    def command(self, file: str) -> str:
        """The ``rfpt-plot`` call that draws the same figure."""
        parts = ["rfpt-plot", self.kind, file]
        parts += [f"--{k} {v}" for k, v in (("x", self.x), ("y", self.y), ("name", self.name)) if v]
        for flag, values in (("--select", self.select), ("--point", self.point)):
            if values:
                parts.append(f"{flag} " + ",".join(f"{k}={v:g}" for k, v in values.items()))
        return " ".join(parts)


@dataclass(frozen=True)
class Figure:
    """An image under ``docs/``: ``draw(result file of sweep)`` saved at ``dpi``."""

    image: str
    sweep: Sweep
    draw: Callable[[Path], Any]
    caption: str
    title: str = ""  #: heading on the gallery page
    dpi: int = 80


def script_function(script: str, name: str) -> Callable[[Path], Any]:
    """The drawing function ``name`` of another script (``scripts/X.py``), loaded when it draws."""

    def draw(path: Path):
        spec = importlib.util.spec_from_file_location(Path(script).stem, REPO / script)
        module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
        sys.modules[spec.name] = module  # type: ignore[union-attr]
        spec.loader.exec_module(module)  # type: ignore[union-attr]
        return getattr(module, name)(path)

    return draw


def regimes(image: str, sweep: Sweep, x: str, y: str, select: Optional[dict[str, float]] = None) -> Figure:
    """The regime map of ``sweep`` over ``x`` and ``y`` (the other axes at ``select``)."""
    at = f" at {assignments(select)}" if select else ""
    return Figure(image, sweep, Plot("regime", x, y, select), f"Regimes over ({x}, {y}){at}: {sweep.source()}")


def trace(image: str, config: str, index: int = 0, sweep: Optional[Sweep] = None) -> Figure:
    """Trace ``index`` of ``config``, from ``sweep`` (one that writes it) or from its point alone."""
    caption = f"Trace {index} of `{config}` at the grid point {assignments(trace_point(config, index))}"
    if sweep is None:  # its only trace
        return Figure(image, trace_sweep(config, index), Plot("trace", name="0"), caption)
    return Figure(image, sweep, Plot("trace", name=str(index)), caption)


# ---------------------------------------------------------------------------------------------
# the README's pictures (full size), with the analytic boundaries of thesis 4.1


def readme_regimes(path: Path):
    import numpy as np

    from rfpt_jax import plot

    fig = plot.regime_map(path, "A_c", "K_c")
    K = np.linspace(-20, -5, 200)
    for slope, style in ((0.0, "w--"), (-1.0, "k--")):
        fig.axes[0].plot((1 - slope) / (1.9 * np.abs(4 + K)), K, style, lw=1.2, label=f"G'(r*) = {slope:g}")
    fig.axes[0].legend(loc="lower left", fontsize=8)
    fig.axes[0].set_title(
        "thesis 4.1: regimes of (2.1) on f(r) = r + 1, r0 = -10, analytic boundaries dashed", fontsize=9
    )
    return fig


def readme_bifurcation(path: Path):
    from rfpt_jax import plot

    fig = plot.bifurcation_diagram(path, "A_c")
    fig.axes[0].set_title("thesis 4.1: orbit diagram over A_c (K_c = -6), largest Lyapunov exponent below", fontsize=9)
    return fig


def readme_basins(path: Path):
    from rfpt_jax import plot

    fig = plot.regime_map(path, "r0", "A_c")
    fig.axes[0].axvline(6.0, color="w", lw=1)
    fig.axes[0].set_title(
        "basins (truncated sigmoid, eps = 1): r0 > -K_c = 6 diverges; saturated starts lock on 6", fontsize=9
    )
    return fig


# ---------------------------------------------------------------------------------------------
# the registry: add a figure here (and reference its image from a page)

GALLERY_SWEEPS = {
    "affine_map": Sweep(
        "affine_map",
        "configs/affine.yaml",
        ("grid.A_c={logspace: [-2, 1, 61]}", "grid.K_c={linspace: [-20, -2, 10]}", "run.steps=800", "run.tail=200"),
    ),
    "affine_bifurcation": Sweep(
        "affine_bifurcation",
        "configs/affine.yaml",
        (
            "grid.A_c={logspace: [-1, 0.6, 240]}",
            "grid.K_c=[-6.0]",
            "run.steps=1200",
            "run.tail=200",
            "run.store_tail=true",
        ),
    ),
    "affine_vector": Sweep(
        "affine_vector",
        "configs/affine.yaml",
        (
            "plant.M=[[1.0, 0.3], [-0.2, 1.0]]",
            "plant.r0=[-10.0, -8.0]",
            "grid.A_c=[0.2, 2.0]",
            "grid.K_c=[-6.0]",
            "run.steps=800",
            "run.tail=400",
            "run.store_tail=true",
        ),
    ),
    "tora": Sweep(
        "tora",
        "configs/tora.yaml",
        (
            "grid.A_c={logspace: [-7, -3, 9]}",
            "grid.Lam=[5.0, 10.0, 20.0]",
            "grid.K_c=[-1.0e4]",
            "grid.B_c=[1.0]",
            "simulation.duration=4.0",
            "simulation.transient=1.0",
            "traces=[{A_c: 1.0e-7, v_plus: 1.0e-4, Lam: 10.0}]",
        ),
    ),
    "vanderpol": Sweep(
        "vanderpol",
        "configs/vanderpol.yaml",
        (
            "grid.A_c={logspace: [-4, -2, 9]}",
            "grid.dA_c=[0.0]",
            "simulation.duration=6.0",
            "simulation.transient=1.0",
            "traces=[{K_s: 100.0, dA_c: 0.0, A_c: 5.0e-3}]",
        ),
    ),
}


def _gallery(image: str, title: str, sweep: str, plot: Plot, text: str) -> Figure:
    return Figure(f"img/gallery/{image}.png", GALLERY_SWEEPS[sweep], plot, text, title, dpi=90)


GALLERY = (
    _gallery(
        "affine_regimes",
        "Regime map",
        "affine_map",
        Plot("regime", "A_c", "K_c"),
        "Thesis 4.1, (2.1): the six regimes over A_c and K_c.",
    ),
    _gallery(
        "affine_lyapunov",
        "Lyapunov map",
        "affine_map",
        Plot("lyapunov", "A_c", "K_c"),
        "Largest exponent per step; the colour range comes from percentiles of the bounded points, centred on 0.",
    ),
    _gallery(
        "affine_bifurcation",
        "Bifurcation diagram",
        "affine_bifurcation",
        Plot("bifurcation", "A_c"),
        "Tail iterates against A_c at K_c = -6, coloured by regime, exponent underneath (thesis 4.1).",
    ),
    _gallery(
        "affine_attractor",
        "Attractor",
        "affine_vector",
        Plot("attractor", point={"A_c": 2.0}),
        "Tail of a vector affine plant (thesis 3.3) at A_c = 2.",
    ),
    _gallery(
        "tora_regimes",
        "TORA regime map",
        "tora",
        Plot("regime", "A_c", "v_plus", {"Lam": 10.0}),
        "Thesis 4.1.1: fixed A_c (v_plus = 0) against the precursor rule (4.5); few-valued axes are drawn as categories.",
    ),
    _gallery(
        "tora_lyapunov",
        "TORA Lyapunov map",
        "tora",
        Plot("lyapunov", "A_c", "Lam", {"v_plus": 0.0}),
        "Largest exponent per second over A_c and the kinematic block's Lambda.",
    ),
    _gallery(
        "tora_trace",
        "TORA trace",
        "tora",
        Plot("trace"),
        "The default six panels of thesis Figs 4.5-4.9: trajectories, |tracking error| (log), responses, forces, "
        "A_c and the forgetting integral.",
    ),
    _gallery(
        "vanderpol_regimes",
        "Van der Pol regime map",
        "vanderpol",
        Plot("regime", "A_c", "K_s"),
        "Thesis 4.3: the bounded map (3.5) with K_s = 100 against an effectively unbounded K_s = 1e9.",
    ),
    _gallery(
        "vanderpol_lyapunov",
        "Van der Pol Lyapunov map",
        "vanderpol",
        Plot("lyapunov", "A_c", "K_s"),
        "Largest exponent per second.",
    ),
    _gallery(
        "vanderpol_trace",
        "Van der Pol trace",
        "vanderpol",
        Plot("trace"),
        "Fixed A_c (no tuning): four panels, no A_c panel.",
    ),
)


def _readme(image: str, sweep: Sweep, draw: Callable[[Path], Any], what: str) -> Figure:
    return Figure(f"img/{image}.png", sweep, draw, f"{what}: {sweep.source()}", dpi=110)


README_FIGURES = (
    _readme(
        "affine_regimes",
        Sweep("affine_readme_map", "configs/affine.yaml", ("grid.K_c={linspace: [-20, -5, 61]}",)),
        readme_regimes,
        "Regimes over (A_c, K_c), the analytic boundaries G'(r*) = 0 and -1 dashed",
    ),
    _readme(
        "affine_bifurcation",
        Sweep(
            "affine_readme_bifurcation",
            "configs/affine.yaml",
            ("grid={A_c: {linspace: [0.05, 3.0, 1200]}}", "run.store_tail=true", "run.tail=300"),
        ),
        readme_bifurcation,
        "Orbit diagram along A_c at K_c = -6",
    ),
    _readme(
        "affine_basins", Sweep("affine_basins", "configs/affine_basins.yaml"), readme_basins, "Regimes over (r0, A_c)"
    ),
)

#: plant-page sweeps drawn more than once (a regime map and a trace of the same run)
PLANT_SWEEPS = {
    name: Sweep(name, f"configs/{name}.yaml")
    for name in ("aeroplane", "brusselator_cstr", "caster_cart", "luenberger", "springs2dof_bounded")
}
TORA_MAP = Sweep("tora_map", "configs/tora.yaml", ("grid.v_plus=[0.0]", "grid.Lam=[10.0]", "grid.B_c=[1.0]"))

PLANT_FIGURES = (
    regimes(
        "img/plants/affine_bounded_regimes.png",
        Sweep("affine_bounded", "configs/affine_bounded.yaml"),
        "A_c",
        "K_c",
        {"B_c": 1.0},
    ),
    regimes("img/plants/tora_regimes.png", TORA_MAP, "A_c", "K_c"),
    trace("img/plants/tora_trace.png", "configs/tora.yaml"),
    trace("img/plants/vanderpol_trace.png", "configs/vanderpol.yaml"),
    regimes("img/plants/springs2dof_regimes.png", PLANT_SWEEPS["springs2dof_bounded"], "A_c", "K_s"),
    trace("img/plants/springs2dof_trace.png", "configs/springs2dof.yaml"),
    trace("img/plants/cartbeam3dof_trace.png", "configs/cartbeam3dof.yaml"),
    trace("img/plants/brusselator_trace.png", "configs/brusselator.yaml"),
    regimes("img/plants/brusselator_cstr_regimes.png", PLANT_SWEEPS["brusselator_cstr"], "A_c", "rho_A"),
    trace(
        "img/plants/brusselator_cstr_trace.png", "configs/brusselator_cstr.yaml", sweep=PLANT_SWEEPS["brusselator_cstr"]
    ),
    regimes("img/plants/luenberger_regimes.png", PLANT_SWEEPS["luenberger"], "A_c", "c"),
    trace("img/plants/luenberger_trace.png", "configs/luenberger.yaml", sweep=PLANT_SWEEPS["luenberger"]),
    trace("img/plants/wing_trace.png", "configs/wing.yaml"),
    regimes("img/plants/aeroplane_regimes.png", PLANT_SWEEPS["aeroplane"], "A_c", "Lam"),
    trace("img/plants/aeroplane_trace.png", "configs/aeroplane.yaml", sweep=PLANT_SWEEPS["aeroplane"]),
    trace("img/plants/aeroplane_lat_trace.png", "configs/aeroplane_lat.yaml"),
    trace("img/plants/wmr_dc_trace.png", "configs/wmr_dc.yaml"),
    trace("img/plants/spring4_trace.png", "configs/spring4.yaml"),
    trace("img/plants/twomass_trace.png", "configs/twomass.yaml"),
    regimes("img/plants/caster_cart_regimes.png", PLANT_SWEEPS["caster_cart"], "A_c", "L"),
    trace("img/plants/caster_cart_trace.png", "configs/caster_cart.yaml", sweep=PLANT_SWEEPS["caster_cart"]),
)


def registry(*figures: Figure) -> dict[str, Figure]:
    """Image path -> figure; an image declared twice is an error."""
    out: dict[str, Figure] = {}
    for figure in figures:
        if figure.image in out:
            raise ValueError(f"{figure.image} is declared twice in scripts/make_docs_figures.py")
        out[figure.image] = figure
    return out


CURVES = Sweep("affine_curves", "configs/affine_curves.yaml")  # the grid computes in seconds; the curves dominate
BIFURCATION_FIGURES = (
    Figure(
        "img/bifurcations/affine_curves.png",
        CURVES,
        script_function("scripts/bifurcations_figure.py", "curves_map"),
        f"Regimes over (A_c, K_c), G'(r*) = 0, the flip curve, the cascade and the period-3 window: {CURVES.source()}",
        dpi=110,
    ),
    Figure(
        "img/bifurcations/affine_branches.png",
        CURVES,
        script_function("scripts/bifurcations_figure.py", "branches"),
        f"Orbit diagram at K_c = -6 under the continued branches: {CURVES.source()}",
        dpi=110,
    ),
)

#: every image the build makes, by its path under docs/
FIGURES = registry(*GALLERY, *README_FIGURES, *PLANT_FIGURES, *BIFURCATION_FIGURES)


def images_on_demand() -> dict[str, str]:
    """Images under docs/ made by :data:`ON_DEMAND_SCRIPTS` -> the script (read, not imported)."""
    out = {}
    for script in ON_DEMAND_SCRIPTS:
        tree = ast.parse((REPO / script).read_text())
        for node in tree.body:
            if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "IMAGES" for t in node.targets):
                out.update({image: script for image in ast.literal_eval(node.value)})
    return out


def declared_images() -> set[str]:
    """Every image path under docs/ that a script makes."""
    return set(FIGURES) | set(images_on_demand())


# ---------------------------------------------------------------------------------------------
# which images the pages reference

_FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
_IMAGE = re.compile(r"!\[[^\]]*\]\(\s*<?([^)\s>]+)>?[^)]*\)|<img\b[^>]*?\bsrc\s*=\s*[\"']([^\"']+)[\"']")


def image_links(text: str) -> list[str]:
    """Targets of Markdown images and ``<img src>`` in ``text`` (code blocks left out, URLs too)."""
    links = [a or b for a, b in _IMAGE.findall(_FENCE.sub("", text))]
    return [link.split("#")[0].split("?")[0] for link in links if not re.match(r"[a-z][a-z0-9+.-]*:", link)]


def referenced_images(docs: Path = DOCS, readme: Optional[Path] = README, notebooks: Optional[Path] = NOTEBOOKS):
    """Image path as seen from ``docs/`` -> the pages that reference it. Pages: every ``*.md``
    under ``docs``, the README (relative to its folder) and the notebooks (as ``docs/notebooks/``)."""
    pages = [(p, p.parent) for p in sorted(docs.rglob("*.md"))]
    pages += [(readme, readme.parent)] if readme else []
    pages += [(p, docs / "notebooks") for p in sorted(notebooks.glob("*.py"))] if notebooks else []
    out: dict[str, list[str]] = {}
    for page, base in pages:
        for link in image_links(page.read_text()):
            image = os.path.relpath(os.path.normpath(base / link), docs).replace(os.sep, "/")
            out.setdefault(image, []).append(str(page.relative_to(docs)) if page.is_relative_to(docs) else str(page))
    return out


def unmade_images(docs: Path = DOCS, readme: Optional[Path] = README, notebooks: Optional[Path] = NOTEBOOKS):
    """Referenced images that no script makes -> the pages referencing them."""
    made = declared_images()
    return {image: pages for image, pages in referenced_images(docs, readme, notebooks).items() if image not in made}


# ---------------------------------------------------------------------------------------------
# building, with a content-hash cache


def _digest(*parts: Any) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part if isinstance(part, bytes) else repr(part).encode())
        h.update(b"\0")
    return h.hexdigest()


def _versions(*packages: str) -> list[str]:
    out = []
    for name in packages:
        try:
            out.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(name)
    return out


def source_digest(include_plot: bool) -> str:
    """SHA-256 of the package's Python source (``rfpt_jax/plot/`` only with ``include_plot``)."""
    files = sorted((REPO / "rfpt_jax").rglob("*.py"))
    files = [f for f in files if include_plot or "plot" not in f.relative_to(REPO / "rfpt_jax").parts[:1]]
    return _digest(*[(str(f.relative_to(REPO)), f.read_bytes()) for f in files])


def sweep_key(sweep: Sweep, sources: str) -> str:
    return _digest(sources, _versions("jax", "jaxlib", "numpy"), (REPO / sweep.config).read_bytes(), sweep.overrides)


def figure_key(figure: Figure, sweep_digest: str, sources: str) -> str:
    scripts = [p.read_bytes() for p in sorted((REPO / "scripts").glob("*.py"))]  # drawing functions live there
    return _digest(sweep_digest, sources, *scripts, _versions("matplotlib"), figure.image, figure.dpi)


def cache_dir() -> Path:
    return Path(os.environ.get(CACHE_ENV) or REPO / ".cache" / "docs-figures")


def _install(src: Path, dst: Path) -> bool:
    """Copy ``src`` to ``dst`` unless the bytes are equal (so ``mkdocs serve`` sees no change)."""
    if dst.exists() and dst.read_bytes() == src.read_bytes():
        return False
    dst.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src, dst)
    return True


def _sweep(sweep: Sweep, out: Path) -> float:
    """Sweep into ``out``; returns the seconds it took."""
    from rfpt_jax.config.schema import load_config
    from rfpt_jax.sweep.runner import sweep_to_file

    t0 = time.perf_counter()
    tmp = out.with_suffix(".part.h5")
    sweep_to_file(load_config(REPO / sweep.config, list(sweep.overrides)), tmp, force=True)
    tmp.replace(out)
    return time.perf_counter() - t0


def _draw(figure: Figure, result: Path, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    tmp = out.with_suffix(".part.png")
    figure.draw(result).savefig(tmp, dpi=figure.dpi)
    tmp.replace(out)


def build(docs: Path = DOCS, force: bool = False, say: Callable[[str], None] = print) -> list[str]:
    """Sweep and draw what the cache lacks, copy every image into ``docs``, write the gallery
    page; returns the images drawn."""
    t0 = time.perf_counter()
    cache = cache_dir()
    (cache / "sweeps").mkdir(parents=True, exist_ok=True)
    engine, everything = source_digest(False), source_digest(True)
    sweeps = {f.sweep: cache / "sweeps" / f"{sweep_key(f.sweep, engine)}.h5" for f in FIGURES.values()}
    images = {i: cache / f"{figure_key(f, sweeps[f.sweep].stem, everything)}.png" for i, f in FIGURES.items()}
    drawn = [i for i, f in FIGURES.items() if force or not images[i].exists()]
    todo = list(dict.fromkeys(FIGURES[i].sweep for i in drawn if force or not sweeps[FIGURES[i].sweep].exists()))
    with ThreadPoolExecutor(min(os.cpu_count() or 1, 4)) as pool:  # one JAX device each: a core per sweep
        for sweep, seconds in zip(todo, pool.map(lambda s: _sweep(s, sweeps[s]), todo)):
            say(f"swept {sweep.name} ({sweep.config}) in {seconds:.1f} s")
    for image in drawn:
        _draw(FIGURES[image], sweeps[FIGURES[image].sweep], images[image])
    for image in FIGURES:
        _install(images[image], docs / image)
    keep = {*images.values(), *sweeps.values()}
    for stale in [*cache.glob("*.png"), *(cache / "sweeps").glob("*.h5")]:
        if stale not in keep:
            stale.unlink()
    page = docs / "gallery.md"
    if not page.exists() or page.read_text() != gallery_page():
        page.write_text(gallery_page())
    say(f"{len(drawn)} of {len(FIGURES)} figures drawn in {time.perf_counter() - t0:.0f} s")
    return drawn


def gallery_page() -> str:
    lines = [
        "# Gallery",
        "",
        "Every kind of figure `rfpt-plot` draws, for the open-loop maps and two closed-loop plants. The",
        "images are regenerated by `scripts/make_docs_figures.py` when the docs are built, from small sweeps",
        "of the shipped configs (listed at the end), so they show what the current code draws.",
        "",
    ]
    for figure in GALLERY:
        plot = figure.draw
        assert isinstance(plot, Plot)
        lines += [f"## {figure.title}", "", figure.caption, "", f"![{figure.title}]({figure.image})", ""]
        lines += ["```bash", plot.command(f"sweeps/{figure.sweep.name}.h5"), "```", ""]
    lines += ["## The sweeps behind the figures", "", "```bash"]
    lines += [sweep.command() for sweep in GALLERY_SWEEPS.values()]
    lines += ["```", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# MkDocs hook and command line


def _compilation_cache() -> None:
    """Keep compiled programs across builds (``rfpt-sweep``'s cache): a source change that leaves
    a sweep's programs alone re-sweeps without compiling them again."""
    from rfpt_jax.sweep.driver import enable_compilation_cache

    enable_compilation_cache()


def on_pre_build(config, **kwargs):
    """Bring every image up to date, then warn about pages referencing an image nothing makes."""
    docs = Path(config["docs_dir"])
    if os.environ.get(SKIP_ENV) != "skip" or not (docs / "gallery.md").exists():
        _compilation_cache()
        build(docs, say=log.info)
    readme = README if docs.resolve() == DOCS else None
    for image, pages in unmade_images(docs, readme).items():
        log.warning(f"{', '.join(pages)}: image {image} is not made by scripts/make_docs_figures.py")


def main(argv: Optional[list[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="ignore the cache: sweep and draw everything")
    parser.add_argument("--list", action="store_true", help="list the declared images and what makes them")
    args = parser.parse_args(argv)
    if args.list:
        made = {**{i: f"{f.sweep.config} ({f.sweep.name})" for i, f in FIGURES.items()}, **images_on_demand()}
        for image, source in sorted(made.items()):
            print(f"docs/{image}: {source}")
        return
    _compilation_cache()
    build(force=args.force)


if __name__ == "__main__":
    main()
