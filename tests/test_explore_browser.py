"""The explorer in a real browser: headless Chromium (Debian ``chromium`` + ``chromium-driver``,
installed by ``.ci/run``) drives ``rfpt-explore`` servers on 127.0.0.1 (small grids, few steps,
bounded waits)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import rfpt_jax as rj
from rfpt_jax.explore.browser import CHROMEDRIVER, CHROMIUM, Page, Server

AFFINE = {
    "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0},
    "controller": {"variant": "siso", "sigmoid": "rational", "K_c": -6.0, "B_c": 1.0, "A_c": 0.2, "Lam": 0.9},
    "run": {"steps": 300, "tail": 100},
    "grid": {"A_c": {"logspace": [-2, 0.5, 12]}, "K_c": {"linspace": [-14, -2, 7]}},
}
VANDERPOL = {  # a closed loop: the Van der Pol oscillator of thesis 4.3, 0.4 s
    "plant": {
        "name": "vanderpol",
        "m": 5.0,
        "k": 1.0,
        "b": 2.0,
        "w": 5.0,
        "d": 2.0,
        "m_hat": 1.0,
        "k_hat": 10.0,
        "b_hat": 20.0,
    },
    "controller": {
        "variant": "bounded",
        "sigmoid": "rational",
        "K_c": -2000.0,
        "B_c": 1.0,
        "A_c": 5.0e-3,
        "K_s": 100.0,
        "Lam": 6.0,
    },
    "simulation": {"dt": 0.001, "duration": 0.4, "adapt_on": 0.01, "transient": 0.2},
    "kinematics": {"form": "pd", "nominal": [{"sines": [{"amplitude": 1.5, "omega": 1.0}]}]},
    "tuning": {
        "rule": "emerging",
        "dA_c": 1.0e-6,
        "B_thr": 1.0e-2,
        "beta_B": 0.5,
        "A_c_max_ratio": 1.0,
        "A_c_min_ratio": 0.1,
    },
    "grid": {"A_c": {"logspace": [-4, -2, 3]}, "K_s": [100.0, 1.0e9]},
}
WAIT = 60  # seconds, for any one thing the page has to do


def setup_module():
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not Path(p).exists()]
    assert not missing, f"{missing} missing: apt-get install chromium chromium-driver (.ci/run does)"


def _fetch(url: str) -> int:
    """HTTP status of a GET (bounded)."""
    import urllib.error
    import urllib.request

    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status
    except urllib.error.HTTPError as e:
        return e.code


def _detail(page, point=None):
    def ready():
        j = page.json("rfpt-point")
        return j if j and j.get("detail") and (point is None or j["point"] == point) else None

    return page.wait_for(ready, WAIT, "the point detail")


def test_live_session_click_zoom_and_save(tmp_path):
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(AFFINE))
    args = ("--save-dir", str(tmp_path / "views"), "--resolution", "9")
    with Server(tmp_path / "tiny.yaml", *args, cwd=tmp_path, wait=False) as server:
        reference = tmp_path / "reference.h5"  # computed while the server starts
        rj.sweep_to_file(rj.load_config(tmp_path / "tiny.yaml"), reference)
        res = rj.load_result(reference)
        server.wait(WAIT)
        with Page(server.url, timeout=WAIT) as page:
            # the page loads with the config's grid
            assert page.json("rfpt-view") == {
                "A_c": {"min": 0.01, "max": pytest.approx(10**0.5), "n": 12},
                "K_c": {"min": -14.0, "max": -2.0, "n": 7},
            }
            # clicking a grid point shows that point's values (as rfpt-sweep computes them)
            i, j = 7, 4
            page.click_map(float(res.axes["A_c"][i]), float(res.axes["K_c"][j]))
            shown = _detail(page, {"A_c": float(res.axes["A_c"][i]), "K_c": float(res.axes["K_c"][j])})
            assert shown["index"] == [i, j]
            for k in ("regime", "lyapunov", "period", "r_final", "zero_one", "converge_error"):
                assert shown["values"][k] == pytest.approx(float(res.data[k][i, j]), nan_ok=True, rel=0, abs=0), k
            assert shown["detail"]["steps"] == AFFINE["run"]["steps"]

            # a box zoom re-sweeps the window at the chosen resolution
            page.zoom_map(0.05, -11.0, 1.0, -4.0)

            def zoomed():
                v = page.json("rfpt-view")
                return v if v["A_c"]["n"] == 9 else None

            view = page.wait_for(zoomed, WAIT, "the zoomed grid")
            assert view["A_c"]["min"] == pytest.approx(0.05, rel=0.05) and view["A_c"]["max"] == pytest.approx(
                1.0, rel=0.05
            )
            assert view["K_c"]["min"] == pytest.approx(-11.0, abs=0.2) and view["K_c"]["max"] == pytest.approx(
                -4.0, abs=0.2
            )
            assert view["K_c"]["n"] == 9

            # "save this view": a config that rfpt-sweep reproduces bit for bit
            page.type_into("view-N", "zoomed")
            page.press("Save this view")
            saved = page.wait_for(lambda: page.json("rfpt-saved"), WAIT, "the saved view")
            assert "error" not in saved, saved
            config, h5 = tmp_path / saved["config"], tmp_path / saved["result"]
            assert config == tmp_path / "views" / "zoomed.yaml" and h5.exists()
            again = tmp_path / "again.h5"
            cmd = [sys.executable, "-m", "rfpt_jax.cli.sweep", str(config), "--out", str(again), "-q"]
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            assert run.returncode == 0, run.stderr
            a, b = rj.load_result(h5), rj.load_result(again)
            assert {k: (float(v[0]), float(v[-1]), len(v)) for k, v in b.axes.items()} == {
                k: (v["min"], v["max"], v["n"]) for k, v in view.items()
            }
            for k in a.data:
                assert np.array_equal(a.data[k], b.data[k], equal_nan=True), k
            # and the zoomed page shows those values
            i, j = 2, 6
            page.click_map(float(b.axes["A_c"][i]), float(b.axes["K_c"][j]))
            shown = _detail(page, {"A_c": float(b.axes["A_c"][i]), "K_c": float(b.axes["K_c"][j])})
            for k in ("regime", "lyapunov", "period", "r_final"):
                assert shown["values"][k] == pytest.approx(float(b.data[k][i, j]), nan_ok=True, rel=0, abs=0), k


def test_file_session_click_shows_the_file_values(tmp_path):
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(AFFINE))
    reference = tmp_path / "reference.h5"
    rj.sweep_to_file(rj.load_config(tmp_path / "tiny.yaml"), reference)
    res = rj.load_result(reference)
    with Server(reference, cwd=tmp_path) as server, Page(server.url, timeout=WAIT) as page:
        i, j = 3, 1
        page.click_map(float(res.axes["A_c"][i]), float(res.axes["K_c"][j]))
        point = {"A_c": float(res.axes["A_c"][i]), "K_c": float(res.axes["K_c"][j])}
        shown = page.wait_for(
            lambda: (lambda p: p if p and p["point"] == point else None)(page.json("rfpt-point")), WAIT, "the point"
        )
        for k in ("regime", "lyapunov", "period", "r_final"):
            assert shown["values"][k] == pytest.approx(float(res.data[k][i, j]), nan_ok=True, rel=0, abs=0), k
        # the server hands out no files of its own choosing: not the target, not any other path
        for path in ("etc/passwd", "static/../../../../etc/passwd", "%2e%2e/%2e%2e/etc/passwd", "reference.h5"):
            assert _fetch(server.url + path) in (403, 404), path


def test_closed_loop_detail_shows_both_runs(tmp_path):
    (tmp_path / "vdp.yaml").write_text(yaml.safe_dump(VANDERPOL))
    with Server(tmp_path / "vdp.yaml", cwd=tmp_path) as server, Page(server.url, timeout=WAIT) as page:
        view = page.json("rfpt-view")
        A = np.geomspace(view["A_c"]["min"], view["A_c"]["max"], view["A_c"]["n"])
        page.click_map(float(A[1]), 1e9)
        shown = _detail(page)
        assert shown["point"] == {"A_c": pytest.approx(A[1]), "K_s": 1e9}
        info = shown["detail"]
        assert info["runs"] == ["adaptive", "non-adaptive"]
        # each run is the one the map summarises: its tracking RMS over t >= transient
        np.testing.assert_allclose(info["adaptive tracking_rms"], shown["values"]["tracking_rms"], rtol=1e-9)
        np.testing.assert_allclose(
            info["non-adaptive tracking_rms"], shown["values"]["tracking_rms_baseline"], rtol=1e-9
        )
        assert info["adaptive tracking_rms"] != info["non-adaptive tracking_rms"]
        json.dumps(info)
