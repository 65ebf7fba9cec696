"""The ``curves:`` config section: valid requests resolve into the plan; every bad entry is one
line naming the entry (``curves[i].key``) and the allowed values, before any work."""

import pytest
import yaml

from rfpt_jax.config.schema import ConfigError, load_config, parse_config
from tests.helpers import refuses_config
from tests.test_cli import TINY

CURVES = """\
curves:
  - {type: fixed_points, along: A_c, bounds: {A_c: [0.01, 3.0]}}
  - {type: cascade, along: A_c, depth: 4, bounds: {A_c: [0.01, 3.0]}}
  - type: PD
    along: [A_c, K_c]
    from: {A_c: 1.0, K_c: -6.0, x: [4.0]}
    bounds: {A_c: [0.01, 3.0], K_c: [-20, -2]}
"""


def _problems(text: str) -> list[str]:
    with pytest.raises(ConfigError) as e:
        parse_config(yaml.safe_load(text), text=text)
    return e.value.problems


def _entry(entry: str) -> str:
    """TINY with one ``curves:`` entry (a YAML flow mapping)."""
    return TINY + f"curves:\n  - {entry}\n"


def test_requests_resolve_into_the_plan():
    plan = parse_config(yaml.safe_load(TINY + CURVES))
    fixed, cascade, pd = plan.curves
    assert fixed.along == ["A_c"] and fixed.period == 1 and fixed.bounds == {"A_c": (0.01, 3.0)}
    assert cascade.cascade_depth == 4 and fixed.cascade_depth == 8  # the documented default
    assert pd.along == ["A_c", "K_c"] and pd.start == {"A_c": 1.0, "K_c": -6.0} and pd.state == [4.0]
    stored = yaml.safe_load(plan.config_yaml)["curves"]  # the stored config reads back the same
    assert stored[2]["from"] == {"A_c": 1.0, "K_c": -6.0, "x": [4.0]}
    assert parse_config(yaml.safe_load(plan.config_yaml)).config_hash == plan.config_hash


def test_no_curves_leaves_the_stored_config_and_hash_as_before():
    plan = load_config("configs/affine.yaml")
    assert plan.curves == () and "curves" not in yaml.safe_load(plan.config_yaml)
    assert load_config("configs/affine.yaml", ["curves=[]"]).config_hash == plan.config_hash


def test_grid_is_optional_with_curves():
    text = TINY.split("grid:")[0] + CURVES
    plan = parse_config(yaml.safe_load(text))
    assert plan.grid.size == 1 and len(plan.curves) == 3


BAD = [
    ("type", "{type: Hopf, along: A_c}", "curves[0].type: got 'Hopf'; allowed: 'fixed_points', 'cascade', 'LP'"),
    ("type_missing", "{along: A_c, bounds: {A_c: [0, 1]}}", "curves[0].type: Field required"),
    ("unknown_key", "{type: LP, along: [A_c, K_c], step: 3}", "curves[0].step: unknown key"),
    (
        "along_unknown",
        "{type: fixed_points, along: Z, bounds: {Z: [0, 1]}}",
        "curves[0].along: unknown parameter 'Z'; allowed: K_c, B_c, A_c",
    ),
    (
        "along_one_for_PD",
        "{type: PD, along: A_c, bounds: {A_c: [0, 1]}}",
        "curves[0].along: type PD is continued along two distinct parameters",
    ),
    (
        "along_two_for_branch",
        "{type: fixed_points, along: [A_c, K_c], bounds: {A_c: [0, 1], K_c: [-9, -1]}}",
        "curves[0].along: type fixed_points is continued along one parameter",
    ),
    ("along_twice", "{type: NS, along: [A_c, A_c], bounds: {A_c: [0, 1]}}", "two distinct parameters"),
    ("along_three", "{type: NS, along: [A_c, K_c, Lam]}", "curves[0].along: List should have at most 2 items"),
    (
        "bounds_missing",
        "{type: PD, along: [A_c, K_c], bounds: {A_c: [0, 1]}}",
        "curves[0].bounds: missing K_c: [lo, hi] (every along parameter needs bounds)",
    ),
    (
        "bounds_order",
        "{type: fixed_points, along: A_c, bounds: {A_c: [1, 0]}}",
        "curves[0].bounds.A_c: expected [lo, hi] with lo < hi",
    ),
    (
        "bounds_not_along",
        "{type: fixed_points, along: A_c, bounds: {A_c: [0, 1], K_c: [-9, -1]}}",
        "curves[0].bounds.K_c: not an along parameter (along: A_c)",
    ),
    (
        "bounds_shape",
        "{type: fixed_points, along: A_c, bounds: {A_c: [0, 1, 2]}}",
        "curves[0].bounds.A_c: Tuple should have at most 2 items",
    ),
    (
        "bounds_nan",
        "{type: fixed_points, along: A_c, bounds: {A_c: [0, .nan]}}",
        "curves[0].bounds.A_c.1: Input should be a finite number",
    ),
    (
        "depth_not_cascade",
        "{type: fixed_points, along: A_c, depth: 3, bounds: {A_c: [0, 1]}}",
        "curves[0].depth: only for type cascade",
    ),
    (
        "depth_range",
        "{type: cascade, along: A_c, depth: 40, bounds: {A_c: [0, 1]}}",
        "curves[0].depth: Input should be less than or equal to 20",
    ),
    (
        "period",
        "{type: fixed_points, period: 0, along: A_c, bounds: {A_c: [0, 1]}}",
        "curves[0].period: Input should be greater than or equal to 1",
    ),
    (
        "from_unknown",
        "{type: fixed_points, along: A_c, from: {Q: 1}, bounds: {A_c: [0, 1]}}",
        "curves[0].from.Q: unknown parameter; allowed: K_c",
    ),
    (
        "from_constraint",
        "{type: fixed_points, along: K_c, from: {A_c: -1}, bounds: {K_c: [-9, -1]}}",
        "curves[0].from.A_c: value -1.0 is not allowed: controller.A_c: Input should be greater than or equal to 0",
    ),
    (
        "from_outside",
        "{type: fixed_points, along: A_c, from: {A_c: 2}, bounds: {A_c: [0, 1]}}",
        "curves[0].from.A_c: 2.0 is outside bounds [0.0, 1.0]",
    ),
    (
        "start_outside",
        "{type: fixed_points, along: A_c, bounds: {A_c: [1, 2]}}",
        "curves[0].bounds.A_c: the start A_c = 0.2 (the config's value) is outside [1.0, 2.0]",
    ),
    (
        "from_list",
        "{type: fixed_points, along: A_c, from: {A_c: [0.1]}, bounds: {A_c: [0, 1]}}",
        "curves[0].from.A_c: expected a number (only x is a list)",
    ),
    (
        "from_x",
        "{type: fixed_points, along: A_c, from: {x: [4.0, 1.0]}, bounds: {A_c: [0, 1]}}",
        "curves[0].from.x: expected 1 value(s), the map's state (got 2)",
    ),
    ("ds", "{type: fixed_points, along: A_c, ds: 0.5, bounds: {A_c: [0, 1]}}", "curves[0].ds_max: must be >= ds (0.5)"),
]


