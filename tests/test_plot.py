"""rfpt-plot and rfpt_jax.plot: every plot kind on small real sweeps (labels, units, scales,
panel counts), one-line errors, and no JAX in rfpt-plot."""

import shutil
import subprocess
import sys
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from matplotlib.collections import PatchCollection, PolyCollection
from matplotlib.colors import TwoSlopeNorm

from rfpt_jax import plot
from rfpt_jax.config.schema import parse_config
from rfpt_jax.io.curves import write_request
from rfpt_jax.sweep.runner import sweep_to_file
from tests.hand_curves import (
    LOGISTIC_FLIPS,
    affine_branch,
    affine_flip_curve,
    gridless_file,
    logistic_cascade,
    logistic_fixed_points,
)
from tests.helpers import THESIS_41, deep_update, one_error_line
from tests.helpers import cli as run_cli
from tests.small_files import tora_file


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
    tora_file(d)
    shutil.copy(d / "s.h5", d / "sc.h5")  # the same sweep with continued curves of its map
    with h5py.File(d / "sc.h5", "r+") as f:
        write_request(f, 0, [affine_branch()])
        write_request(f, 1, [affine_flip_curve()])
    gridless_file(d / "c.h5")
    return d


def cli(*args, cwd):
    return run_cli(*args, cwd=cwd, prog="rfpt_jax.cli.plot")


def is_png(path):
    return path.exists() and path.stat().st_size > 2000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args",
    [
        ["regime", "s.h5", "--x", "A_c", "--y", "K_c", "--select", "Lam=0.9"],
        ["lyapunov", "s.h5", "--select", "Lam=0.9"],
        ["bifurcation", "s.h5", "--x", "A_c", "--select", "K_c=-6,Lam=0.9"],
        ["attractor", "s.h5", "--point", "A_c=2,K_c=-6,Lam=0.9", "--nearest"],
        ["attractor", "v.h5", "--point", "A_c=2"],
        ["trace", "t.h5", "--point", "A_c=2"],
        ["trace", "tora.h5", "--panels", "trajectory,state"],
    ],
    ids=["regime", "lyapunov", "bifurcation", "attractor1d", "attractor2d", "trace", "trace-panels"],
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
    (["regime", "s.h5", "--select", "Lam=0.95"], "Lam = 0.95 is not a grid value of Lam; nearest: 0.9"),
    (["trace", "tora.h5", "--name", "0", "--panels", "nope"], "no panel 'nope'"),
    (["attractor", "tora.h5"], "a closed-loop sweep stores no tail; its time series are traces"),
    (["regime", "s.h5", "--dpi", "0"], "--dpi: got 0; allowed: 1 to 1200"),
]


@pytest.mark.parametrize("args,msg", BAD, ids=[b[1] for b in BAD])
def test_errors_are_one_line_exit_2(result, args, msg):
    p = cli(*args, "-o", "bad.png", cwd=result)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert lines[0].startswith("rfpt-plot: error: ") and msg in lines[0], lines[0]
    assert not (result / "bad.png").exists()


def test_an_unknown_image_format_is_one_line_before_drawing(result):
    from matplotlib.backend_bases import FigureCanvasBase

    formats = ", ".join(sorted(FigureCanvasBase.get_supported_filetypes()))
    p = cli("regime", "s.h5", "-o", "map.xyz", cwd=result)
    assert p.returncode == 2 and p.stderr.strip().splitlines() == [
        f"rfpt-plot: error: -o: 'map.xyz' names the image format 'xyz'; allowed: {formats}"
    ]
    assert "png" in formats and "pdf" in formats
    assert cli("regime", "s.h5", "-o", "map.svg", cwd=result).returncode == 0 and (result / "map.svg").exists()


def test_bifurcation_needs_store_tail(tmp_path):
    raw = deep_update(THESIS_41, {"run": {"steps": 200, "tail": 50}, "grid": {"A_c": [0.2, 0.4]}})
    sweep_to_file(parse_config(raw), tmp_path / "n.h5")
    p = cli("bifurcation", "n.h5", cwd=tmp_path)
    assert p.returncode == 2 and "store_tail" in p.stderr


