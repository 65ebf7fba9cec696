"""The NumPy reference loop of ``benchmarks/bench_springs.py`` against the engine (2-DoF springs,
thesis 3.1.1): same dynamics (3.2), inverse model (3.3), PID block (3.4), MIMO map (2.3), voting."""

import sys

import numpy as np
import pytest

from tests.cl_helpers import REPO

sys.path.insert(0, str(REPO / "benchmarks"))
import bench_springs  # noqa: E402
from _closedloop import setup  # noqa: E402

from rfpt_jax.sweep.driver import Grid, sweep_to_arrays  # noqa: E402

A_THESIS = 10**-6.5


@pytest.fixture(scope="module")
def both():
    A, Lam = np.array([1e-8, 1e-7, A_THESIS]), np.array([4.0, 8.0])
    res, lean, grid, table, flat_A, flat_L = setup("springs2dof.yaml", 300, A, Lam, transient=0.1)
    out = sweep_to_arrays(lean, grid, chunk=grid.size)
    base, vg, q0, bound = bench_springs.loop_inputs(res, lean)
    tr, frozen = bench_springs.numpy_loop(base, flat_A, flat_L, table, lean.transient, vg, q0, bound)
    # the same sweep with every A_c one ulp larger: how far rounding alone moves a point
    ulp = sweep_to_arrays(lean, Grid({"A_c": np.nextafter(A, 1.0), "Lam": Lam}, grid.base), chunk=grid.size)
    return (
        flat_A,
        out["tracking_rms"].reshape(-1, 2),
        out["frozen"].reshape(-1),
        tr.T,
        frozen,
        ulp["tracking_rms"].reshape(-1, 2),
    )


def test_numpy_reference_matches_engine(both):
    flat_A, jax_tr, jax_frozen, np_tr, np_frozen, ulp_tr = both
    assert np.array_equal(jax_frozen, np_frozen) and jax_frozen.sum() == 1  # A_c = 1e-8, Lam = 4 diverges
    rel = np.max(np.abs(jax_tr - np_tr) / np.abs(np_tr), axis=1)
    smooth = flat_A < A_THESIS
    assert np.all(rel[smooth] < 1e-12), rel  # measured <= 6e-15 (diverged point: until it froze)
    # thesis A_c: the loop is chaotic (the engines agree bit for bit over the first 40 cycles, then
    # rounding differences grow); the difference is of the size a 1-ulp change of A_c alone makes
    sens = np.max(np.abs(ulp_tr - jax_tr) / np.abs(jax_tr), axis=1)
    assert np.all(rel[~smooth] < 1e-3) and np.all(rel[~smooth] < 100 * sens[~smooth]), (rel, sens)  # measured 21x, 0.9x
