"""``rfpt-sweep CONFIG`` with ``curves:``: config -> result file -> ``load_result`` special points,
against closed forms (the logistic map ``x' = r x (1 - x)``: flips at ``r = 3`` and ``1 + sqrt 6``,
then 3.5440903595519, 3.5644072660954 (Feigenbaum's cascade); the affine 4.1 map: the flip of
``r* = 4`` where ``G'(r*) = 1 - 3.8 A_c = -1``); a rerun is bit-identical; ``--resume`` keeps the
finished requests."""

import math

import h5py
import numpy as np
import pytest

import rfpt_jax as rj
from rfpt_jax.config.schema import load_config
from tests.helpers import cli

LOGISTIC_MAP = """\
import jax.numpy as jnp
from pydantic import BaseModel


class Config(BaseModel):
    r: float = 2.8
    x0: float = 0.3


def step(x, p):
    return p["r"] * x * (1.0 - x)
"""

LOGISTIC = """\
map: {module: ./logistic.py, r: 2.8}
run: {steps: 1000, tail: 100}
curves:
  - {type: fixed_points, along: r, bounds: {r: [2.5, 3.3]}}
  - {type: fixed_points, along: r, from: {x: [0.0]}, bounds: {r: [2.6, 3.2]}}
"""

#: the logistic map's first flips (Feigenbaum 1978; Briggs 1991, to 13 digits)
LOGISTIC_FLIPS = [3.0, 1.0 + math.sqrt(6.0), 3.5440903595519, 3.5644072660954]


@pytest.fixture(scope="module")
def logistic_file(tmp_path_factory):
    """The logistic config (curves and no grid) swept by the CLI into ``a.h5``."""
    where = tmp_path_factory.mktemp("logistic")
    (where / "logistic.py").write_text(LOGISTIC_MAP)
    (where / "logistic.yaml").write_text(LOGISTIC)
    p = cli("logistic.yaml", "-o", "a.h5", cwd=where)
    assert p.returncode == 0, p.stderr
    return where, p


def _curves_data(path) -> dict:
    """Every dataset of the ``curves`` group of a result file."""
    out = {}
    with h5py.File(path) as f:
        f["curves"].visititems(lambda name, obj: out.update({name: obj[()]}) if isinstance(obj, h5py.Dataset) else None)
    return out


@pytest.mark.xdist_group("curves_logistic")
def test_logistic_flip_from_the_file(logistic_file):
    """r x (1 - x): the fixed point 1 - 1/r flips at r = 3 (multiplier 2 - r = -1); x = 0 has no
    special point in [2.6, 3.2] (multiplier r > 1: unstable throughout)."""
    where, p = logistic_file
    assert "Continued 2 curves: requests" in p.stdout, p.stdout
    stored = rj.load_result(where / "a.h5")
    assert stored.axes == {} and stored.complete
    flips = [sp for sp in stored.special_points if sp["label"] == "PD"]
    assert len(flips) == 1 and abs(flips[0]["r"] - 3.0) < 1e-10 and abs(flips[0]["x"][0] - 2.0 / 3.0) < 1e-10
    assert flips[0]["smooth"] and abs(flips[0]["multipliers"][0] - (-1.0)) < 1e-8
    first, zero = stored.curves
    assert (first.request, zero.request) == (0, 1) and first.ends == ("bounds", "bounds")
    r = first.params["r"]
    np.testing.assert_allclose(first.x[:, 0], 1 - 1 / r, atol=1e-10)
    np.testing.assert_array_equal(first.stable, r < 3.0)
    np.testing.assert_allclose(zero.x[:, 0], 0.0, atol=1e-12)
    assert not zero.stable.any() and zero.special == ()


@pytest.mark.xdist_group("curves_logistic")
def test_rerun_is_bit_identical_and_resume_keeps_finished_curves(logistic_file, monkeypatch):
    """A rerun (here in this process) writes the same curves bit for bit; interrupted after the
    first request, ``--resume`` computes only the second and the file is the same again."""
    from rfpt_jax.sweep import curves as runner_curves
    from rfpt_jax.sweep.runner import Interrupted, sweep_to_file

    where, _ = logistic_file
    plan = load_config(where / "logistic.yaml")
    sweep_to_file(plan, where / "b.h5")
    expected = _curves_data(where / "a.h5")
    rerun = _curves_data(where / "b.h5")
    assert expected.keys() == rerun.keys() and len(expected) > 4
    for name, value in expected.items():
        np.testing.assert_array_equal(value, rerun[name], err_msg=name)

    calls, real = [], runner_curves.compute_request

    def interrupted_at_the_second(problem, base, req, index, steps, engine):
        if index == 1 and "stop" not in calls:
            calls.append("stop")
            raise Interrupted(2)
        calls.append(index)
        return real(problem, base, req, index, steps, engine)

    monkeypatch.setattr(runner_curves, "compute_request", interrupted_at_the_second)
    with pytest.raises(Interrupted):
        sweep_to_file(plan, where / "c.h5")
    assert calls == [0, "stop"]
    summary = sweep_to_file(plan, where / "c.h5", resume=True)
    assert calls == [0, "stop", 1] and summary.curves_computed == 1
    resumed = _curves_data(where / "c.h5")
    for name, value in expected.items():
        np.testing.assert_array_equal(value, resumed[name], err_msg=name)