def test_selection_snaps_only_with_nearest(result):
    p = cli("regime", "s.h5", "--select", "Lam=0.95", "--nearest", "-o", "n.png", cwd=result)
    assert p.returncode == 0 and "note: Lam = 0.95 is not a grid value: using the nearest, Lam = 0.9" in p.stderr


def test_the_nearest_value_an_error_names_is_accepted():
    """A logspace axis's values have more digits than ``%g`` shows: the value an error names is
    one the axis accepts, and one 6-digit rounding further off is refused."""
    from rfpt_jax.plot import PlotError, grid_index

    axis = np.logspace(-2, 1, 301)  # configs/affine.yaml's A_c, nearest to 2: its value 230, 1.99526231...
    with pytest.raises(PlotError, match="nearest: ") as e:
        grid_index(axis, 2.0, "A_c")
    shown = float(str(e.value).split("nearest: ")[1].split()[0])
    assert grid_index(axis, shown, "A_c") == (230, None)
    with pytest.raises(PlotError):
        grid_index(axis, float(f"{axis[230]:g}"), "A_c")  # 1.99526: 1.2e-6 off


def test_map_axes_units_scales_categories_and_title(result):
    data = plot.load(result / "s.h5")
    assert set(data.axes) == {"A_c", "K_c", "Lam"}
    assert plot.is_log_spaced(data.axes["A_c"]) and not plot.is_log_spaced(data.axes["K_c"])
    fig = plot.regime_map(data, "K_c", "A_c", {"Lam": 0.9})
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "A_c [1]"  # 24 values: continuous, log spaced
    # 4 values: categories with equal cells and the values as ticks
    assert ax.get_xscale() == "linear" and ax.get_xlabel() == "K_c [1]"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["-10", "-8", "-6", "-4"]
    np.testing.assert_allclose(ax.get_xticks(), [0, 1, 2, 3])
    assert len(fig.legends[0].get_texts()) == 6
    title = ax.get_title()
    for part in ("affine", "siso map", "rational sigmoid", "600 steps", "Lam = 0.9"):
        assert part in title, (part, title)


def test_few_valued_closed_loop_axes_are_categories(result):
    fig = plot.regime_map(result / "tora.h5", "A_c", "v_plus", {"K_c": -1e4, "B_c": 1.0})
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0", "0.0001"]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1e-07", "1e-05", "0.001"]
    title = ax.get_title()
    for part in ("tora", "mimo map", "rational sigmoid", "1000 cycles of 0.001 s", "K_c = -10000", "B_c = 1"):
        assert part in title, (part, title)


def test_lyapunov_map_two_slope_norm_from_bounded_percentiles():
    rng = np.random.default_rng(0)
    lam = np.concatenate([rng.uniform(-7.0, -0.5, 80), rng.uniform(0.2, 0.3, 20)]).reshape(10, 10)
    reg = np.where(lam > 0, 3, 0).astype(np.int8)
    lam[0, 0], reg[0, 0] = 500.0, 4  # a divergent point's exponent does not set the range
    data = plot.from_arrays(
        {"A_c": np.linspace(0.1, 1, 10), "K_c": np.linspace(-10, -1, 10)}, {"lyapunov": lam, "regime": reg}
    )
    fig = plot.lyapunov_map(data)
    mesh = fig.axes[0].collections[0]
    norm = mesh.norm
    assert isinstance(norm, TwoSlopeNorm) and norm.vcenter == 0.0
    bounded = lam[reg != 4]
    assert norm.vmin == pytest.approx(np.percentile(bounded, 2)) and norm.vmax == pytest.approx(
        np.percentile(bounded, 98)
    )
    assert norm(0.25) > 0.9 and norm(-7.0) <= 0.0  # weak chaos is near full red beside strongly negative exponents
    assert "largest Lyapunov exponent" in fig.axes[1].get_ylabel()


