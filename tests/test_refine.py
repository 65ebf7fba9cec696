"""Adaptive refinement of regime boundaries (``refine: {factor: k, levels: L}``, :mod:`rfpt_jax.sweep.refine`)."""

import shutil

import h5py
import numpy as np
import pytest

from rfpt_jax.analysis.refinement import (
    LevelMaps,
    boundary,
    cells,
    fine_axis,
    fine_shape,
    refined_indices,
)
from rfpt_jax.config.schema import parse_config
from rfpt_jax.io.levels import level_regime_map as regime_map
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays
from rfpt_jax.sweep.runner import sweep_to_file
from tests.helpers import THESIS_41, deep_update

CHUNK = 64  # every sweep below runs chunks of this size: one compiled program for the module
FIELDS = ("regime", "lyapunov", "period", "r_final", "diverged_at")


def test_fine_axes_and_cells():
    v = np.logspace(-2, 1, 4)
    f = fine_axis(v, 4, log=True)
    assert len(f) == 13 and np.array_equal(f[::4], v)  # coarse values exactly
    assert np.allclose(np.diff(np.log(f)), np.log(10) / 4)  # geometric in between
    assert np.array_equal(fine_axis(f, 4, log=True)[::4], f)  # level 2 holds level 1 exactly ...
    assert np.array_equal(fine_axis(v, 16, log=True)[::4], f)  # ... and is the 16x grid
    assert np.array_equal(fine_axis(np.array([0.0, 1.0]), 4, log=False), [0, 0.25, 0.5, 0.75, 1])
    reg = np.zeros((5, 3), np.int8)
    reg[3:, :] = 2
    assert boundary(reg).sum() == 6  # rows 2 and 3
    F = refined_indices(reg, 4)
    assert fine_shape(reg.shape, 4) == (17, 9)
    owner = (F + 2) // 4
    assert set(map(tuple, np.unique(owner, axis=0))) == {(r, c) for r in (2, 3) for c in range(3)}
    assert len(F) == len(np.unique(F, axis=0)) == 2 * 4 * 9  # cells tile the fine rows 6..13


def test_level_maps_follow_a_straight_boundary():
    """Two levels at k = 4 on a half-plane regime: every level-2 (16x) point takes the exact
    regime, and the computed points are the boundary strip only (no engine involved)."""
    k, shape = 4, (20, 15)

    def truth(F, K):  # regime 1 right of the line x + 0.37 y = 9.1 (coarse units)
        return (F[:, 0] / K + 0.37 * F[:, 1] / K > 9.1).astype(np.int8)

    coarse = truth(np.argwhere(np.ones(shape, bool)), 1).reshape(shape)
    maps = LevelMaps(coarse, k)
    computed = []
    for level in (1, 2):
        F = maps.next_indices()
        maps.add(F, truth(F, k**level))
        computed.append(len(F))
    fine = np.argwhere(np.ones(fine_shape(shape, 16), bool))
    assert np.array_equal(maps.value(2, fine), truth(fine, 16))
    assert np.array_equal(
        maps.value(1, cells(np.array([[0, 0]]), shape, 4)), np.zeros(4, np.int8)
    )  # corner cell (clipped)
    # each level refines a strip of about two cells along the line: ~ 2 k^l points per coarse row crossed
    assert computed[0] < 0.25 * np.prod(fine_shape(shape, 4)) and computed[1] < 0.07 * len(fine), computed


# Affine map of thesis 4.1 from r0 = 3 (unsaturated): G'(r*) = g = 1 + (r* + K_c) A_c (1 + Lam),
# r* = 4 (thesis 4.1; tests/test_affine_thesis.py): monotone for 0 < g < 1, precursor for
# -1 < g < 0, no convergence for g < -1. On this window both boundaries are smooth curves.
AFFINE = deep_update(
    THESIS_41,
    {
        "plant": {"r0": 3.0, "noise": 1.0e-13},  # per-point noise streams (far below the 1e-9 tolerance)
        "run": {"steps": 400, "tail": 100, "chunk": CHUNK},
        "grid": {"A_c": {"logspace": [-1.5, -0.7, 11]}, "K_c": {"linspace": [-10, -6, 6]}},
        "refine": {"factor": 4, "levels": 2},
    },
)


@pytest.fixture(scope="module")
def affine(tmp_path_factory):
    """The refined sweep and direct sweeps of its 4x and 16x grids."""
    path = tmp_path_factory.mktemp("refine") / "affine.h5"
    resolved = parse_config(AFFINE)
    summary = sweep_to_file(resolved, path)
    fine, direct = {}, {}
    for K in (4, 16):
        fine[K] = {k: fine_axis(v, K, k == "A_c") for k, v in resolved.cfg.axes().items()}
        direct[K] = sweep_to_arrays(resolved.problem(), Grid(fine[K], resolved.base), chunk=CHUNK)
    return resolved, path, summary, fine, direct


