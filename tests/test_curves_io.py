"""The ``curves`` group of result files: curves, special points and cascades written and read
back exactly, CF labels, deterministic bytes, resume by request, files without a grid, info."""

import hashlib
import math

import h5py
import numpy as np
import pytest

import rfpt_jax as rj
from rfpt_jax.config.schema import parse_config
from rfpt_jax.io.curves import finished_requests, write_request
from rfpt_jax.sweep.runner import sweep_to_file
from tests.hand_curves import (
    LOGISTIC_ACCUMULATION,
    LOGISTIC_FLIPS,
    gridless_file,
    henon_fixed_point,
    henon_flip_curve,
    logistic_cascade,
    logistic_fixed_points,
)
from tests.helpers import THESIS_41, cli, deep_update


@pytest.fixture(scope="module")
def grid_file(tmp_path_factory):
    """A tiny thesis-4.1 sweep (two points) with the logistic branch added as request 0."""
    path = tmp_path_factory.mktemp("curves") / "grid.h5"
    raw = deep_update(THESIS_41, {"run": {"steps": 200, "tail": 50}, "grid": {"A_c": [0.2, 0.4]}})
    sweep_to_file(parse_config(raw), path)
    before = rj.load_result(path)
    with h5py.File(path, "r+") as f:
        write_request(f, 0, [logistic_fixed_points()])
    return path, before


def test_a_file_without_curves_has_empty_lists(grid_file):
    _, before = grid_file  # read before the curves were added
    assert before.curves == [] and before.special_points == [] and before.cascades == []


def test_curves_read_back_exactly_beside_an_unchanged_grid(grid_file):
    path, before = grid_file
    res = rj.load_result(path)
    assert res.axes.keys() == before.axes.keys() and res.data.keys() == before.data.keys()
    for k, v in before.data.items():
        np.testing.assert_array_equal(res.data[k], v)
    (c,) = res.curves
    r = c.params["r"]
    np.testing.assert_array_equal(c.x[:, 0], 1 - 1 / r)  # x* = 1 - 1/r, bit for bit
    np.testing.assert_array_equal(c.multipliers[:, 0], (2 - r).astype(complex))
    np.testing.assert_array_equal(c.stable, (r > 1) & (r < 3))  # stable for 1 < r < 3
    assert c.type == "fixed_points" and c.along == ("r",) and c.ends == ("bounds", "bounds") and c.request == 0
    (pd,) = res.special_points
    assert pd["label"] == "PD" and pd["r"] == 3.0 and pd["period"] == 1 and pd["coefficient"] == -4.0
    assert pd["multipliers"].tolist() == [-1 + 0j] and pd["x"].tolist() == [2 / 3] and pd["smooth"] is True
    assert pd["one_sided"] is None and pd["curve"] == 0 and c.params["r"][pd["index"]] == pytest.approx(3.0, abs=0.03)
    assert c.special[0].as_dict().keys() == pd.keys()


def test_gridless_file_holds_two_parameter_curves_and_cascades(tmp_path):
    res = rj.load_result(gridless_file(tmp_path / "c.h5"))
    assert res.axes == {} and res.data == {} and res.complete
    branch, flip, *cascade = res.curves
    assert len(cascade) == 4 and len(res.cascades) == 1
    a, b = flip.params["a"], flip.params["b"]
    np.testing.assert_allclose(a, 0.75 * (1 - b) ** 2, rtol=0, atol=1e-15)  # the Henon flip curve
    x = flip.x[:, 0]
    np.testing.assert_allclose(a * x**2 + (1 - b) * x, 1.0, rtol=1e-13)  # its fixed point
    assert x[10] == henon_fixed_point(a[10], b[10])
    np.testing.assert_array_equal(flip.multipliers[:, 1], -b)  # det DF = -b: multipliers -1, -b
    assert flip.along == ("b", "a") and flip.fixed == {"c": 0.5} and flip.ends == ("bounds", "max_steps")
    (c,) = res.cascades
    np.testing.assert_array_equal(c.flips, LOGISTIC_FLIPS)
    assert c.flips[1] == 1 + math.sqrt(6) and c.accumulation == LOGISTIC_ACCUMULATION
    np.testing.assert_allclose(c.deltas, [4.7514462, 4.6562510], rtol=1e-7)  # (a_k+1 - a_k)/(a_k+2 - a_k+1)
    assert [br.period for br in c.branches] == [1, 2, 4, 8] and c.branches[0] is res.curves[2]
    # special points: the global curve index, the flips at the branch ends
    assert [p["curve"] for p in res.special_points] == [0, 2, 3, 4, 5]
    assert [p["r"] for p in res.special_points[1:]] == LOGISTIC_FLIPS.tolist()
    assert [p["period"] for p in res.special_points[1:]] == [1, 2, 4, 8]
    assert [p["coefficient"] for p in res.special_points] == [-4.0, None, None, None, None]
    assert "curves: 6, special points: 5" in repr(res)


