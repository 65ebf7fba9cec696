"""Maps as problems: a user's raw map ``x' = F(x, p)`` (``map:``) and a user's static response
function ``f(r, p)`` (``plant: {module: ...}`` with ``response``), checked against published values
of textbook maps, the affine plant, and the one map interface every open-loop problem offers."""

from pathlib import Path

import h5py
import jax
import numpy as np
import pytest
import yaml

import rfpt_jax as rj
from rfpt_jax.analysis.classify import Regime
from rfpt_jax.config.errors import ConfigError
from rfpt_jax.engine.iteration import CONTROLLER_PARAMS
from tests.helpers import THESIS_41, cli, refuses_config

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FAST = {"zero_one": False, "convergence_rate": False}  # diagnostics these tests do not read: less to compile


def map_config(module: str, grid: dict, run: dict, **params) -> dict:
    return {"map": {"module": str(EXAMPLES / module), **params}, "run": {**FAST, **run}, "grid": grid}


def test_one_map_interface_for_the_rfpt_iteration_and_a_raw_map():
    """``iterate``, ``start`` and ``parameter_names`` of both kinds of open-loop problem, against
    the formulas (thesis (2.1) with the rational sigmoid and the P-type desired response of 4.1; the
    logistic map), jit-compiled and differentiated by ``jacfwd``."""
    rfpt = rj.parse_config(dict(THESIS_41, grid={})).problem
    assert rfpt.parameter_names == (*CONTROLLER_PARAMS, "a", "b", "r_nom", "r0", "noise")
    params = dict(rj.parse_config(dict(THESIS_41, grid={})).base)
    x = np.array([-10.0])
    f = 1.0 * x + 1.0
    h = f - (5.0 + 0.9 * (5.0 - f))
    s = 0.2 * h / (1 + abs(0.2 * h))
    expected = (x - 6.0) * (1 + s) + 6.0
    np.testing.assert_allclose(jax.jit(rfpt.iterate)(x, params), expected, rtol=1e-15)
    np.testing.assert_array_equal(rfpt.start(params), [-10.0])

    logistic = rj.parse_config(map_config("logistic.py", {}, {"steps": 10, "tail": 5}, r=3.7, x0=0.3)).problem
    assert logistic.parameter_names == ("r", "x0")
    p = {"r": 3.7, "x0": 0.3}
    np.testing.assert_array_equal(logistic.start(p), [0.3])
    np.testing.assert_allclose(jax.jit(logistic.iterate)(np.array([0.3]), p), [3.7 * 0.3 * 0.7], rtol=1e-15)
    slope = jax.jacfwd(logistic.iterate)(np.array([0.3]), p)
    np.testing.assert_allclose(slope, [[3.7 * (1 - 2 * 0.3)]], rtol=1e-15)


LOGISTIC = {  # r: (regime, period); the multiplier of x* = 1 - 1/r is 2 - r
    1.5: (Regime.MONOTONE, 1),  # 2 - r = 0.5: monotone convergence
    2.5: (Regime.PRECURSOR, 1),  # 2 - r = -0.5: oscillating convergence
    2.8: (Regime.PRECURSOR, 1),  # 2 - r = -0.8
    3.2: (Regime.PERIODIC, 2),  # beyond the flip at r = 3
    3.5: (Regime.PERIODIC, 4),  # beyond 1 + sqrt 6 = 3.449
    3.83: (Regime.PERIODIC, 3),  # the period-3 window, from 1 + sqrt 8 = 3.828
    4.0: (Regime.CHAOTIC, 0),  # Lyapunov exponent ln 2
}


