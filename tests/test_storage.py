"""HDF5 layout (public interface) and the flat-range hyperslab writer."""

import json

import h5py
import numpy as np
import xarray as xr
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from rfpt_jax.config.schema import parse_config
from rfpt_jax.io.storage import flat_range_slices
from rfpt_jax.sweep.runner import sweep_to_file
from tests.helpers import THESIS_41, deep_update


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(1, 5), min_size=1, max_size=4), st.data())
def test_flat_range_slices_cover_exactly(shape, data):
    size = int(np.prod(shape))
    start = data.draw(st.integers(0, size - 1))
    stop = data.draw(st.integers(start + 1, size))
    target = np.full(shape, -1)
    values = np.arange(start, stop)
    blocks = list(flat_range_slices(start, stop, tuple(shape)))
    assert len(blocks) <= 2 * len(shape) + 1
    for idx, off, blk in blocks:
        n = int(np.prod(blk))
        assert target[idx].shape == blk
        target[idx] = values[off : off + n].reshape(blk)
    flat = target.reshape(-1)
    np.testing.assert_array_equal(flat[start:stop], values)
    assert np.all(np.delete(flat, np.arange(start, stop)) == -1)


def test_result_file_layout(tmp_path):
    raw = deep_update(
        THESIS_41,
        {
            "run": {"steps": 200, "tail": 50, "store_tail": True, "chunk": 10},
            "grid": {"A_c": {"logspace": [-1, 0.3, 7]}, "K_c": [-8.0, -6.0], "Lam": [0.5, 0.9, 1.2]},
        },
    )
    resolved = parse_config(raw, name="layout")
    out = tmp_path / "layout.h5"
    summary = sweep_to_file(resolved, out)
    assert summary.points == 42 and sum(summary.counts.values()) == 42
    with h5py.File(out, "r") as f:
        assert list(f["A_c"][()]) == list(np.logspace(-1, 0.3, 7))
        assert list(f["K_c"][()]) == [-8.0, -6.0]
        for name in ("regime", "lyapunov", "period", "r_final", "converge_error", "diverged_at"):
            assert f[name].shape == (7, 2, 3), name
            assert [d.label or list(d.keys())[0] for d in f[name].dims] == ["A_c", "K_c", "Lam"]
        assert f["regime"].dtype == np.int8 and f["lyapunov"].dtype == np.float64
        assert f["tail"].shape == (7, 2, 3, 50, 1) and f["tail"].dtype == np.float32
        assert json.loads(f["regime"].attrs["codes"]) == {
            "0": "monotone",
            "1": "precursor",
            "2": "periodic",
            "3": "chaotic",
            "4": "divergent",
            "5": "spurious",
        }
        cfg = yaml.safe_load(f.attrs["config"])
        assert cfg["controller"]["variant"] == "siso" and cfg["run"]["steps"] == 200
        assert bool(f.attrs["complete"]) and f.attrs["dtype"] == "float64"
        assert f.attrs["jax_version"] and f.attrs["rfpt_jax_version"] and f.attrs["created"]
        assert np.all(f["chunks_done"][()] == 1)
        assert np.all(f["regime"][()] >= 0)
        # regime at (A_c index, K_c index, Lam index) matches the analytic slope at one point
        A, K, Lam = f["A_c"][0], f["K_c"][1], f["Lam"][1]
    g = 1 + (4 + K) * A * (1 + Lam)
    assert 0 < g < 1
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds["regime"].dims == ("A_c", "K_c", "Lam")
    assert ds["tail"].dims == ("A_c", "K_c", "Lam", "tail_step", "r_dim")
    assert int(ds["regime"].sel(A_c=A, K_c=K, Lam=Lam)) == 0
    ds.close()