@pytest.mark.parametrize("case,entry,expect", BAD, ids=[b[0] for b in BAD])
def test_bad_entry_is_one_line_naming_it(case, entry, expect):
    problems = _problems(_entry(entry))
    assert len(problems) == 1 and expect in problems[0], problems
    assert "(line 8)" in problems[0]  # the entry's line of the YAML text


def test_each_bad_entry_gets_its_own_line():
    ok = "{type: fixed_points, along: A_c, bounds: {A_c: [0, 1]}}"
    text = TINY + f"curves:\n  - {{type: Hopf, along: A_c}}\n  - {ok}\n  - {{type: LP, period: -1, along: A_c}}\n"
    assert [p.split(":")[0] for p in _problems(text)] == ["curves[0].type", "curves[2].period"]
    text = TINY + f"curves:\n  - {ok}\n  - {{type: LP, along: A_c, bounds: {{A_c: [0, 1]}}}}\n  - {ok}\n"
    text += "  - {type: cascade, along: Q, bounds: {Q: [0, 1]}}\n"
    assert [p.split(":")[0] for p in _problems(text)] == ["curves[1].along", "curves[3].along"]


def test_curves_must_be_a_list():
    assert _problems(TINY + "curves: {type: LP}\n") == ["curves: Input should be a valid list (line 7)"]


def test_closed_loop_refuses_curves_in_one_line():
    raw = yaml.safe_load(open("configs/vanderpol.yaml").read())
    raw["curves"] = [{"type": "fixed_points", "along": "A_c", "bounds": {"A_c": [0, 1]}}]
    with pytest.raises(ConfigError) as e:
        parse_config(raw)
    assert e.value.problems == [
        "curves: continuation needs a map; plant 'vanderpol' is a closed loop (curves are for open-loop maps)"
    ]


def test_cli_refuses_a_bad_entry_before_any_work(tmp_path):
    refuses_config(
        tmp_path,
        _entry("{type: PD, along: A_c, bounds: {A_c: [0, 1]}}"),
        ["curves[0].along", "e.g. along: [A_c, K_c]", "line 8"],
    )


def test_dry_run_names_each_request():
    from rfpt_jax.cli.discover import curve_request_text

    fixed, cascade, pd = parse_config(yaml.safe_load(TINY + CURVES)).curves
    assert curve_request_text(0, fixed) == "[0] fixed_points along A_c: A_c in [0.01, 3]"
    assert curve_request_text(1, cascade) == "[1] cascade along A_c: A_c in [0.01, 3], depth 4"
    assert curve_request_text(2, pd) == (
        "[2] PD along A_c, K_c: A_c in [0.01, 3], K_c in [-20, -2], from A_c = 1, K_c = -6, x = [4.0]"
    )