@pytest.mark.slow
def test_logistic_cascade_from_a_config(tmp_path):
    """The cascade request: the flips of the 1-, 2-, 4-, 8-cycles (Briggs 1991 to 13 digits)."""
    (tmp_path / "logistic.py").write_text(LOGISTIC_MAP)
    text = LOGISTIC.split("curves:")[0] + "curves:\n  - {type: cascade, along: r, depth: 4, bounds: {r: [2.5, 3.58]}}\n"
    (tmp_path / "cascade.yaml").write_text(text)
    assert cli("cascade.yaml", "-o", "a.h5", cwd=tmp_path).returncode == 0
    (cascade,) = rj.load_result(tmp_path / "a.h5").cascades
    assert cascade.request == 0
    np.testing.assert_allclose(cascade.flips[:4], LOGISTIC_FLIPS, atol=1e-9)


@pytest.mark.slow
def test_affine_flip_of_r_star(tmp_path):
    """Thesis 4.1: the branch of r* = 4 along A_c flips where G'(r*) = 1 - 3.8 A_c = -1, a
    non-smooth point (the rational sigmoid x/(1+|x|) is C^1, not C^2, at r*)."""
    plan = rj.parse_config(
        {
            "plant": {"name": "affine", "a": 1.0, "b": 1.0, "r_nom": 5.0, "r0": -10.0},
            "controller": {"variant": "siso", "sigmoid": "rational", "K_c": -6.0, "B_c": 1.0, "A_c": 0.2, "Lam": 0.9},
            "run": {"steps": 400, "tail": 100},
            "curves": [{"type": "fixed_points", "along": "A_c", "bounds": {"A_c": [0.05, 1.0]}}],
        }
    )
    result = rj.sweep_in_memory(plan)
    (curve,) = result.curves
    np.testing.assert_allclose(curve.x[:, 0], 4.0, atol=1e-12)
    (flip,) = [sp for sp in result.special_points if sp["label"] == "PD"]
    assert abs(flip["A_c"] - 2.0 / 3.8) < 1e-10 and not flip["smooth"]


HENON_MAP = """\
import jax.numpy as jnp
from pydantic import BaseModel


class Config(BaseModel):
    a: float = 0.2
    b: float = 0.3
    x0: list[float] = [0.1, 0.1]


def step(x, p):
    return jnp.stack([1.0 - p["a"] * x[0] ** 2 + x[1], p["b"] * x[0]])
"""


@pytest.mark.slow
def test_henon_fold_and_flip_in_memory(tmp_path):
    """The Henon map's fixed points: a fold at a = -(1 - b)^2/4 and a flip at a = 3 (1 - b)^2/4
    (b = 0.3: -0.1225 and 0.3675); in memory the result holds them as a file would."""
    (tmp_path / "henon.py").write_text(HENON_MAP)
    raw = {
        "map": {"module": "./henon.py", "a": 0.2, "b": 0.3},
        "run": {"steps": 500, "tail": 50},
        "curves": [{"type": "fixed_points", "along": "a", "bounds": {"a": [-0.3, 0.6]}}],
    }
    result = rj.sweep_in_memory(rj.parse_config(raw, base_dir=tmp_path))
    labels = {sp["label"]: sp["a"] for sp in result.special_points if sp["label"] in ("LP", "PD")}
    assert abs(labels["LP"] - (-(0.7**2) / 4)) < 1e-9 and abs(labels["PD"] - 3 * 0.7**2 / 4) < 1e-9


NAN_MAP = """\
import jax.numpy as jnp
from pydantic import BaseModel


class Config(BaseModel):
    r: float = 1.0
    x0: float = 5.0


def step(x, p):
    return p["r"] * jnp.sqrt(x - 1.0)  # 5 -> 2 -> 1 -> 0 -> NaN: no fixed point to start from
"""


def test_a_curve_that_cannot_start_is_a_result(tmp_path):
    """A map whose orbit turns NaN: the request is stored with its end reasons (no
    steps), the file is complete, nothing raises."""
    (tmp_path / "nan.py").write_text(NAN_MAP)
    raw = {
        "map": {"module": "./nan.py", "r": 1.0},
        "run": {"steps": 10, "tail": 5},
        "curves": [{"type": "fixed_points", "along": "r", "max_steps": 5, "bounds": {"r": [0.5, 2.0]}}],
    }
    summary = rj.sweep_to_file(rj.parse_config(raw, base_dir=tmp_path), tmp_path / "nan.h5")
    assert summary.curves_computed == 1
    stored = rj.load_result(tmp_path / "nan.h5")
    (curve,) = stored.curves
    assert stored.complete and len(curve) == 0 and curve.ends[0] in ("newton_failed", "nonfinite"), curve.ends