def test_refined_levels_equal_direct_fine_sweeps(affine):
    """Level-1 points equal a direct sweep of the 4x grid, level-2 points one of the 16x grid, bit
    for bit, noise included (each level's fine-grid ``_index``)."""
    resolved, path, summary, fine, direct = affine
    assert summary.refined_points > 0 and "Refined" in summary.text()
    with h5py.File(path, "r") as f:
        assert f["refined"].attrs["levels"] == 2 and f["refined"].attrs["factor"] == 4
        for level, K in ((1, 4), (2, 16)):
            g = f[f"refined/level{level}"]
            assert g.attrs["complete"] and g.attrs["factor"] == K and np.all(g["chunks_done"][()] == 1)
            F = g["fine_index"][()]
            for k in FIELDS:
                assert np.array_equal(direct[K][k][tuple(F.T)], g[k][()], equal_nan=True), (level, k)
            assert np.array_equal(g["A_c"][()], fine[K]["A_c"][F[:, 0]]) and np.array_equal(
                g["K_c"][()], fine[K]["K_c"][F[:, 1]]
            )
            rmap, fa = regime_map(path, level=level)
            assert rmap.shape == direct[K]["regime"].shape and np.array_equal(fa["A_c"], fine[K]["A_c"])
            assert np.array_equal(rmap[tuple(F.T)], direct[K]["regime"][tuple(F.T)])
    assert np.array_equal(regime_map(path)[0], rmap)  # default: the finest level
    sl, sa = regime_map(path, fixed={"K_c": 3})  # a slice at one coarse K_c value
    K_c = resolved.cfg.axes()["K_c"]
    assert (
        sl.shape == (len(fa["A_c"]), 1)
        and np.array_equal(sl[:, 0], rmap[:, 3 * 16])
        and np.array_equal(sa["K_c"], K_c[3:4])
    )


def test_two_levels_follow_the_analytic_boundaries_at_a_fraction_of_the_cost(affine):
    _, path, summary, fine, direct = affine
    rmap, _ = regime_map(path)
    A, K = np.meshgrid(fine[16]["A_c"], fine[16]["K_c"], indexing="ij")
    g = 1 + (4 + K) * A * 1.9
    sure = (np.abs(g) > 0.05) & (np.abs(g + 1) > 0.05)  # 400 steps: |g| -> 1 converges too slowly to tell
    for m in (direct[16]["regime"], rmap):  # the direct sweep and the refined map follow the analytic boundaries
        assert np.all(m[sure & (g > 0)] == 0) and np.all(m[sure & (g < 0) & (g > -1)] == 1)
        assert not np.any(np.isin(m[sure & (g < -1)], [0, 1]))
    assert np.array_equal(rmap, direct[16]["regime"])  # everywhere (smooth boundaries: nothing missed)
    # cost: coarse + level-1 + level-2 points against the 161 x 81 fine grid
    cost = (summary.points + summary.refined_points) / rmap.size
    assert summary.points == 66 and cost < 0.09, cost  # measured (66 + 983) / 13041 = 8.0%


def test_refinement_resumes_level_by_level(affine, tmp_path):
    """An interrupted refinement (level 2 half written, or level 2 not started) resumes with only
    what is missing and ends with the same file contents."""
    resolved, done, *_ = affine
    path = tmp_path / "r.h5"
    shutil.copy(done, path)
    with h5py.File(done, "r") as f:
        want = {lv: {k: f[f"refined/level{lv}/{k}"][()] for k in ("fine_index", *FIELDS)} for lv in (1, 2)}
    with h5py.File(path, "r+") as f:  # as if killed while writing level 2, after its first chunk
        g = f["refined/level2"]
        assert len(g["chunks_done"]) > 1
        g["chunks_done"][1:] = 0
        g["regime"][CHUNK:] = -1
        g.attrs["complete"] = False
        f.attrs["complete"] = False
    summary = sweep_to_file(resolved, path, resume=True)
    assert summary.chunks_computed == 0 and summary.refined_points == sum(len(w["regime"]) for w in want.values())
    with h5py.File(path, "r+") as f:
        for lv in (1, 2):
            for k, v in want[lv].items():
                assert np.array_equal(f[f"refined/level{lv}/{k}"][()], v, equal_nan=True), (lv, k)
        assert f.attrs["complete"]
        del f["refined/level2"]  # as if killed before level 2 was created
        f.attrs["complete"] = False
    sweep_to_file(resolved, path, resume=True)
    with h5py.File(path, "r") as f:
        assert np.array_equal(f["refined/level2/regime"][()], want[2]["regime"])


def test_rfpt_plot_regime_draws_the_finest_map(affine, tmp_path):
    from typer.testing import CliRunner

    from rfpt_jax import plot
    from rfpt_jax.cli.plot import app

    _, path, _, fine, direct = affine
    data = plot.load(path)
    assert data.refined == 2
    for level, shape in ((None, (161, 81)), (1, (41, 21)), (0, (11, 6))):
        ax = plot.regime_map(data, "A_c", "K_c", level=level).axes[0]
        assert ax.collections[0].get_array().shape == shape[::-1], level  # pcolormesh holds (y, x)
        assert ("refined" in ax.get_title()) == (level != 0)
    ax = plot.regime_map(data, "A_c", "K_c").axes[0]
    assert np.array_equal(ax.collections[0].get_array().T, direct[16]["regime"])
    assert ax.get_title() == "refined 16x (2 levels)"
    r = CliRunner().invoke(app, ["regime", str(path), "-o", str(tmp_path / "r.png")])
    assert r.exit_code == 0 and (tmp_path / "r.png").stat().st_size > 2000, r.output
    r = CliRunner().invoke(app, ["regime", str(path), "--level", "3", "-o", str(tmp_path / "r.png")])
    assert r.exit_code == 2 and "has 2 refinement level(s); --level 3" in r.output, r.output


def test_too_fine_a_refinement_is_one_line_naming_refine():
    from rfpt_jax.config.schema import ConfigError

    for refine, text in (
        ({"factor": 1024, "levels": 8}, "refine: factor^levels = 1024^8"),
        ({"factor": 4, "levels": 17}, "refine.levels"),
    ):
        with pytest.raises(ConfigError) as e:
            parse_config(deep_update(AFFINE, {"refine": refine}))
        assert len(str(e.value).splitlines()) == 1 and text in str(e.value), str(e.value)
