"""The docs gallery: every plot kind for the open-loop maps and two closed-loop plants, page in sync."""

import importlib.util

from tests.cl_helpers import REPO


def gallery():
    spec = importlib.util.spec_from_file_location("make_gallery", REPO / "scripts/make_gallery.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_kind_for_open_loop_and_two_closed_loop_plants():
    g = gallery()
    open_loop = {name for name, *_ in g.OPEN_LOOP}
    closed = {name for name, *_ in g.CLOSED_LOOP}
    kinds_open = {kind for _, _, src, kind, _, _ in g.FIGURES if src in open_loop}
    assert kinds_open == {"regime", "lyapunov", "bifurcation", "attractor"}
    assert len(closed) >= 2
    for plant in closed:
        assert {kind for _, _, src, kind, _, _ in g.FIGURES if src == plant} >= {"regime", "lyapunov", "trace"}, plant


def test_page_is_in_sync_and_every_image_exists():
    g = gallery()
    page = (REPO / "docs/gallery.md").read_text()
    assert page == g.page()  # regenerate with: python scripts/make_gallery.py
    for image, *_ in g.FIGURES:
        assert f"(img/gallery/{image}.png)" in page
        assert (REPO / "docs/img/gallery" / f"{image}.png").stat().st_size > 2000