def test_lyapunov_map_units(result):
    fig = plot.lyapunov_map(result / "tora.h5", "A_c", "v_plus", {"K_c": -1e4, "B_c": 1.0})
    assert "[1/s]" in fig.axes[1].get_ylabel() and isinstance(fig.axes[0].collections[0].norm, TwoSlopeNorm)


def test_incomplete_data_is_hatched_with_a_note(result, tmp_path):
    import shutil

    path = tmp_path / "part.h5"
    shutil.copy(result / "s.h5", path)
    with h5py.File(path, "r+") as f:  # as a killed sweep leaves it: a chunk not written
        f["regime"][:5, :, :] = -1
        f["lyapunov"][:5, :, :] = np.nan
        f["chunks_done"][0] = 0
        f.attrs["complete"] = False
    for fig in (plot.regime_map(path, select={"Lam": 0.9}), plot.lyapunov_map(path, select={"Lam": 0.9})):
        hatched = [c for c in fig.axes[0].collections if isinstance(c, PatchCollection)]
        assert len(hatched) == 1 and hatched[0].get_hatch() == "///" and len(hatched[0].get_paths()) == 5 * 4
        assert any("incomplete sweep: 20 of 96 points" in t.get_text() for t in fig.texts)


def test_bifurcation_and_attractor_labels(result):
    fig = plot.bifurcation_diagram(result / "s.h5", "A_c", {"K_c": -6.0, "Lam": 0.9})
    assert fig.axes[-1].get_xlabel() == "A_c [1]" and fig.axes[-1].get_xscale() == "log"
    assert fig.axes[0].get_ylabel() == "r (tail iterates) [1]" and fig.axes[1].get_ylabel() == "Lyapunov exp. [1]"
    assert "affine, siso map" in fig.axes[0].get_title()
    fig = plot.attractor(result / "v.h5", {"A_c": 2.0})
    assert fig.axes[0].get_xlabel() == "r[0] [1]" and fig.axes[0].get_ylabel() == "r[1] [1]"


def test_trace_default_panels_labels_units_and_marks(result):
    path = result / "tora.h5"
    fig = plot.trace(path, name="0")  # A_c tuned by the precursor rule
    axes = fig.axes
    assert len(axes) == 6
    labels = [a.get_ylabel() for a in axes]
    assert labels == [
        "trajectory [q2: rad, q3: m]",
        "|tracking error| [q2: rad, q3: m]",
        "response [q2: rad/s^2, q3: m/s^2]",
        "force [N m]",
        "adaptive A_c",
        "forgetting integral",
    ]
    assert axes[-1].get_xlabel() == "t [s]"
    assert axes[1].get_yscale() == "log" and axes[0].get_yscale() == "linear"
    legend = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert {"q2 nominal", "q3 adaptive", "q2 non-adaptive", "adaptation on", "evaluation window"} <= set(legend)
    assert {t.get_text() for t in axes[3].get_legend().get_texts()} >= {"Q1 desired", "Q2 recalculated", "Q1 exerted"}
    # adaptation start (simulation.adapt_on = 0.2 s) and the evaluation window (t >= transient = 0.5 s)
    assert [ln.get_xdata()[0] for ln in axes[0].get_lines() if ln.get_label() == "adaptation on"] == [0.2]
    window = [p for p in axes[0].patches if p.get_label() == "evaluation window"]
    assert len(window) == 1 and window[0].get_x() == pytest.approx(0.5)
    title = fig._suptitle.get_text()
    assert "tora, mimo map, rational sigmoid, 1000 cycles" in title and "trace 0" in title


def test_trace_without_tuning_has_no_A_c_panels(tmp_path):
    from tests.small_files import TORA_SMALL

    path = tmp_path / "fixed.h5"
    from tests.cl_helpers import resolved

    sweep_to_file(resolved("configs/tora.yaml", *TORA_SMALL, "tuning.rule=fixed", "traces=[{A_c: 1.0e-5}]"), path)
    fig = plot.trace(path)
    assert [a.get_ylabel().split(" [")[0] for a in fig.axes] == ["trajectory", "|tracking error|", "response", "force"]


