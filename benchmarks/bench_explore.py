"""Explorer latencies (a benchmark, not a test): click to detail, re-sweep of a zoomed window,
first page from a cold start.

    python benchmarks/bench_explore.py            # all, with the browser where Chromium is installed
    python benchmarks/bench_explore.py --no-browser

* click to detail (``configs/affine.yaml``, ``configs/tora.yaml``): after one warm-up click, the
  median over clicks on other grid points of what a click runs on the server: the live detail
  (:meth:`rfpt_jax.explore.session.Session.detail`) and its figures. With the browser also the
  end-to-end time from the click in headless Chromium (the pointer already over the point) to the
  detail shown in the page (``configs/affine.yaml``; polled every 20 ms).
* re-sweep: a 200 x 200 window of ``configs/affine.yaml`` with ``run.steps: 2000`` (tail 1000),
  after a warm-up window of the same size (one compilation), median of 3 windows.
* first page: ``rfpt-explore configs/affine.yaml`` started in a new process (no persistent
  compilation cache, ``RFPT_JAX_CACHE=off``) until the map is shown in headless Chromium.

Targets (2 cores): click to detail <= 0.3 s (affine), <= 1 s (tora); re-sweep <= 3 s; first page
<= 10 s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("RFPT_JAX_CACHE", "off")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import yaml  # noqa: E402


def _session(config: Path, save_dir: Path, home: bool = True, **overrides):
    from rfpt_jax.explore import adapter
    from rfpt_jax.explore.session import Session, View

    raw = yaml.safe_load(config.read_text())
    for section, values in overrides.items():
        raw.setdefault(section, {}).update(values)
    path = save_dir / config.name
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    if home:
        return Session.open(path, save_dir=save_dir)
    target = adapter.load_target(path)  # no first sweep: the grid only
    resolved = target.resolved
    axes = adapter.axes_of(resolved)
    view = View(axes, {k: resolved.log_axes.get(k, False) for k in axes}, {})
    return Session(target=target, save_dir=save_dir, view=view, home=view)


def click_to_detail(config: Path, save_dir: Path, clicks: int = 5) -> float:
    from rfpt_jax.explore.app import ClosedLoopFigures, OpenLoopFigures

    s = _session(config, save_dir, home=False)
    shape = s.view.shape
    rng = np.random.default_rng(0)
    points = [tuple(int(rng.integers(n)) for n in shape) for _ in range(clicks + 1)]
    times, figures = [], None
    for k, index in enumerate(points):
        t0 = time.perf_counter()
        kind, result = s.detail(index)
        if kind == "open":
            figures = figures or OpenLoopFigures(result["r"].shape[1])
            figures.update(result)
        else:
            figures = figures or ClosedLoopFigures(result)
            figures.update(result, s.problem().transient)
        if k:  # the first click compiles
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def resweep(config: Path, save_dir: Path, resolution: int = 200) -> tuple[float, float]:
    """Median wall time and median process CPU time of a window's sweep."""
    s = _session(config, save_dir, home=False, run={"steps": 2000, "tail": 1000})
    windows = [((0.05 + 0.01 * k, 1.5), (-18.0 + k, -3.0)) for k in range(4)]
    times, cpu = [], []
    for k, (xr, yr) in enumerate(windows):
        grid = s.window_grid("A_c", "K_c", xr, yr, {}, resolution)
        t0, c0 = time.perf_counter(), time.process_time()
        view = s.sweep_window(grid, generation=s.new_generation())
        assert not view.error, view.error
        if k:
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
    return statistics.median(times), statistics.median(cpu)


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (Linux)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def first_page(config: Path, save_dir: Path) -> tuple[float, float, float]:
    """Seconds from starting ``rfpt-explore`` to the map in the browser (and the server's CPU
    seconds until then); median seconds from a click to its detail in the page."""
    from rfpt_jax.explore.browser import Page, Server

    env = dict(os.environ, RFPT_JAX_CACHE="off", PYTHONPATH=str(ROOT))
    os.environ.update(env)
    t0 = time.perf_counter()
    with Server(config.resolve(), "--save-dir", str(save_dir), cwd=save_dir, timeout=300) as server:
        with Page(server.url, timeout=300) as page:
            loaded = time.perf_counter() - t0
            server_cpu = _cpu_seconds(server.proc.pid)
            view = page.json("rfpt-view")
            A = np.geomspace(view["A_c"]["min"], view["A_c"]["max"], view["A_c"]["n"])
            K = np.linspace(view["K_c"]["min"], view["K_c"]["max"], view["K_c"]["n"])
            times = []
            for k, (a, c) in enumerate([(A[10], K[3]), (A[150], K[9]), (A[200], K[12]), (A[250], K[15])]):
                point = {"A_c": float(a), "K_c": float(c)}
                page.hover_map(float(a), float(c))  # the pointer's way to the point is not part of the click
                t1 = time.perf_counter()
                page.click_here()
                deadline = time.monotonic() + 120
                while time.monotonic() < deadline:
                    shown = page.json("rfpt-point")
                    if shown and shown.get("detail") and shown["point"] == point:
                        break
                    time.sleep(0.02)
                if k:
                    times.append(time.perf_counter() - t1)
    return loaded, server_cpu, statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--no-browser", action="store_true", help="skip the browser measurements")
    args = parser.parse_args()
    from rfpt_jax.explore.adapter import configure_devices

    configure_devices()
    import jax

    print(f"{len(jax.devices())} CPU device(s), {os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        affine, tora = ROOT / "configs" / "affine.yaml", ROOT / "configs" / "tora.yaml"
        print(f"click to detail, affine (server side): {click_to_detail(affine, tmp):.3f} s (target 0.3 s)", flush=True)
        print(f"click to detail, tora (server side): {click_to_detail(tora, tmp):.3f} s (target 1 s)", flush=True)
        wall, cpu = resweep(affine, tmp)
        print(f"re-sweep 200 x 200 x 2000 steps, affine: {wall:.2f} s, {cpu:.2f} CPU s (target 3 s)", flush=True)
        if not args.no_browser and Path("/usr/bin/chromium").exists():
            loaded, server_cpu, click = first_page(affine, tmp)
            print(f"first page from cold, affine: {loaded:.1f} s, server {server_cpu:.1f} CPU s (target 10 s)")
            print(f"click to detail in the browser, affine: {click:.3f} s (target 0.3 s)")


if __name__ == "__main__":
    main()
