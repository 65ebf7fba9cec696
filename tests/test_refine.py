"""Adaptive refinement of regime boundaries (``refine: {factor: k}``, :mod:`rfpt_jax.refine`)."""

import h5py
import numpy as np

from rfpt_jax.config import parse_config
from rfpt_jax.refine import boundary, fine_axis, fine_shape, refined_indices, regime_map
from rfpt_jax.runner import sweep_to_file
from rfpt_jax.sweep import Grid, sweep_to_arrays
from tests.helpers import THESIS_41, deep_update

RAW = deep_update(THESIS_41, {
    "plant": {"noise": 1.0e-9},  # per-point noise streams: refined points use their fine-grid index
    "run": {"steps": 400, "tail": 100, "chunk": 64},
    "grid": {"A_c": {"logspace": [-2, 0.5, 12]}, "K_c": {"linspace": [-20, -2, 5]}},
    "refine": {"factor": 4},
})


def test_fine_axes_and_cells():
    v = np.logspace(-2, 1, 4)
    f = fine_axis(v, 4, log=True)
    assert len(f) == 13 and np.array_equal(f[::4], v)  # coarse values exactly
    assert np.allclose(np.diff(np.log(f)), np.log(10) / 4)  # geometric in between
    assert np.array_equal(fine_axis(np.array([0.0, 1.0]), 4, log=False), [0, 0.25, 0.5, 0.75, 1])
    reg = np.zeros((5, 3), np.int8)
    reg[3:, :] = 2
    assert boundary(reg).sum() == 6  # rows 2 and 3
    F = refined_indices(reg, 4)
    assert fine_shape(reg.shape, 4) == (17, 9)
    owner = (F + 2) // 4
    assert set(map(tuple, np.unique(owner, axis=0))) == {(r, c) for r in (2, 3) for c in range(3)}
    assert len(F) == len(np.unique(F, axis=0)) == 2 * 4 * 9  # cells tile the fine rows 6..13


def test_refined_cells_equal_a_direct_fine_sweep(tmp_path):
    resolved = parse_config(RAW)
    summary = sweep_to_file(resolved, tmp_path / "r.h5")
    assert summary.refined_points > 0 and "Refined" in summary.text()
    with h5py.File(tmp_path / "r.h5", "r") as f:
        g = f["refined"]
        F = g["fine_index"][()]
        refined = {k: g[k][()] for k in ("regime", "lyapunov", "period", "r_final", "diverged_at")}
        coords = g["A_c"][()], g["K_c"][()]
    axes = resolved.cfg.axes()
    fine = {k: fine_axis(v, 4, k == "A_c") for k, v in axes.items()}
    direct = sweep_to_arrays(resolved.problem(), Grid(fine, resolved.base), chunk=256)
    for k, v in refined.items():
        assert np.array_equal(direct[k][tuple(F.T)], v, equal_nan=True), k
    assert np.array_equal(coords[0], fine["A_c"][F[:, 0]]) and np.array_equal(coords[1], fine["K_c"][F[:, 1]])
    rmap, fa = regime_map(tmp_path / "r.h5")
    assert rmap.shape == direct["regime"].shape and np.array_equal(fa["A_c"], fine["A_c"])
    assert np.array_equal(rmap[tuple(F.T)], direct["regime"][tuple(F.T)])
    agree = np.mean(rmap == direct["regime"])
    assert agree > 0.97, agree  # outside the refined cells: the coarse regime (a boundary missed between
    assert len(F) < direct["regime"].size  # ... two coarse points of the same regime is not refined)
