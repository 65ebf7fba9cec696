"""Continuation mode (rfpt_jax.sweep.continuation) and the basins of thesis 4.1 (r_ini << -K_c)."""

import h5py
import numpy as np
import pytest

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.config.schema import load_config, parse_config
from rfpt_jax.sweep.continuation import continuation
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays
from rfpt_jax.sweep.runner import sweep_to_file
from tests.helpers import THESIS_41, deep_update

REPO_CONFIGS = __import__("pathlib").Path(__file__).resolve().parents[1] / "configs"


def test_continuation_agrees_with_independent_where_attractor_is_unique():
    """Thesis 4.1, 0.01 <= A_c <= 0.5 at K_c = -8, -6: one attractor per value (r*, monotone or
    precursor, then the period-2 cycle at K_c = -8), so carrying the final state along A_c (both
    directions) gives the same regimes, exponents and periods as independent starts from
    r0 = -10, and the same r_final where the orbit converges."""
    resolved = parse_config(deep_update(THESIS_41, {"run": {"steps": 1500, "tail": 300}}))
    problem, base = resolved.problem, resolved.base
    A = np.linspace(0.01, 0.5, 25)
    others = {"K_c": np.array([-8.0, -6.0])}
    ind = sweep_to_arrays(problem, Grid({**others, "A_c": A}, base))
    for reverse in (False, True):
        cont = continuation(problem, base, "A_c", A, others, reverse=reverse)
        assert cont["regime"].shape == (2, 25)
        np.testing.assert_array_equal(cont["regime"], ind["regime"])
        np.testing.assert_array_equal(cont["period"], ind["period"])
        conv = ind["period"] == 1
        np.testing.assert_allclose(cont["r_final"][conv], ind["r_final"][conv], atol=1e-9)
        np.testing.assert_allclose(cont["lyapunov"], ind["lyapunov"], atol=1e-6)
        np.testing.assert_allclose(
            cont["convergence_rate"], ind["convergence_rate"], atol=0.01
        )  # few steps above the floor when fast
    assert set(np.unique(ind["regime"])) == {Regime.MONOTONE, Regime.PRECURSOR, Regime.PERIODIC}


def test_continuation_carries_the_state():
    """Where the start matters, continuation differs from independent starts: with the truncated
    sigmoid an independent start at r0 = -10 saturates onto the wrong fixed point -K_c = 6,
    while the branch continued from a small A_c (unsaturated) stays on the solution r* = 4."""
    raw = deep_update(
        THESIS_41, {"controller": {"sigmoid": "truncated", "eps": 1.0}, "run": {"steps": 1500, "tail": 300}}
    )
    resolved = parse_config(raw)
    A = np.array([0.01, 0.05, 0.1, 0.2])  # A_c |h(r0)| = 26.6 A_c: only 0.01 is unsaturated
    ind = sweep_to_arrays(resolved.problem, Grid({"A_c": A}, resolved.base))
    cont = continuation(resolved.problem, resolved.base, "A_c", A)
    assert ind["regime"][0] == Regime.MONOTONE and np.all(ind["regime"][1:] == Regime.SPURIOUS)
    assert np.all(cont["regime"] == Regime.MONOTONE)
    np.testing.assert_allclose(cont["r_final"], 4.0, atol=1e-9)


def test_continuation_config_writes_file_with_axis_last(tmp_path):
    """``run.continuation: A_c`` through the runner: A_c is stored as the last axis, and the
    regimes equal the independent sweep's (unique attractor r*, thesis 4.1)."""
    raw = deep_update(
        THESIS_41,
        {
            "run": {"steps": 600, "tail": 100, "chunk": 3},
            "grid": {"A_c": {"linspace": [0.02, 0.08, 5]}, "K_c": [-10.0, -8.0, -6.0]},
        },
    )
    sweep_to_file(parse_config(raw), tmp_path / "i.h5")
    summary = sweep_to_file(parse_config(deep_update(raw, {"run": {"continuation": "A_c"}})), tmp_path / "c.h5")
    assert summary.points == 15 and summary.axes == ("K_c", "A_c")
    with h5py.File(tmp_path / "c.h5") as f, h5py.File(tmp_path / "i.h5") as g:
        assert f["regime"].shape == (3, 5)  # K_c, then the continuation axis A_c
        assert [d.keys()[0] for d in f["regime"].dims] == ["K_c", "A_c"]
        np.testing.assert_allclose(f["A_c"][()], np.linspace(0.02, 0.08, 5))
        np.testing.assert_array_equal(f["regime"][()], g["regime"][()].T)
        np.testing.assert_allclose(f["r_final"][()], g["r_final"][()].T, atol=1e-9)
        assert bool(f.attrs["complete"]) and np.all(f["chunks_done"][()] == 1)


def test_continuation_axis_must_be_grid_axis():
    raw = deep_update(THESIS_41, {"run": {"continuation": "B_c"}, "grid": {"A_c": [0.1]}})
    with pytest.raises(Exception, match="run.continuation"):
        parse_config(raw)


@pytest.mark.parametrize("sigmoid", ["rational", "truncated"])
def test_basins_r0_above_minus_K_c_diverges(sigmoid):
    """Thesis 4.1 "r_ini << -K_c" at K_c = -6, for several A_c (monotone, precursor, chaotic
    range): every start r0 > 6 diverges, every start r0 < 6 stays bounded."""
    resolved = load_config(
        REPO_CONFIGS / "affine_basins.yaml",
        [
            f"controller.sigmoid={sigmoid}",
            "grid.r0=[-30, -10, 0, 5.9, 6.1, 7, 15]",
            "grid.A_c=[0.05, 0.2, 0.4, 1.0, 2.0]",
            "run.steps=800",
            "run.tail=200",
        ],
    )
    res = sweep_to_arrays(resolved.problem, Grid(resolved.axes, resolved.base))
    r0 = resolved.axes["r0"]
    divergent = res["regime"] == Regime.DIVERGENT
    assert np.all(divergent[r0 > 6]) and not np.any(divergent[r0 < 6])
    if sigmoid == "truncated":  # saturated starts lock onto the wrong fixed point -K_c
        assert np.any(res["regime"][r0 < 6] == Regime.SPURIOUS)
