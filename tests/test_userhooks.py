"""A user's plant module that is wrong is refused in one line naming the file, the line and the
function, with what went wrong and what to do (exit 2, nothing written), from ``rfpt-sweep``,
``rfpt-explore`` and the Python API (:class:`rfpt_jax.UserCodeError`); each mistake is made
in a copy of ``examples/duffing.py``, the plant the "your own plant" page starts from."""

import dataclasses
import functools
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import rfpt_jax as rj
from rfpt_jax.cli.sweep import app
from rfpt_jax.config.userhooks import Expect, UserModule, check_hook, check_plan
from rfpt_jax.plants.base import MechanicalPlant

from .helpers import cli, one_error_line

REPO = Path(__file__).resolve().parents[1]
SOURCE = (REPO / "examples" / "duffing.py").read_text()
ACCELERATIONS = '        return (u - p["c"] * qd - p["k"] * q - p["k3"] * q**3) / p["m"]\n'
DEF_ACCELERATIONS = "    def accelerations(self, q, qd, u, p):\n"
CONFIG = (REPO / "examples" / "duffing.yaml").read_text().replace("./duffing.py", "./plant.py")
COUNTER = "CALLS = [0]\n\n\ndef _count():\n    CALLS[0] += 1\n    return CALLS[0]\n\n\n"

#: mistake -> (module-level code, the body of accelerations, what the line says, where: body/def)
MISTAKES = {
    "numpy": ("import numpy as np\n", '        return np.sin(u) / p["m"]\n', "uses NumPy on a traced value", "body"),
    "float": (
        "",
        '        return (u - float(p["c"]) * qd) / p["m"]\n',
        "calls float(), int() or a math function",
        "body",
    ),
    "python_if": ("", '        return u / p["m"] if q[0] > 0 else -u\n', "in a Python if, while", "body"),
    "raises": ("", '        raise RuntimeError("boom")\n', "raised RuntimeError: boom", "body"),
    "shape": (
        "import jax.numpy as jnp\n",
        '        return jnp.concatenate([u, u]) / p["m"]\n',
        "returned shape (2,); a plant with n_q = 1 must return (1,)",
        "def",
    ),
    "integer": ("import jax.numpy as jnp\n", "        return jnp.zeros(1, int)\n", "returned integers (int64)", "def"),
    "complex": (
        "import jax.numpy as jnp\n",
        "        return jnp.sqrt(u - 1 + 0j)\n",
        "returned complex values (complex128)",
        "def",
    ),
    "nan": ("", "        return u / q\n", "returned NaN ([nan]) at the initial state", "def"),
    "undeclared": (
        "",
        '        return (u - p["damping"] * qd) / p["m"]\n',
        "reads parameter 'damping', which is not a field of Config; declared: m, c, k, k3, m_hat, c_hat, k_hat",
        "body",
    ),
    "python_random": ("import random\n", '        return (u - random.random() * qd) / p["m"]\n', "is not pure", "def"),
    "changing_global": (COUNTER, '        return (u - _count() * qd) / p["m"]\n', "is not pure", "def"),
}


def write_plant(folder: Path, header: str = "", body: str = ACCELERATIONS, source: str = SOURCE) -> Path:
    """``plant.py`` (Duffing with ``header`` above it and ``body`` as its accelerations) and its config."""
    (folder / "plant.py").write_text(header + source.replace(ACCELERATIONS, body))
    (folder / "c.yaml").write_text(CONFIG)
    return folder / "c.yaml"


def line_of(folder: Path, text: str) -> int:
    return (folder / "plant.py").read_text().splitlines().index(text.rstrip("\n")) + 1


def refused_line(result) -> str:
    """The one line of an in-process ``rfpt-sweep`` that exited 2."""
    assert result.exit_code == 2, (result.exit_code, result.stderr, result.exception)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rfpt-sweep: error: plant.module: "), result.stderr
    return lines[0]


@pytest.mark.parametrize("mistake", MISTAKES)
def test_a_wrong_hook_is_one_line_naming_the_file_line_and_function(tmp_path, monkeypatch, mistake):
    header, body, says, where = MISTAKES[mistake]
    monkeypatch.chdir(tmp_path)
    config = write_plant(tmp_path, header, body)
    line = refused_line(CliRunner().invoke(app, [str(config), "--out", "r.h5", "-q"]))
    lineno = line_of(tmp_path, body if where == "body" else DEF_ACCELERATIONS)
    assert f"plant.py:{lineno} in accelerations: " in line and says in line, line
    assert {p.name for p in tmp_path.iterdir()} - {"__pycache__"} == {"plant.py", "c.yaml"}  # nothing written


def test_a_mistake_in_a_helper_names_its_line_and_the_hook(tmp_path, monkeypatch):
    helper = 'def _force(q, p):\n    return p["k"] * q + 1 / 0\n\n\n'
    monkeypatch.chdir(tmp_path)
    config = write_plant(tmp_path, helper, '        return (u - _force(q, p)) / p["m"]\n')
    line = refused_line(CliRunner().invoke(app, [str(config), "--dry-run"]))
    lineno = line_of(tmp_path, '    return p["k"] * q + 1 / 0')
    assert f"plant.py:{lineno} in _force (called by accelerations): raised ZeroDivisionError" in line, line