def test_logistic_map_regimes_periods_and_exponents():
    """May (1976): the regimes and periods of the logistic map, the exponent ``ln |2 - r|`` of the
    fixed point, ``ln |4 + 2r - r^2| / 2`` of the 2-cycle and ``ln 2`` at ``r = 4``."""
    rs = list(LOGISTIC)
    plan = rj.parse_config(map_config("logistic.py", {"r": rs}, {"steps": 101_000, "tail": 100_000}, x0=0.2))
    out = rj.sweep_in_memory(plan).fields
    assert [Regime(int(c)) for c in out["regime"]] == [LOGISTIC[r][0] for r in rs]
    assert list(out["period"]) == [LOGISTIC[r][1] for r in rs]
    lam = dict(zip(rs, out["lyapunov"]))
    for r in (1.5, 2.5, 2.8):
        assert lam[r] == pytest.approx(np.log(abs(2 - r)), abs=1e-6)
    assert lam[3.2] == pytest.approx(np.log(abs(4 + 2 * 3.2 - 3.2**2)) / 2, abs=1e-6)
    assert lam[4.0] == pytest.approx(np.log(2), abs=1e-2)
    np.testing.assert_allclose(out["r_final"][:3], [1 - 1 / r for r in rs[:3]], rtol=1e-9)


def test_a_raw_map_that_returns_nan_is_divergent(tmp_path):
    (tmp_path / "nan_map.py").write_text(
        "import jax.numpy as jnp\nfrom pydantic import BaseModel\n\n"
        "class Config(BaseModel):\n    c: float = 0.5\n    x0: float = 0.1\n\n"
        "def step(x, p):\n    return jnp.where(x > p['c'], jnp.nan, 2.0 * x)\n"
    )
    raw = {"map": {"module": str(tmp_path / "nan_map.py")}, "run": {**FAST, "steps": 50, "tail": 10}}
    out = rj.sweep_in_memory(rj.parse_config(dict(raw, grid={"c": [0.5, 1e9]}))).fields
    assert out["regime"][0] == Regime.DIVERGENT and out["diverged_at"][0] == 4  # 0.1, 0.2, 0.4, 0.8 -> NaN
    assert out["regime"][1] == Regime.DIVERGENT and out["diverged_at"][1] > 4  # doubling past run.bound
    assert np.isnan(out["lyapunov"]).all()


@pytest.mark.slow  # two RFPT sweeps to compile (about 12 s)
def test_the_response_function_with_c_0_is_the_affine_plant():
    """``f(r) = a r + b + c r^3`` at ``c = 0`` (examples/cubic_response.py) gives the regimes of
    the affine plant ``f(r) = a r + b`` (thesis 4.1) on the same grid, point for point."""
    grid = {"A_c": {"logspace": [-2, 1, 25]}, "K_c": [-12.0, -6.0, -3.0]}
    run = {**FAST, "steps": 2000, "tail": 500}
    affine = rj.sweep_in_memory(rj.parse_config(dict(THESIS_41, run=run, grid=grid))).fields
    cubic = dict(THESIS_41, run=run, grid=grid)
    cubic["plant"] = {"module": str(EXAMPLES / "cubic_response.py"), "c": 0.0}
    plan = rj.parse_config(cubic)
    assert plan.problem.parameter_names == (*CONTROLLER_PARAMS, "a", "b", "c", "r_nom", "r0")
    response = rj.sweep_in_memory(plan).fields
    np.testing.assert_array_equal(response["regime"], affine["regime"])
    assert len(set(affine["regime"].ravel().tolist())) >= 4  # the grid crosses the regimes
    np.testing.assert_array_equal(response["period"], affine["period"])


BAD_SECTIONS = [
    ({"map": {"r": 3.0}}, "map.module: required"),
    ({"map": {"module": "./nowhere.py"}}, "map module file './nowhere.py' not found"),
    ({"map": {"module": "LOGISTIC", "s": 1.0}}, "map.s: not a parameter of"),
    ({"map": {"module": "NO_STEP"}}, "lacks step"),
    ({"map": {"module": "NO_CONFIG"}}, "lacks Config"),
    ({"map": {"module": "LOGISTIC"}, "plant": {"name": "affine"}}, "plant: not with map:"),
    ({"map": {"module": "LOGISTIC"}, "controller": {"A_c": 1.0}}, "controller: not with map:"),
    ({"map": {"module": "LOGISTIC"}, "grid": {"A_c": [1.0]}}, "grid.A_c: unknown grid axis; allowed: r, x0"),
    ({"map": {"module": "LOGISTIC", "r": "big"}}, "map.r: Input should be a valid number"),
    ({"map": {"module": "LOGISTIC"}, "run": {"continuation": "x0"}, "grid": {"x0": [0.1]}}, "other than x0"),
    ({"map": "logistic.py"}, "map: expected a section"),
]