def test_non_smooth_points_keep_their_one_sided_derivatives(tmp_path):
    branch = logistic_fixed_points()
    pd = branch.special[0]
    rough = type(pd)(
        **{**pd.__dict__, "smooth": False, "coefficient": None, "one_sided": {"left": -1.0, "right": -3.0}}
    )
    res = rj.load_result(gridless_file(tmp_path / "c.h5", [[type(branch)(**{**branch.__dict__, "special": (rough,)})]]))
    (p,) = res.special_points
    assert p["smooth"] is False and p["coefficient"] is None and p["one_sided"] == {"left": -1.0, "right": -3.0}


def test_writing_is_deterministic(tmp_path):
    digests = {hashlib.sha256(gridless_file(tmp_path / f"{i}.h5").read_bytes()).hexdigest() for i in range(2)}
    assert len(digests) == 1


def test_every_curve_dataset_is_cf_labelled(tmp_path):
    config = "name: t\nplant: {name: affine}\n"  # the affine map: r (and x) dimensionless
    path = gridless_file(tmp_path / "c.h5", [[logistic_fixed_points()], logistic_cascade()], config=config)
    with h5py.File(path) as f:
        names = []
        f["curves"].visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        for n in names:
            assert f["curves"][n].attrs.get("long_name"), n
        g = f["curves/0/curve_0"]
        assert g["x"].attrs["units"] == "1" and g["multipliers_real"].attrs["units"] == "1"
        assert list(g["stable"].attrs["flag_values"]) == [0, 1]
        assert [d.label or next(iter(d.keys()), None) for d in g["x"].dims] == ["step", "component"]


def test_resume_keeps_finished_requests_and_skips_an_unfinished_one(tmp_path):
    path = gridless_file(tmp_path / "c.h5")
    with h5py.File(path, "r+") as f:
        f["curves/1"].attrs["complete"] = False  # a writer killed inside request 1
        assert finished_requests(f) == {0, 2}
    res = rj.load_result(path)
    assert [c.type for c in res.curves] == ["fixed_points"] * 5  # request 1 (the PD curve) left out
    with h5py.File(path, "r+") as f:
        write_request(f, 1, [henon_flip_curve()])  # the resumed sweep rewrites it
        assert finished_requests(f) == {0, 1, 2}
    assert [c.type for c in rj.load_result(path).curves] == ["fixed_points", "PD", *["fixed_points"] * 4]


def test_info_lists_curves_and_special_points(tmp_path, grid_file):
    path = gridless_file(tmp_path / "c.h5")
    p = cli("info", path, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    out = p.stdout
    assert "grid: none (curves only)" in out
    assert "curve 1: PD, period 1, request 1: b -0.4 to 0.4, a 0.27 to 1.47; 21 steps (0 stable)" in out
    assert "PD (period 1, curve 0): r = 3; coefficient -4" in out
    assert "cascade along r: flips 3, 3.449489743, 3.54409036, 3.564407266" in out
    p = cli("info", grid_file[0], cwd=tmp_path)
    assert p.returncode == 0 and "regimes:" in p.stdout and "curves: 1; special points: 1" in p.stdout