def test_a_validity_that_is_not_a_bool_and_a_build_that_raises(tmp_path):
    valid = "    def valid(self, q, qd, p):\n        return q[0] + 1.0\n\n"
    (tmp_path / "valid").mkdir()
    config = write_plant(tmp_path / "valid", source=SOURCE.replace(DEF_ACCELERATIONS, valid + DEF_ACCELERATIONS))
    line = refused_line(CliRunner().invoke(app, [str(config), "--dry-run"]))
    lineno = line_of(tmp_path / "valid", "    def valid(self, q, qd, p):")
    assert f"plant.py:{lineno} in valid: returned float64; a validity is one bool" in line, line
    build = "    return rj.build_mechanical(Duffing, cfg)\n"
    (tmp_path / "build").mkdir()
    config = write_plant(tmp_path / "build", source=SOURCE.replace(build, '    raise ValueError("no build today")\n'))
    line = refused_line(CliRunner().invoke(app, [str(config), "--dry-run"]))
    lineno = line_of(tmp_path / "build", '    raise ValueError("no build today")')
    assert f"plant.py:{lineno} in build: raised ValueError: no build today" in line, line


def test_the_python_api_raises_user_code_error_with_the_same_line(tmp_path):
    header, body, says, _ = MISTAKES["raises"]
    config = write_plant(tmp_path, header, body)
    with pytest.raises(rj.UserCodeError, match="raised RuntimeError: boom") as refused:
        rj.load_config(config)
    e = refused.value
    assert isinstance(e, rj.ConfigError) and len(e.problems) == 1 and str(e) == e.problems[0]
    assert (e.path, e.hook, e.lineno) == ((tmp_path / "plant.py").resolve(), "accelerations", line_of(tmp_path, body))
    for api in (rj.sweep_in_memory, lambda c: rj.sweep_to_file(c, tmp_path / "r.h5")):
        with pytest.raises(rj.UserCodeError) as again:
            api(config)
        assert again.value.problems == e.problems
    assert not (tmp_path / "r.h5").exists()
    plan = rj.load_config(config, check_code=False)  # as the CLIs load it, checked once the devices are chosen
    with pytest.raises(rj.UserCodeError):
        check_plan(plan)


def test_a_fault_of_the_project_stays_an_internal_error(tmp_path, monkeypatch):
    """A failure with no line of the user's file in its traceback is the project's (exit 1)."""
    monkeypatch.chdir(tmp_path)
    write_plant(tmp_path)
    monkeypatch.setattr(MechanicalPlant, "outputs", staticmethod(functools.partial(divmod, 1, 0)))
    result = CliRunner().invoke(app, ["c.yaml", "--dry-run"])
    assert result.exit_code == 1 and "rfpt-sweep: internal error: TypeError" in result.stderr, result.stderr


def test_rfpt_sweep_and_rfpt_explore_refuse_in_one_line(tmp_path):
    """As users run them: a subprocess each, exit 2, one line naming the file, nothing written."""
    header, body, says, _ = MISTAKES["numpy"]
    write_plant(tmp_path, header, body)
    where = f"plant.py:{line_of(tmp_path, body)} in accelerations: {says}"
    one_error_line(cli("c.yaml", "--out", "r.h5", cwd=tmp_path), where)
    assert not (tmp_path / "r.h5").exists()
    explore = cli("c.yaml", "--no-browser", "--port", "1", cwd=tmp_path, prog="rfpt_jax.explore.cli")
    assert explore.returncode == 2 and explore.stderr.strip().splitlines() == [
        f"rfpt-explore: error: plant.module: {where}; use `jax.numpy` instead "
        "(import jax.numpy as jnp; jnp.sin, not np.sin)"
    ], explore.stderr


def shipped_plans(names):
    for name in names:
        plan = rj.load_config(REPO / "configs" / f"{name}.yaml")
        path = Path(sys.modules[type(plan.plant).__module__].__file__)
        yield dataclasses.replace(plan, user_module=UserModule("plant.module", path, tuple(plan.plant.param_names)))


def test_a_correct_plant_passes(tmp_path):
    """The example and a response map pass the guard as if they were a user's."""
    rj.load_config(write_plant(tmp_path))
    for plan in shipped_plans(["affine"]):
        check_plan(plan)


@pytest.mark.slow
def test_every_shipped_plant_would_pass_as_a_users():
    """No false alarm on any plant of the package (sensors, observers, allocation, noise, hold)."""
    for plan in shipped_plans(sorted(p.stem for p in (REPO / "configs").glob("*.yaml"))):
        check_plan(plan)


def test_check_hook_guards_any_hook_of_a_users_file(tmp_path):
    """The guard of other kinds of user modules: a raw map's ``step(x, p)`` (the next state,
    shaped as ``x``) and a response function's ``response(r, p)``, checked one hook at a time."""
    import importlib.util

    import numpy as np

    (tmp_path / "maps.py").write_text(
        "import numpy as np\n\n\n"
        "def step(x, p):\n    return np.array([1.0 - p['a'] * x[0] ** 2 + x[1], p['b'] * x[0]])\n\n\n"
        "def response(r, p):\n    return r[:1] * p['a']\n\n\n"
        "def good(x, p):\n    return x * p['a']\n"
    )
    spec = importlib.util.spec_from_file_location("rfpt_test_maps", tmp_path / "maps.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    module = UserModule("map.module", tmp_path / "maps.py", ("a", "b"))
    x0, params = np.zeros(2), {"a": 1.4, "b": 0.3}
    same = Expect((2,), "a map of dimension 2")
    with pytest.raises(rj.UserCodeError, match=r"maps.py:5 in step: uses NumPy on a traced value") as e:
        check_hook(module, "step", mod.step, (x0,), params, same, np.float64)
    assert e.value.problems[0].startswith("map.module: ") and e.value.lineno == 5
    with pytest.raises(rj.UserCodeError, match=r"maps.py:8 in response: returned shape \(1,\); a map of dimension 2"):
        check_hook(module, "response", mod.response, (x0,), params, same, np.float64)
    check_hook(module, "good", mod.good, (x0,), params, same, np.float64)