def test_trace_leaves_out_constants_and_draws_alternation_as_envelope(tmp_path):
    path = tmp_path / "alt.h5"
    t = np.arange(5000) * 1e-3
    with h5py.File(path, "w") as f:
        g = f.create_group("traces/0")
        f["traces"].attrs.update(
            outputs='["q"]', inputs='["u"]', output_units='["m"]', input_units='["N"]', time_units="s"
        )
        g["t"] = t
        g["y_nominal"] = np.sin(t)[:, None]
        g["y"] = np.sin(t)[:, None]
        g["y_baseline"] = np.full((len(t), 1), 0.5)  # constant: left out
        g["u_exerted"] = (8e3 * (-1.0) ** np.arange(len(t)))[:, None]  # period-2 chattering
        g["u_desired"] = np.cos(t)[:, None]
    fig = plot.trace(path)
    labels = {a.get_ylabel(): a for a in fig.axes}
    assert set(labels) == {"trajectory [m]", "|tracking error| [m]", "force [N]"}
    traj = [t.get_text() for t in labels["trajectory [m]"].get_legend().get_texts()]
    assert traj == ["q nominal", "q adaptive"]
    force = labels["force [N]"]
    envelopes = [c for c in force.collections if isinstance(c, PolyCollection)]
    assert len(envelopes) == 1 and envelopes[0].get_label() == "u exerted (envelope)"
    assert [ln.get_label() for ln in force.get_lines()] == ["u desired"]


def test_trace_choice_without_point_is_listed(result):
    p = cli("trace", "tora.h5", "-o", "c.png", cwd=result)
    assert p.returncode == 0, p.stderr
    assert "note: traces: 0 (A_c = 1e-07" in p.stderr and "; 2 (A_c = " in p.stderr
    assert "no --point or --name: using trace 0 (the first whose adaptive run did not diverge)" in p.stderr


def test_library_trace_on_generic_names(result):
    fig = plot.trace(result / "t.h5", {"A_c": 0.12})
    assert "trace slow" in fig._suptitle.get_text()
    assert [a.get_ylabel() for a in fig.axes] == ["trajectory", "force"]  # constant A_c: not tuned, left out
    fig = plot.trace(result / "t.h5", {"A_c": 0.12}, panels=("adaptive A_c", "forgetting integral"))
    assert [a.get_ylabel() for a in fig.axes] == ["adaptive A_c", "forgetting integral"]


def test_trace_panels_on_request_and_read_back(tmp_path):
    """A real closed-loop trace; ``panels`` picks and orders panels; read_trace gives the series."""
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
        err, err_b = (np.abs(g["y_nominal"][()] - g[k][()]) for k in ("y", "y_baseline"))
    fig = plot.trace(path, panels=("force", "tracking error", "non-adaptive force", "state"))
    assert [a.get_ylabel() for a in fig.axes] == [
        "force [1]",
        "|tracking error| [1]",
        "non-adaptive force [1]",
        "state",
    ]
    lines = {ln.get_label(): ln.get_ydata() for ln in fig.axes[1].get_lines()}
    np.testing.assert_array_equal(lines["q adaptive"], np.where(err[:, 0] > 0, err[:, 0], np.nan))
    np.testing.assert_array_equal(lines["q non-adaptive"], np.where(err_b[:, 0] > 0, err_b[:, 0], np.nan))
    with pytest.raises(plot.PlotError, match="no panel 'nope'"):
        plot.trace(path, panels=("nope",))
    # read back for notebooks: the same series as computing the trace of that point directly
    back, direct = read_trace(path), compute_trace(res.problem, dict(res.base, c=3.0))
    assert back.pop("point") == {"c": 3.0} and set(back) == set(direct)
    for k, v in direct.items():
        np.testing.assert_array_equal(back[k], v)
    with pytest.raises(KeyError, match="no trace 1"):
        read_trace(path, 1)


