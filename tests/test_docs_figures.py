"""Every image of the docs is drawn by a script: the registry of scripts/make_docs_figures.py
against the pages that reference images, the plant pages' captions, the gallery page, the cache."""

import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def figures():
    spec = importlib.util.spec_from_file_location("make_docs_figures", REPO / "scripts/make_docs_figures.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_every_image_a_page_references_is_made_by_a_script(figures):
    unmade = figures.unmade_images()
    assert not unmade, f"images no script makes (add them to FIGURES in scripts/make_docs_figures.py): {unmade}"


def test_the_readme_picture_is_drawn_by_the_docs_build_and_committed(figures):
    links = figures.image_links((REPO / "README.md").read_text())
    assert links, "the README shows a picture"
    for link in links:
        assert link.startswith("docs/"), link
        assert link.removeprefix("docs/") in figures.FIGURES, f"{link} is not drawn by the docs build"
        assert (REPO / link).stat().st_size > 10_000  # committed, for GitHub's rendering


def test_a_page_referencing_an_image_no_script_makes_fails_the_check(figures, tmp_path):
    docs = tmp_path / "docs"
    (docs / "plants").mkdir(parents=True)
    (docs / "plants" / "fake.md").write_text(
        "# Fake\n\n"
        "![made](../img/plants/tora_trace.png)\n*made by the build*\n\n"
        "![by hand](../img/plants/hand_made.png)\n\n"
        '<p><img alt="old" src="../img/old.png" width="300"></p>\n\n'
        "![remote](https://example.org/picture.png)\n\n"
        "```markdown\n![in a code block](../img/example.png)\n```\n"
    )
    (docs / "index.md").write_text("![explorer](img/explorer-map.png)\n")
    readme = tmp_path / "README.md"
    readme.write_text("![picture](docs/img/not_drawn.png)\n")
    notebook = tmp_path / "notebooks" / "01_fake.py"
    notebook.parent.mkdir()
    notebook.write_text("# %% [markdown]\n# ![rendered under docs/notebooks/](../img/notebook.png)\n")
    unmade = figures.unmade_images(docs, readme, notebook.parent)
    assert unmade == {
        "img/notebook.png": [str(notebook)],
        "img/plants/hand_made.png": ["plants/fake.md"],
        "img/old.png": ["plants/fake.md"],
        "img/not_drawn.png": [str(readme)],
    }


def test_no_image_file_is_left_that_no_page_uses_and_every_made_image_is_committed(figures):
    files = {str(p.relative_to(REPO / "docs")) for p in (REPO / "docs/img").rglob("*") if p.is_file()}
    used = set(figures.referenced_images())
    assert files - used == set(), "image files no page references: remove them"
    assert figures.declared_images() - files == set(), "declared images missing: run scripts/make_docs_figures.py"
    assert set(figures.FIGURES) <= used, "figures no page shows: remove them from FIGURES"


def test_an_image_declared_twice_is_refused(figures):
    figure = figures.FIGURES["img/plants/tora_trace.png"]
    with pytest.raises(ValueError, match="tora_trace.png is declared twice"):
        figures.registry(figure, figure)


def test_a_drawing_function_of_another_script_is_loaded_when_it_draws(figures, tmp_path):
    script = tmp_path / "other_figures.py"
    script.write_text("def draw(path):\n    return ('drawn from', path)\n")
    draw = figures.script_function(str(script), "draw")
    script.write_text("def draw(path):\n    return ('drawn by the edited script from', path)\n")
    assert draw(Path("result.h5")) == ("drawn by the edited script from", Path("result.h5"))


def test_plant_page_captions_name_the_config_and_grid_of_their_figure(figures):
    for page in sorted((REPO / "docs/plants").glob("*.md")):
        lines = page.read_text().splitlines()
        for i, line in enumerate(lines):
            links = figures.image_links(line)
            if not links:
                continue
            figure = figures.FIGURES[links[0].removeprefix("../")]
            assert "`configs/" in figure.caption and ("grid" in figure.caption or " at " in figure.caption)
            assert lines[i + 1] == f"*{figure.caption}*", f"{page.name}: caption of {figure.image}"


def test_a_trace_figure_is_swept_at_the_point_the_full_config_traces(figures):
    """wmr_dc's trace asks for A_c = 5e-9, off its logspace grid: the full sweep traces the nearest
    grid value 10^-8.25, and so must the reduced sweep (a one-point grid there)."""
    from rfpt_jax.config.schema import load_config

    sweep = figures.trace_sweep("configs/wmr_dc.yaml")
    plan = load_config(REPO / sweep.config, list(sweep.overrides))
    assert {k: v.tolist() for k, v in plan.grid.axes.items()} == {"A_c": [10**-8.25], "Lam": [0.5]}
    assert [dict(t) for t in plan.traces] == [{"A_c": 10**-8.25, "Lam": 0.5}]


def test_the_gallery_shows_every_kind_for_open_loop_and_two_closed_loop_plants(figures):
    kinds: dict[str, set] = {}
    for figure in figures.GALLERY:
        plant = "open loop" if figure.sweep.config.startswith("configs/affine") else figure.sweep.config
        kinds.setdefault(plant, set()).add(figure.draw.kind)
    assert kinds.pop("open loop") == {"regime", "lyapunov", "bifurcation", "attractor"}
    assert len(kinds) >= 2 and all(k >= {"regime", "lyapunov", "trace"} for k in kinds.values()), kinds


def test_the_gallery_page_is_in_sync(figures):
    assert (REPO / "docs/gallery.md").read_text() == figures.gallery_page()  # python scripts/make_docs_figures.py


def test_a_figure_is_redrawn_when_its_config_changes_and_only_then(figures, tmp_path, monkeypatch):
    """Build twice from a tiny affine sweep: the second build draws nothing; a changed config
    sweeps and draws again, and the stale cached image is removed."""
    config = tmp_path / "tiny.yaml"
    config.write_text((REPO / "configs/affine.yaml").read_text())
    sweep = figures.Sweep(
        "tiny", str(config), ("grid.A_c=[0.2, 0.4]", "grid.K_c=[-6.0]", "run.steps=50", "run.tail=20")
    )
    figure = figures.Figure("img/tiny.png", sweep, figures.Plot("regime", "A_c", "K_c"), "tiny")
    monkeypatch.setattr(figures, "FIGURES", {figure.image: figure})
    monkeypatch.setattr(figures, "GALLERY", ())
    monkeypatch.setenv(figures.CACHE_ENV, str(tmp_path / "cache"))
    docs = tmp_path / "docs"
    docs.mkdir()
    assert figures.build(docs, say=lambda _: None) == ["img/tiny.png"]
    first = (docs / "img/tiny.png").read_bytes()
    assert figures.build(docs, say=lambda _: None) == []
    config.write_text(config.read_text().replace("a: 1.0,", "a: 3.0,"))
    assert figures.build(docs, say=lambda _: None) == ["img/tiny.png"]
    assert len(list((tmp_path / "cache").glob("*.png"))) == 1
    assert (docs / "img/tiny.png").read_bytes() != first
