"""CF conventions of result files: long_name/units, regime flags, traces as xarray groups, open_dataset."""

import h5py
import numpy as np
import pytest
import xarray as xr

import rfpt_jax as rj
from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.config.schema import parse_config
from rfpt_jax.sweep.runner import sweep_to_file
from tests.helpers import THESIS_41, deep_update
from tests.small_files import tora_file


@pytest.fixture(scope="module")
def tora(tmp_path_factory):
    return tora_file(tmp_path_factory.mktemp("cf"))


def test_every_variable_of_a_tora_file_has_long_name(tora):
    ds = xr.open_dataset(tora, engine="h5netcdf")
    assert set(ds.data_vars) and set(ds.coords)
    for name in [*ds.data_vars, *ds.coords]:
        assert ds[name].attrs.get("long_name"), name
    # bookkeeping is not a variable; h5py still reads it
    assert "chunks_done" not in ds.variables and "chunk" not in ds.variables
    with h5py.File(tora) as f:
        assert f["chunks_done"][()].all() and f["chunks_done"].attrs["chunk_size"] > 0


def test_units_follow_the_plant_declarations(tora):
    ds = xr.open_dataset(tora, engine="h5netcdf")
    assert ds.Lam.attrs["units"] == "1/s"  # kinematic block Lambda
    assert ds.lyapunov.attrs["units"] == "1/s"  # closed loop: per second
    assert ds.control_rms.attrs["units"] == "N m"  # TORA inputs Q1, Q2 are torques
    # q2 [rad], q3 [m]: no single unit, the components are listed
    assert "units" not in ds.tracking_rms.attrs
    assert ds.tracking_rms.attrs["units_by_output"] == "q2: rad, q3: m"
    assert ds.response_error_rms.attrs["units_by_output"] == "q2: rad/s^2, q3: m/s^2"


def test_regime_flags(tora):
    ds = xr.open_dataset(tora, engine="h5netcdf")
    a = ds.regime.attrs
    assert a["flag_values"].dtype == np.int8
    assert list(a["flag_values"]) == [0, 1, 2, 3, 4, 5]
    assert a["flag_meanings"] == "monotone precursor periodic chaotic divergent spurious"
    assert a["flag_meanings"].split() == [REGIME_NAMES[i] for i in range(6)]
    assert "codes" in a  # the JSON codes stay for existing readers


def test_every_trace_group_opens_with_xarray(tora):
    with h5py.File(tora) as f:
        groups = sorted(f["traces"])
    assert groups == ["0", "1", "2"]
    for g in groups:
        tr = xr.open_dataset(tora, engine="h5netcdf", group=f"traces/{g}")
        assert tr.t.attrs["units"] == "s" and tr.sizes["t"] == 1000
        assert list(tr.output.values) == ["q2", "q3"] and list(tr.input.values) == ["Q1", "Q2"]
        assert tr.y.dims == ("t", "output") and tr.u_exerted.dims == ("t", "input")
        assert tr.A_c.dims == ("t",)  # the series A_c no longer collides with the root axis A_c
        assert tr.state.dims == ("t", "state_component") and tr.state_component.values[0] == "q1"
        for name in tr.data_vars:
            assert tr[name].attrs.get("long_name"), name
        assert tr.u_exerted.attrs["units"] == "N m"


def test_open_dataset_round_trips_a_sweep(tmp_path):
    raw = deep_update(
        THESIS_41, {"run": {"steps": 300, "tail": 50}, "grid": {"A_c": [0.05, 0.2, 2.0], "K_c": [-6.0, -4.0]}}
    )
    path = tmp_path / "a.h5"
    sweep_to_file(parse_config(raw), path)
    res = rj.load_result(path)
    ds = rj.open_dataset(path)
    assert list(ds.regime.dims) == list(res.axes)
    for k, v in res.axes.items():
        np.testing.assert_array_equal(ds[k].values, v)
    for k, v in res.data.items():
        np.testing.assert_array_equal(ds[k].values, v)
    names = np.vectorize(res.codes.get)(res.data["regime"])
    np.testing.assert_array_equal(ds.regime_name.values, names)
    assert ds.attrs["config_hash"] == res.attrs["config_hash"] and ds.attrs["refinement_levels"] == 0
    assert ds.r_final.attrs["units"] == "1" and ds.lyapunov.attrs["units"] == "1"  # the map is dimensionless


def test_open_dataset_reads_refinement_levels(tmp_path):
    raw = deep_update(
        THESIS_41,
        {"run": {"steps": 300, "tail": 50}, "grid": {"A_c": {"linspace": [0.05, 2.0, 6]}}, "refine": {"factor": 2}},
    )
    path = tmp_path / "r.h5"
    sweep_to_file(parse_config(raw), path)
    ds = rj.open_dataset(path)
    assert ds.attrs["refinement_levels"] == 1
    fine = rj.open_dataset(path, level=1)
    assert fine.sizes["A_c"] == 2 * 5 + 1 and set(np.unique(fine.regime_name.values)) <= set(REGIME_NAMES.values())


def test_old_trace_groups_still_read(tmp_path):
    path = tmp_path / "old.h5"
    with h5py.File(path, "w") as f:  # a trace written before dimension scales
        g = f.create_group("traces/0")
        f["traces"].attrs.update(outputs='["q"]', inputs='["F"]')
        g["t"] = np.linspace(0, 1, 11)
        g["y"] = np.zeros((11, 1))
        g["A_c"] = np.ones(11)
    tr = rj.open_dataset(path, group="traces/0")
    assert tr.y.dims == ("t", "output") and tr.A_c.dims == ("t",)


def test_result_repr_is_concise(tora):
    text = repr(rj.load_result(tora))
    assert len(text) < 600 and "A_c[3]" in text and "complete" in text


def test_units_names_and_orders_come_from_the_adapter():
    from rfpt_jax.io import cf
    from rfpt_jax.plants.base import adapt
    from rfpt_jax.plants.registry import get_plant_module

    def model(name):
        module = get_plant_module(name)
        return adapt(module.build(module.Config())[0], 1e-3)

    plane = model("aeroplane")  # outputs u, w [m/s] with response orders (2, 1): u'' and w'
    units = cf.plant_units(plane)
    assert units.output_names == ("u", "w") and units.input_names == ("elevator", "throttle")
    assert units.responses == ("m/s/s^2", "m/s/s") and units.inputs == ("rad", "1")
    assert plane.state_names == tuple(f"x{i}" for i in range(9))  # no coordinate names
    tora = model("tora")  # a mechanical plant: its coordinates and their rates
    assert tora.state_names == ("q1", "q2", "q3", "q1_dot", "q2_dot", "q3_dot")
    affine = get_plant_module("affine")
    m = cf.map_units(affine.build(affine.Config(M=[[1.0, 0.0], [0.0, 1.0]]))[0])
    assert m.responses == ("1", "1") and m.time is None  # the open-loop map: dimensionless, per step
