"""rfpt-plot and rfpt_jax.plot.figures: every plot kind on a small real sweep, and one-line errors."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

from rfpt_jax import plot
from rfpt_jax.config.schema import parse_config
from rfpt_jax.sweep.runner import sweep_to_file
from tests.helpers import THESIS_41, deep_update


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    """A small thesis-4.1 sweep with tails, plus a 2-D vector-r sweep and a synthetic trace file."""
    d = tmp_path_factory.mktemp("plots")
    raw = deep_update(
        THESIS_41,
        {
            "run": {"steps": 600, "tail": 100, "store_tail": True},
            "grid": {"A_c": {"logspace": [-2, 0.5, 24]}, "K_c": {"linspace": [-10, -4, 4]}, "Lam": [0.8, 0.9]},
        },
    )
    sweep_to_file(parse_config(raw), d / "s.h5")
    vec = deep_update(
        THESIS_41,
        {
            "plant": {"M": [[1.0, 0.3], [-0.2, 1.0]], "r0": [-10.0, -8.0]},
            "run": {"steps": 600, "tail": 200, "store_tail": True},
            "grid": {"A_c": [0.2, 2.0]},
        },
    )
    sweep_to_file(parse_config(vec), d / "v.h5")
    with h5py.File(d / "t.h5", "w") as f:  # the layout the closed-loop engine writes
        t = np.linspace(0, 10, 200)
        for name, A in (("slow", 0.1), ("fast", 2.0)):
            g = f.create_group(f"traces/{name}")
            g.attrs.update({"A_c": A, "K_c": -6.0})
            g["t"] = t
            g["nominal"], g["realized"], g["desired"] = np.sin(t), np.sin(t) + 0.01, np.sin(t) * 0.99
            g["force_exerted"] = np.c_[np.cos(t), -np.cos(t)]  # two components
            g["A_c"] = np.full_like(t, A)
            g["forgetting_integral"] = np.exp(-t)
    return d


def cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "rfpt_jax.cli.plot", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def is_png(path):
    return path.exists() and path.stat().st_size > 2000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args",
    [
        ["regime", "s.h5", "--x", "A_c", "--y", "K_c", "--select", "Lam=0.9"],
        ["lyapunov", "s.h5", "--select", "Lam=0.9"],
        ["bifurcation", "s.h5", "--x", "A_c", "--select", "K_c=-6,Lam=0.9"],
        ["attractor", "s.h5", "--point", "A_c=2,K_c=-6,Lam=0.9"],
        ["attractor", "v.h5", "--point", "A_c=2"],
        ["trace", "t.h5", "--point", "A_c=2"],
    ],
    ids=["regime", "lyapunov", "bifurcation", "attractor1d", "attractor2d", "trace"],
)
def test_every_kind_writes_a_png(result, args):
    out = result / f"{args[0]}_{args[1]}.png"
    p = cli(*args, "-o", out, cwd=result)
    assert p.returncode == 0, p.stderr
    assert is_png(out)
    assert "Traceback" not in p.stderr


def test_unselected_axis_takes_first_value_with_note(result):
    p = cli("regime", "s.h5", "-o", "r.png", cwd=result)
    assert p.returncode == 0
    assert "note: Lam not selected: using Lam = 0.8 (first of 2 values)" in p.stderr


BAD = [
    (["regime", "missing.h5"], "does not exist"),
    (["regime", "s.h5", "--x", "A_x"], "'A_x' is not in"),
    (["lyapunov", "s.h5", "--select", "Lamx=0.9"], "selected axis 'Lamx'"),
    (["attractor", "s.h5", "--point", "A_c2"], "expected AXIS=VALUE"),
    (["bifurcation", "v.h5", "--component", "5"], "component 5 out of range"),
    (["trace", "s.h5"], "no traces/ group"),
    (["trace", "t.h5", "--name", "nope"], "trace 'nope' is not in"),
]


@pytest.mark.parametrize("args,msg", BAD, ids=[b[1] for b in BAD])
def test_errors_are_one_line_exit_2(result, args, msg):
    p = cli(*args, "-o", "bad.png", cwd=result)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert lines[0].startswith("rfpt-plot: error: ") and msg in lines[0], lines[0]
    assert not (result / "bad.png").exists()


def test_bifurcation_needs_store_tail(tmp_path):
    raw = deep_update(THESIS_41, {"run": {"steps": 200, "tail": 50}, "grid": {"A_c": [0.2, 0.4]}})
    sweep_to_file(parse_config(raw), tmp_path / "n.h5")
    p = cli("bifurcation", "n.h5", cwd=tmp_path)
    assert p.returncode == 2 and "store_tail" in p.stderr


def test_library_functions_return_figures(result):
    """The same functions for notebooks; trace picks the group nearest to the point and skips
    missing datasets (no response panel in the synthetic trace)."""
    data = plot.load(result / "s.h5")
    assert set(data.axes) == {"A_c", "K_c", "Lam"}
    assert plot.is_log_spaced(data.axes["A_c"]) and not plot.is_log_spaced(data.axes["K_c"])
    fig = plot.trace(result / "t.h5", {"A_c": 0.12})
    assert "slow" in fig._suptitle.get_text()
    assert [a.get_ylabel() for a in fig.axes] == ["trajectory", "force", "adaptive A_c", "forgetting integral"]
    fig = plot.regime_map(data, "K_c", "A_c", {"Lam": 0.9})
    assert fig.axes[0].get_yscale() == "log" and fig.axes[0].get_xscale() == "linear"
    assert len(fig.legends[0].get_texts()) == 6


def test_trace_groups_the_closed_loop_datasets(tmp_path):
    """A real closed-loop trace (the names ClosedLoop.trace writes) is drawn in the thesis panels,
    with the derived tracking error y_nominal - y of both runs; ``panels`` picks and orders them."""
    from rfpt_jax.config.schema import load_config
    from rfpt_jax.io.traces import read_trace
    from rfpt_jax.sweep.driver import Grid
    from rfpt_jax.sweep.traces import compute_trace, write_traces
    from tests.cl_helpers import REPO

    res = load_config(
        REPO / "configs/luenberger.yaml",
        ["simulation.duration=0.05", "simulation.transient=0.0", "grid={c: [3.0]}", "traces=[{c: 3.0}]"],
    )
    path = tmp_path / "cl.h5"
    with h5py.File(path, "w") as f:
        write_traces(f, res.problem, Grid(res.axes, res.base), res.traces)
        g = f["traces/0"]
        err, err_b = (g["y_nominal"][()] - g[k][()] for k in ("y", "y_baseline"))
    fig = plot.trace(path)
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels[:7] == [
        "trajectory",
        "tracking error",
        "response",
        "force",
        "non-adaptive response",
        "non-adaptive force",
        "adaptive A_c",
    ]
    assert not {"y", "y_nominal", "r_des", "u_exerted", "F_hat"} & set(labels)
    lines = {ln.get_label(): ln.get_ydata() for ln in fig.axes[1].get_lines()}
    np.testing.assert_array_equal(lines["error"], err[:, 0])
    np.testing.assert_array_equal(lines["error_baseline"], err_b[:, 0])
    fig = plot.trace(path, panels=("force", "tracking error"))
    assert [a.get_ylabel() for a in fig.axes] == ["force", "tracking error"]
    assert {ln.get_label() for ln in fig.axes[0].get_lines()} == {"u_desired", "u_recalculated", "u_exerted"}
    with pytest.raises(plot.PlotError, match="no panel 'nope'"):
        plot.trace(path, panels=("nope",))
    # read back for notebooks: the same series as computing the trace of that point directly
    back, direct = read_trace(path), compute_trace(res.problem, dict(res.base, c=3.0))
    assert back.pop("point") == {"c": 3.0} and set(back) == set(direct)
    for k, v in direct.items():
        np.testing.assert_array_equal(back[k], v)
    with pytest.raises(KeyError, match="no trace 1"):
        read_trace(path, 1)