def test_rfpt_plot_never_imports_jax(result):
    code = (
        "import sys\n"
        "from rfpt_jax.cli.plot import main\n"
        "for argv in (['regime', 's.h5', '-o', 'x.png', '--select', 'Lam=0.9'], ['trace', 'tora.h5', '-o', 'y.png'],\n"
        "             ['lyapunov', 's.h5', '-o', 'z.png'], ['curves', 'c.h5', '-o', 'c.png'],\n"
        "             ['regime', 'sc.h5', '--curves', '-o', 'w.png', '--select', 'Lam=0.9']):\n"
        "    sys.argv = ['rfpt-plot', *argv]\n"
        "    try:\n"
        "        main()\n"
        "    except SystemExit as e:\n"
        "        assert not e.code, e.code\n"
        "bad = sorted(m for m in sys.modules if m == 'jax' or m.startswith(('jax.', 'jaxlib', 'rfpt_jax.sweep', 'rfpt_jax.engine')))\n"
        "print('JAX-FREE' if not bad else bad)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], cwd=result, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "JAX-FREE"


def test_rfpt_plot_version_and_plain_help(result):
    p = cli("--version", cwd=result)
    assert p.returncode == 0 and p.stdout.startswith("rfpt-plot ")
    for args in (["--help"], ["trace", "--help"], ["regime", "--help"]):
        p = cli(*args, cwd=result)
        assert p.returncode == 0 and "``" not in p.stdout and "<bool>" not in p.stdout, args


# ---------------------------------------------------------------------------------------------
# continued curves (hand-built from closed forms: tests/hand_curves.py)


def _lines(ax, style):
    return [ln for ln in ax.get_lines() if ln.get_linestyle() == style and len(ln.get_xdata()) > 1]


def _texts(ax):
    return sorted(t.get_text() for t in ax.texts)


def test_one_parameter_diagram_splits_solid_and_dashed_at_the_flip(result):
    """The logistic fixed point x* = 1 - 1/r: solid (stable) up to r = 3, dashed beyond, PD at (3, 2/3)."""
    fig = plot.curves(result / "c.h5", x="r")
    ax = fig.axes[0]
    branch = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 6]  # the fixed-point branch (43 steps)
    solid = [ln for ln in branch if ln.get_linestyle() == "-"]
    dashed = [ln for ln in branch if ln.get_linestyle() == "--"]
    assert len(solid) == 1 and len(dashed) == 1
    xs, ys = np.asarray(solid[0].get_xdata()), np.asarray(solid[0].get_ydata())
    assert xs.min() == 1.5 and xs.max() == 3.0 and np.allclose(ys, 1 - 1 / xs)
    xd = np.asarray(dashed[0].get_xdata())
    assert xd.min() == 3.0 and xd.max() == 3.6 and np.allclose(dashed[0].get_ydata(), 1 - 1 / xd)
    assert _texts(ax) == ["PD", "PD", "PD2", "PD4", "PD8"]  # the branch's flip and the cascade's
    markers = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    at = sorted((float(m.get_xdata()[0]), float(m.get_ydata()[0])) for m in markers)
    assert at[-1][0] == LOGISTIC_FLIPS[-1] and (3.0, 2 / 3) in at


def test_two_parameter_diagram_draws_the_flip_curve(result):
    fig = plot.curves(result / "c.h5", x="b", y="a")
    (ax,) = fig.axes
    (line,) = _lines(ax, "-")
    b = np.asarray(line.get_xdata())
    np.testing.assert_allclose(line.get_ydata(), 0.75 * (1 - b) ** 2)  # a = 3 (1 - b)^2 / 4
    assert ax.get_xlabel() == "b" and ax.get_ylabel() == "a"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["PD curve, period 1"]