@pytest.mark.parametrize("section, expect", BAD_SECTIONS, ids=[e for _, e in BAD_SECTIONS])
def test_a_bad_map_section_is_one_line(tmp_path, section, expect):
    (tmp_path / "no_step.py").write_text(
        "from pydantic import BaseModel\n\nclass Config(BaseModel):\n    x0: float = 0.1\n"
    )
    (tmp_path / "no_config.py").write_text("def step(x, p):\n    return x\n")
    names = {"LOGISTIC": str(EXAMPLES / "logistic.py"), "NO_STEP": "no_step.py", "NO_CONFIG": "no_config.py"}
    raw = yaml.safe_load(yaml.safe_dump(section))
    if isinstance(raw.get("map"), dict) and raw["map"].get("module") in names:
        raw["map"]["module"] = names[raw["map"]["module"]]
    with pytest.raises(ConfigError) as err:
        rj.parse_config({"run": {"steps": 10, "tail": 5}, **raw}, base_dir=tmp_path)
    assert len(err.value.problems) == 1 and expect in err.value.problems[0], err.value.problems


def test_rfpt_sweep_refuses_a_bad_map_section_in_one_line(tmp_path):
    text = f"map: {{module: {EXAMPLES / 'logistic.py'}, growth: 3.0}}\n"
    refuses_config(tmp_path, text, ["map.growth: not a parameter of", "its Config declares: r, x0", "(line 1)"])


