"""float32 agrees with float64 on the shipped thesis configs; outside the safe range it warns.

The safe range is established in :mod:`rfpt_jax.analysis.precision` (siso map only: ``|K_c|`` limit from
the rounding of ``(r + K_c) - K_c``); ``test_float32_rule_experiment`` (slow) re-runs the
experiment that found it.
"""

from pathlib import Path

import numpy as np
import pytest

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.analysis.precision import float32_limit
from rfpt_jax.config.schema import load_config
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays
from rfpt_jax.sweep.runner import Float32RangeWarning, sweep_to_file
from tests.helpers import THESIS_41, deep_update, sweep

REPO = Path(__file__).resolve().parents[1]


def run_both(path, overrides):
    out = {}
    for dt in ("float64", "float32"):
        r = load_config(REPO / "configs" / path, [*overrides, f"run.dtype={dt}"])
        assert not r.warnings
        out[dt] = sweep_to_arrays(r.problem, Grid(r.axes, r.base), dtype=np.dtype(dt))
    return r, out["float64"], out["float32"]


def assert_converging_agree(r64, r32, away, min_points):
    conv = np.isin(r64["regime"], [Regime.MONOTONE, Regime.PRECURSOR]) & away
    assert conv.sum() >= min_points
    np.testing.assert_array_equal(r32["regime"][conv], r64["regime"][conv])
    np.testing.assert_allclose(r32["r_final"][conv], r64["r_final"][conv], rtol=1e-4, atol=1e-4)


def test_float32_agrees_on_thesis_41_config():
    r, r64, r32 = run_both("affine.yaml", ["grid.A_c={logspace: [-2, 1, 61]}", "grid.K_c={linspace: [-20, -2, 10]}"])
    A, K = np.meshgrid(*r.axes.values(), indexing="ij")
    g = 1 + (4 + K) * A * 1.9  # G'(r*) (thesis 4.1): stay away from g = 0 and |g| = 1
    assert_converging_agree(r64, r32, (np.abs(g) > 0.1) & (np.abs(g) < 0.95), 150)


def test_float32_agrees_on_thesis_42_config():
    r, r64, r32 = run_both("affine_bounded.yaml", ["grid.A_c={logspace: [-5, -1.5, 36]}"])
    A, K, B = np.meshgrid(*r.axes.values(), indexing="ij")
    g = 1 + (4 + K) * B * A * 1.9
    assert_converging_agree(r64, r32, (np.abs(g) > 0.1) & (np.abs(g) < 0.95), 30)


def test_warns_outside_the_safe_range(tmp_path):
    raw = deep_update(THESIS_41, {"run": {"steps": 50, "tail": 10, "dtype": "float32"}, "grid": {"K_c": [-6.0, -5e3]}})
    from rfpt_jax.config.schema import parse_config

    resolved = parse_config(raw)
    assert float32_limit(1e-4, 5.0) == pytest.approx(504, rel=0.01)
    with pytest.warns(Float32RangeWarning, match=r"max \|K_c\| = 5e\+03"):
        sweep_to_file(resolved, tmp_path / "a.h5")
    for safe in (
        deep_update(raw, {"run": {"dtype": "float64"}}),
        deep_update(raw, {"grid": {"K_c": [-6.0, -400.0]}}),
        deep_update(raw, {"controller": {"variant": "mimo"}}),
    ):
        assert parse_config(safe).warnings == ()


@pytest.mark.slow
def test_float32_rule_experiment():
    """The experiment behind the rule: siso at fixed slope G'(r*) = g, growing |K_c|: float32
    classifies like float64 below the limit (slopes |g| <= 0.9) and fails beyond it for g = -0.9."""
    limit = float32_limit(1e-4, 5.0)
    for g in (0.5, 0.9, -0.5, -0.9):
        K = -np.logspace(0.7, np.log10(limit), 12)
        A = (g - 1) / ((4 + K) * 1.9)
        raw = deep_update(THESIS_41, {"plant": {"r0": 3.0}, "grid": {"K_c": K.tolist()}})
        res = {}
        for dt in (np.float64, np.float32):
            resolved, _ = sweep(deep_update(raw, {"grid": {"K_c": [-6.0]}}))
            problem = sweep(deep_update(raw, {"run": {"dtype": np.dtype(dt).name}, "grid": {"K_c": [-6.0]}}))[0].problem
            params = Grid({}, resolved.base).params(0, 1, dt)
            out = []
            for k, a in zip(K, A):
                p = {n: np.asarray(v[0] if n != "K_c" else k, dt) for n, v in params.items() if n != "_index"}
                p["A_c"] = np.asarray(a, dt)
                out.append(int(problem.point(p)["regime"]))
            res[dt] = np.array(out)
        np.testing.assert_array_equal(res[np.float32], res[np.float64], err_msg=f"g={g}")
    # beyond the limit float32 breaks for a slow alternating contraction
    resolved = load_config(REPO / "configs" / "affine.yaml", ["run.dtype=float32", "plant.r0=3.0"])
    p = {n: np.float32(v) for n, v in resolved.base.items()}
    p.update(K_c=np.float32(-5e3), A_c=np.float32(-1.9 / ((4 - 5e3) * 1.9)))  # g = -0.9
    assert int(resolved.problem.point(p)["regime"]) != int(
        load_config(REPO / "configs" / "affine.yaml", ["plant.r0=3.0"]).problem.point(
            {k: np.float64(v) for k, v in p.items()}
        )["regime"]
    )
