"""Screenshots of the explorer for docs/explorer.md, made with the browser harness of its tests.

    python scripts/explorer_screenshots.py      # writes docs/img/explorer-*.png (IMAGES)

Run on demand, not by the docs build (it needs a browser and a few minutes); its images are the
ones ``scripts/make_docs_figures.py`` does not draw.

Needs Chromium and chromedriver (Debian ``chromium``, ``chromium-driver``) and the ``dev`` extra.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ["PYTHONPATH"] = str(ROOT)

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from rfpt_jax.explore.browser import Page, Server  # noqa: E402

OUT = ROOT / "docs" / "img"
#: the images this script makes, under docs/ (read, not imported, by scripts/make_docs_figures.py)
IMAGES = (
    "img/explorer-map.png",
    "img/explorer-zoom.png",
    "img/explorer-orbit-diagram.png",
    "img/explorer-closed-loop.png",
)


def shrink(path: Path, width: int = 1100) -> None:
    """Scale to ``width`` pixels and store with a 256-colour palette (small files)."""
    from PIL import Image

    img = Image.open(path).convert("RGB")
    img = img.resize((width, round(img.height * width / img.width)), Image.LANCZOS)
    img.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def detail(page, point):
    return page.wait_for(
        lambda: (lambda p: p if p and p.get("detail") and p["point"] == point else None)(page.json("rfpt-point")),
        120,
        "the detail",
    )


def affine(tmp: Path):
    with Server(ROOT / "configs" / "affine.yaml", "--save-dir", str(tmp / "views"), cwd=tmp, timeout=300) as server:
        with Page(server.url, width=1500, height=1050, timeout=300) as page:
            view = page.json("rfpt-view")
            A = np.geomspace(view["A_c"]["min"], view["A_c"]["max"], view["A_c"]["n"])
            K = np.linspace(view["K_c"]["min"], view["K_c"]["max"], view["K_c"]["n"])
            point = {"A_c": float(A[140]), "K_c": float(K[14])}
            page.click_map(*point.values())
            detail(page, point)
            page.move_away()
            time.sleep(1.5)
            page.screenshot(OUT / "explorer-map.png")
            page.zoom_map(0.2, -12.0, 1.5, -6.0)
            page.wait_for(lambda: page.json("rfpt-view")["A_c"]["n"] == 200, 300, "the zoomed window")
            page.move_away()
            time.sleep(2.0)
            page.screenshot(OUT / "explorer-zoom.png")
            page.click_text("Orbit diagram")
            page.press("Draw orbit diagram through the point")
            page.wait_for(lambda: page.json("rfpt-diagram"), 300, "the orbit diagram")
            time.sleep(2.0)
            page.screenshot(OUT / "explorer-orbit-diagram.png")


def closed_loop(tmp: Path):
    raw = yaml.safe_load((ROOT / "configs" / "tora.yaml").read_text())
    raw["grid"] = {"A_c": {"logspace": [-7, -3, 9]}, "v_plus": [0.0, 1.0e-4], "Lam": [10.0]}
    raw["simulation"]["duration"] = 6.0
    raw.pop("traces")
    config = tmp / "tora_small.yaml"
    config.write_text(yaml.safe_dump(raw, sort_keys=False))
    with Server(config, cwd=tmp, timeout=300) as server, Page(server.url, width=1500, height=1400, timeout=300) as page:
        view = page.json("rfpt-view")
        A = np.geomspace(view["A_c"]["min"], view["A_c"]["max"], view["A_c"]["n"])
        point = {"A_c": float(A[0]), "v_plus": 1.0e-4, "Lam": 10.0}
        page.click_map(point["A_c"], point["v_plus"])
        detail(page, point)
        page.move_away()
        time.sleep(2.0)
        page.screenshot(OUT / "explorer-closed-loop.png")


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        affine(Path(tmp))
        closed_loop(Path(tmp))
    for image in IMAGES:
        path = ROOT / "docs" / image
        shrink(path)
        print(f"{path.relative_to(ROOT)}: {path.stat().st_size // 1024} KiB")


if __name__ == "__main__":
    main()