def test_rfpt_sweep_and_info_on_the_logistic_example(tmp_path):
    """``rfpt-sweep examples/logistic.yaml`` (a reduced grid) writes a result file that ``info``
    describes as a map's."""
    out = tmp_path / "logistic.h5"
    sets = [
        "grid.r=[2.8, 3.2, 4.0]",
        "run.steps=600",
        "run.tail=200",
        "run.zero_one=false",
        "run.convergence_rate=false",
    ]
    run = cli(EXAMPLES / "logistic.yaml", "--out", out, *[a for s in sets for a in ("--set", s)], cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    result = rj.load_result(out)
    np.testing.assert_array_equal(result.data["regime"], [Regime.PRECURSOR, Regime.PERIODIC, Regime.CHAOTIC])
    assert result.data["tail"].shape == (3, 200, 1)
    info = cli("info", out, cwd=tmp_path)
    assert info.returncode == 0 and "(map ./logistic.py)" in info.stdout, info.stdout
    with h5py.File(out) as f:  # CF metadata of a map's state
        assert f["r_final"].attrs["long_name"] == "final state x" and f["r_final"].attrs["units"] == "1"
    orbit = rj.plot.bifurcation_diagram(out, "r").axes[0]
    assert orbit.get_ylabel().startswith("x (tail iterates)") and "map ./logistic.py" in orbit.get_title()
    ret = rj.plot.attractor(out, {"r": 4.0}).axes[0]
    assert (ret.get_xlabel(), ret.get_ylabel()) == ("x_n [1]", "x_(n+1) [1]")


@pytest.mark.slow  # one 2-D map to compile, 2e5 steps
def test_henon_lyapunov_spectrum_published():
    """Henon map at a = 1.4, b = 0.3: exponents 0.41922 and -1.62319 (Sprott, Chaos and
    Time-Series Analysis, 2003, table of Lyapunov exponents); their sum is ln b exactly."""
    raw = map_config("henon.py", {}, {"steps": 201_000, "tail": 200_000}, a=1.4, b=0.3)
    out = rj.sweep_in_memory(rj.parse_config(raw)).fields
    assert out["regime"] == Regime.CHAOTIC
    l1, l2 = out["lyapunov_spectrum"]
    assert l1 == pytest.approx(0.41922, abs=1e-2) and l2 == pytest.approx(-1.62319, abs=1e-2)
    assert l1 + l2 == pytest.approx(np.log(0.3), abs=1e-9)
    assert out["lyapunov"] == pytest.approx(l1, abs=1e-2)


@pytest.mark.slow
def test_delayed_logistic_beyond_its_neimark_sacker_point_is_quasi_periodic():
    """x' = r x (1 - y), y' = x: the fixed point 1 - 1/r is stable below r = 2 and an invariant
    circle (rotation near pi/3, exponent 0) grows beyond it; brute-force check of the NS point."""
    rs = [1.9, 1.99, 2.02, 2.1, 2.15]
    raw = map_config("delayed_logistic.py", {"r": rs}, {"steps": 60_000, "tail": 50_000}, x0=[0.3, 0.3])
    out = rj.sweep_in_memory(rj.parse_config(raw)).fields
    converged = out["period"] == 1
    np.testing.assert_array_equal(converged, [True, True, False, False, False])
    np.testing.assert_allclose(out["r_final"][:2], [[1 - 1 / r] * 2 for r in rs[:2]], rtol=1e-6)
    beyond = slice(2, None)
    assert np.all(out["regime"][beyond] == Regime.PERIODIC)  # bounded, no cycle found, exponent 0
    assert np.all(out["period"][beyond] == 0)
    assert np.all(np.abs(out["lyapunov"][beyond]) < 5e-3)


@pytest.mark.slow
def test_cubic_map_has_two_mirror_attractors_with_mirror_basins():
    """x' = a x - x^3 is odd: starts x0 and -x0 end on mirror attractors, +-sqrt(a - 1) for
    1 < a < 2 (multiplier 3 - 2a: monotone for a < 1.5, oscillating above), so the two basins are
    mirror images of equal size; (0, sqrt a) maps into itself, and starts beyond sqrt(a + 1) diverge."""
    x0 = np.linspace(-2.0, 2.0, 41)
    raw = map_config("cubic.py", {"x0": x0.tolist(), "a": [1.3, 1.8]}, {"steps": 3000, "tail": 500})
    out = rj.sweep_in_memory(rj.parse_config(raw)).fields
    reg, final = out["regime"], out["r_final"]
    np.testing.assert_array_equal(reg, reg[::-1])
    bounded = reg != Regime.DIVERGENT
    np.testing.assert_array_equal(final[bounded], -final[::-1][bounded[::-1]])
    for j, a in enumerate((1.3, 1.8)):
        assert np.all(reg[np.abs(x0) > np.sqrt(a + 1), j] == Regime.DIVERGENT)
        converged = bounded[:, j] & (x0 != 0)
        assert np.all(reg[converged, j] == (Regime.MONOTONE if a < 1.5 else Regime.PRECURSOR))
        np.testing.assert_allclose(np.abs(final[converged, j]), np.sqrt(a - 1), rtol=1e-8)
        inner = (np.abs(x0) < np.sqrt(a)) & (x0 != 0)
        np.testing.assert_allclose(final[inner, j], np.sign(x0[inner]) * np.sqrt(a - 1), rtol=1e-8)


@pytest.mark.slow
def test_orbit_diagram_of_a_raw_map_by_continuation_and_in_the_explorer(tmp_path):
    """``run.continuation`` follows the logistic attractor up r (periods 1, 2, 4 where May's
    cascade has them), and the explorer's live detail and orbit diagram run on a map config."""
    from rfpt_jax.explore import detail
    from rfpt_jax.explore.session import Session

    rs = [2.9, 3.1, 3.5]
    raw = map_config("logistic.py", {"r": rs}, {"steps": 3000, "tail": 500, "continuation": "r"}, x0=0.2)
    out = rj.sweep_in_memory(rj.parse_config(raw)).fields
    np.testing.assert_array_equal(out["period"], [1, 2, 4])
    config = tmp_path / "logistic.yaml"
    config.write_text(yaml.safe_dump(dict(raw, run={**FAST, "steps": 400, "tail": 100})))
    session = Session.open(config, save_dir=tmp_path / "views", resolution=5)
    kind, orbit = session.detail((0,))
    assert kind == "open" and orbit["r_star"] is None
    assert orbit["r"][-1, 0] == pytest.approx(1 - 1 / 2.9, abs=1e-6)
    d = detail.orbit_diagram(session.problem(), session.params((0,)), "r", np.array([2.9, 3.1]), "continuation")
    np.testing.assert_array_equal(d["regime"], [Regime.PRECURSOR, Regime.PERIODIC])


@pytest.mark.slow
def test_rfpt_sweep_runs_every_example_map(tmp_path):
    for name in ("henon", "delayed_logistic", "cubic", "cubic_response"):
        out = tmp_path / f"{name}.h5"
        run = cli(EXAMPLES / f"{name}.yaml", "--out", out, cwd=tmp_path)
        assert run.returncode == 0, (name, run.stderr)
        assert rj.load_result(out).data["regime"].min() >= 0


def test_a_wrong_step_or_response_is_one_line_naming_the_users_file(tmp_path):
    """The hook guard (rfpt_jax.config.userhooks) traces a map's step and a response function
    once when the problem is built: NumPy on a traced value, a wrong shape, one line each."""
    (tmp_path / "np_map.py").write_text(
        "import numpy as np\nfrom pydantic import BaseModel\n\n"
        "class Config(BaseModel):\n    r: float = 3.0\n    x0: float = 0.2\n\n"
        "def step(x, p):\n    return np.asarray(p['r'] * x * (1 - x))\n"
    )
    with pytest.raises(rj.UserCodeError) as err:
        rj.parse_config({"map": {"module": "np_map.py"}, "run": {"steps": 10, "tail": 5}}, base_dir=tmp_path)
    (line,) = err.value.problems
    assert line.startswith("map.module: ") and "np_map.py:9 in step: uses NumPy on a traced value" in line, line
    (tmp_path / "resp.py").write_text(
        "import jax.numpy as jnp\nfrom pydantic import BaseModel\n\n"
        "class Config(BaseModel):\n    a: float = 1.0\n    r0: float = -10.0\n    r_nom: float = 5.0\n\n"
        "def response(r, p):\n    return jnp.concatenate([r, r]) * p['a']\n"
    )
    raw = dict(THESIS_41, plant={"module": "resp.py"}, grid={})
    with pytest.raises(rj.UserCodeError) as err:
        rj.parse_config(raw, base_dir=tmp_path)
    (line,) = err.value.problems
    assert line.startswith("plant.module: ") and "resp.py:9 in response: returned shape (2,)" in line, line


@pytest.mark.slow
def test_explorer_page_on_a_two_dimensional_map(tmp_path):
    """The explorer's page callbacks (no browser) on the Henon map: a click shows the point and its
    live detail (the state x), a zoom sweeps the window, a saved view is a result file."""
    from types import SimpleNamespace

    from rfpt_jax.explore.app import Explorer
    from rfpt_jax.explore.session import Session
    from tests.test_explore import _shown, _until

    raw = map_config("henon.py", {"a": {"linspace": [0.2, 1.4, 5]}, "b": [0.1, 0.2, 0.3]}, {"steps": 300, "tail": 100})
    (tmp_path / "henon.yaml").write_text(yaml.safe_dump(raw))
    page = Explorer(Session.open(tmp_path / "henon.yaml", save_dir=tmp_path / "views", resolution=4))
    assert (page.x.value, page.y.value) == ("a", "b")
    page._on_tap(SimpleNamespace(x=1.4, y=0.3))
    _until(lambda: (_shown(page.point_info, "rfpt-point") or {}).get("detail"))
    shown = _shown(page.point_info, "rfpt-point")
    assert shown["point"] == {"a": 1.4, "b": 0.3} and shown["values"]["regime"] == Regime.CHAOTIC
    assert page.open_figures.orbit.title.text == "orbit x_n"
    page._on_zoom(SimpleNamespace(x0=1.0, x1=1.4, y0=0.2, y1=0.3))
    _until(lambda: _shown(page.status, "rfpt-view")["a"]["n"] == 4)
    page.save_name.value = "window"
    page._on_save()
    _until(lambda: "config" in (_shown(page.save_status, "rfpt-saved") or {}))
    assert rj.load_result(tmp_path / "views" / "window.h5").data["regime"].shape == (4, 4)