def test_regime_map_overlays_the_flip_curve_and_labelled_points(result):
    """K_c has 4 values (a categorical axis, cells 0..3 for -10, -8, -6, -4): the curve's K_c are
    placed between the cells; the flip at A_c = 2/3.8, K_c = -6 lies on cell 2."""
    fig = plot.regime_map(result / "sc.h5", "A_c", "K_c", {"Lam": 0.9}, curves=True)
    ax = fig.axes[0]
    limits = ax.get_xlim(), ax.get_ylim()
    (line,) = _lines(ax, "-")
    K = np.linspace(-10.0, -5.0, 30)
    np.testing.assert_allclose(line.get_xdata(), -2 / ((4 + K) * 1.9))
    np.testing.assert_allclose(line.get_ydata(), (K + 10) / 2)  # -10 -> 0, -6 -> 2, -5 -> 2.5
    (marker,) = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert marker.get_xdata()[0] == 2 / 3.8 and marker.get_ydata()[0] == 2.0
    assert _texts(ax) == ["PD"]
    assert (ax.get_xlim(), ax.get_ylim()) == limits  # the map's extent is kept
    fig = plot.lyapunov_map(result / "sc.h5", "A_c", "K_c", {"Lam": 0.9}, curves=[affine_flip_curve()])
    assert len(_lines(fig.axes[0], "-")) == 1
    data = plot.load(result / "s.h5")  # an in-memory result (rj.sweep_in_memory) brings its curves
    mem = SimpleNamespace(
        axes=data.axes, fields=data.fields, codes=data.codes, source="sweep", curves=[affine_branch()]
    )
    fig = plot.regime_map(mem, "A_c", "K_c", {"Lam": 0.9}, curves=True)
    assert _texts(fig.axes[0]) == ["PD"] and not _lines(fig.axes[0], "-")  # a branch along A_c: its PD only


def test_orbit_diagram_overlays_the_continued_branch(result):
    """r* = 4 along A_c at K_c = -6: stable below the flip at 2/3.8 (G' = 1 - 3.8 A_c), dashed above."""
    fig = plot.bifurcation_diagram(result / "sc.h5", "A_c", {"K_c": -6.0, "Lam": 0.9}, curves=True)
    ax = fig.axes[0]
    (solid,) = _lines(ax, "-")
    (dashed,) = _lines(ax, "--")
    assert max(solid.get_xdata()) == 2 / 3.8 == min(dashed.get_xdata())
    assert set(solid.get_ydata()) == set(dashed.get_ydata()) == {4.0}
    assert _texts(ax) == ["PD"]


def test_overlay_curves_on_any_axes_from_lists():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    ax.set_xlim(1, 4)
    ax.set_ylim(0, 1)
    branch = logistic_fixed_points()
    found = plot.overlay_curves(ax, [branch], "r")
    assert found.curves == [branch] and len(found.points) == 1
    assert {ln.get_linestyle() for ln in _lines(ax, "-") + _lines(ax, "--")} == {"-", "--"}
    assert ax.get_xlim() == (1, 4)


def test_crowded_special_points_keep_their_markers_and_the_lowest_periods_labels():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    ax.set_xlim(0, 400)  # the cascade's flips 3 .. 3.5644 within a few pixels
    ax.set_ylim(0, 100)
    plot.overlay_curves(ax, list(logistic_cascade().branches), "r")
    assert len([ln for ln in ax.get_lines() if ln.get_marker() == "o"]) == 4
    assert _texts(ax) == ["PD"]  # the 1-cycle's flip; PD2 .. PD8 crowd onto it


def test_curves_errors_are_one_line(result):
    p = cli("curves", "s.h5", cwd=result)  # a file without curves: how to add them
    one_error_line(p, "s.h5 has no curves", "curves: section")
    p = cli("regime", "s.h5", "--curves", "-o", "x.png", "--select", "Lam=0.9", cwd=result)
    one_error_line(p, "has no curves", "rfpt-sweep CONFIG")
    p = cli("regime", "c.h5", cwd=result)  # curves and no grid
    one_error_line(p, "no grid", "rfpt-plot curves")
    with pytest.raises(plot.PlotError, match="no curves along K_c; curves along: r, b x a"):
        plot.curves(result / "c.h5", x="K_c")
