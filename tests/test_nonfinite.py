"""NaN and +-Inf are refused in every numeric field of every config section, for every registered
plant and for a user's plant (``examples/duffing.yaml``): one line naming the field, exit 2, no file.

Every numeric leaf of the *resolved* config (defaults filled in, so fields a config does not
write are covered too) is replaced by a non-finite value in turn; a hypothesis test then puts
several at once into random sections.
"""

import copy
import math
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from rfpt_jax.cli.sweep import app
from rfpt_jax.config.closedloop import TuningConfig
from rfpt_jax.config.schema import ConfigError, load_config, parse_config
from rfpt_jax.plants.registry import PLANTS
from tests.cl_helpers import REPO

NON_FINITE = (math.nan, math.inf, -math.inf)
PLANT_CONFIGS = {name: REPO / "configs" / f"{name}.yaml" for name in PLANTS}
PLANT_CONFIGS["duffing (user plant)"] = REPO / "examples" / "duffing.yaml"
SHIPPED = sorted((REPO / "configs").glob("*.yaml")) + [REPO / "examples" / "duffing.yaml"]


def numeric_leaves(node, path=()):
    """Key paths of every int/float (not bool) in a nested dict/list."""
    if isinstance(node, bool):
        return
    if isinstance(node, (int, float)):
        yield path
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from numeric_leaves(v, (*path, k))
    elif isinstance(node, (list, tuple)):
        for i, v in enumerate(node):
            yield from numeric_leaves(v, (*path, i))


def replaced(raw, changes):
    raw = copy.deepcopy(raw)
    for path, value in changes.items():
        node = raw
        for key in path[:-1]:
            if isinstance(node[key], tuple):
                node[key] = list(node[key])
            node = node[key]
        node[path[-1]] = value
    return raw


def resolved_raw(config):
    """The config with every default written out (what a sweep really uses), including the
    optional ``tuning`` (closed loop) and ``refine`` sections."""
    res = load_config(config)
    raw = res.config.resolved_dict()
    if res.config.simulation is not None:
        raw.setdefault("tuning", TuningConfig().model_dump())
    raw.setdefault("refine", {"factor": 2, "levels": 1})
    if res.config.run.continuation is not None:
        del raw["refine"]
    parse_config(raw, name=config.stem, base_dir=config.parent)  # valid as it is
    return raw


def assert_named(problems, path):
    """One problem line whose field location is the leaf or a section-level prefix of it."""
    dotted = ".".join(map(str, path))
    need = ".".join(map(str, path[: min(len(path), 3)]))
    locs = [re.sub(r"\[(\d+)\]", r".\1", p.split(":", 1)[0]) for p in problems]  # curves[0].x -> curves.0.x
    assert any(dotted.startswith(loc) and loc.startswith(need) for loc in locs), (dotted, problems)
    assert all("\n" not in p for p in problems)


def refused(raw, changes, config):
    with pytest.raises(ConfigError) as e:
        parse_config(replaced(raw, changes), name=config.stem, base_dir=config.parent)
    return e.value.problems


@pytest.mark.parametrize("plant", sorted(PLANT_CONFIGS))
def test_every_plant_config_field_refuses_non_finite(plant):
    config = PLANT_CONFIGS[plant]
    raw = resolved_raw(config)
    fields = list(numeric_leaves(raw["plant"], ("plant",)))
    assert fields, f"{plant}: no numeric plant fields found"
    for path in fields:
        for value in NON_FINITE:
            assert_named(refused(raw, {path: value}, config), path)


@pytest.mark.parametrize("config", SHIPPED, ids=[c.stem for c in SHIPPED])
def test_every_section_field_refuses_non_finite(config):
    raw = resolved_raw(config)
    fields = [p for p in numeric_leaves(raw) if p[0] != "plant"]
    sections = {p[0] for p in fields}
    assert {"controller", "run", "classify", "refine"} <= sections
    for path in fields:
        for value in NON_FINITE:
            assert_named(refused(raw, {path: value}, config), path)


def test_closed_loop_sections_are_covered():
    raw = resolved_raw(REPO / "configs" / "caster_cart.yaml")
    sections = {p[:1] + tuple(k for k in p[1:] if isinstance(k, str))[:3] for p in numeric_leaves(raw)}
    for s in ("simulation", "tuning", "traces", "refine"):
        assert any(p[0] == s for p in sections), s
    assert ("kinematics", "nominal", "spline", "t") in sections
    raw = resolved_raw(REPO / "configs" / "vanderpol.yaml")
    assert any(p[:4] == ("kinematics", "nominal", 0, "sines") for p in numeric_leaves(raw))


@st.composite
def non_finite_changes(draw):
    config = draw(st.sampled_from(SHIPPED))
    raw = resolved_raw(config)
    paths = draw(st.lists(st.sampled_from(list(numeric_leaves(raw))), min_size=1, max_size=4, unique=True))
    return config, raw, {p: draw(st.sampled_from(NON_FINITE)) for p in paths}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(non_finite_changes())
def test_fuzz_non_finite_values_in_any_sections(case):
    config, raw, changes = case
    problems = refused(raw, changes, config)
    for path in changes:
        assert_named(problems, path)


@pytest.mark.parametrize(
    "config,override,field",
    [
        ("configs/vanderpol.yaml", "plant.d=.nan", "plant.d"),
        ("configs/vanderpol.yaml", "plant.w=.inf", "plant.w"),
        ("configs/vanderpol.yaml", "simulation.duration=.inf", "simulation.duration"),
        ("configs/vanderpol.yaml", "simulation.duration=1e300", "simulation"),  # too many cycles
        ("configs/vanderpol.yaml", "kinematics.nominal=[{sines: [{amplitude: .nan, omega: 1}]}]", "kinematics"),
        ("configs/tora.yaml", "tuning.v_plus=-.inf", "tuning.v_plus"),
        ("configs/affine.yaml", "classify.lyap_tol=.nan", "classify.lyap_tol"),
        ("examples/duffing.yaml", "plant.k3=.nan", "plant.k3"),
    ],
)
def test_cli_one_line_exit_2_no_file(tmp_path, config, override, field):
    out = tmp_path / "x.h5"
    r = CliRunner().invoke(app, [str(REPO / config), "--set", override, "--out", str(out), "-q"])
    assert r.exit_code == 2, (r.stdout, r.stderr, r.exception)
    lines = r.stderr.strip().splitlines()
    assert lines and all(ln.startswith("rfpt-sweep: error: ") for ln in lines), r.stderr
    assert any(ln.removeprefix("rfpt-sweep: error: ").startswith(field) for ln in lines), r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []
