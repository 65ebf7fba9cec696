"""The shipped configs and examples as an installed package has them: ``rfpt-sweep list`` and
``init``, the "did you mean" line of a missing config, the resource lookup, the wheel's contents
and the citation metadata."""

import math
import re
import subprocess
import sys
import zipfile
from importlib import metadata, resources
from pathlib import Path

import numpy as np
import pytest
import yaml

from rfpt_jax.cli.sweep import main
from rfpt_jax.shipped import FOLDERS, shipped_configs
from tests.helpers import cli, one_error_line

REPO = Path(__file__).resolve().parents[1]
REINSTALL = "the shipped configs are not installed: reinstall with pip install -e '.[dev]'"


def repo_configs() -> dict[str, Path]:
    """Every config file of the repository's configs/ and examples/, by stem."""
    return {p.stem: p for folder in FOLDERS for p in sorted((REPO / folder).glob("*.yaml"))}


def run(capsys, *argv):
    with pytest.raises(SystemExit) as e:
        main([str(a) for a in argv])
    out = capsys.readouterr()
    return e.value.code or 0, out.out, out.err


def test_the_installed_package_finds_every_config_and_example_through_importlib_resources():
    for folder in FOLDERS:
        try:
            root = resources.files(f"rfpt_jax.shipped.{folder}")
        except ModuleNotFoundError:
            pytest.fail(REINSTALL)
        installed = {e.name: e.read_bytes() for e in root.iterdir() if e.is_file() and not e.name.endswith(".pyc")}
        in_repo = {p.name: p.read_bytes() for p in (REPO / folder).iterdir() if p.is_file()}
        assert installed == in_repo, (folder, REINSTALL)  # the same files: one copy in the repository


def test_shipped_names_are_unique_and_their_grids_are_those_the_sweep_resolves():
    from rfpt_jax.config.schema import load_config

    stems = [p.stem for folder in FOLDERS for p in (REPO / folder).glob("*.yaml")]
    assert len(stems) == len(set(stems)), "two shipped configs share a name"
    configs = shipped_configs()
    assert set(configs) == set(repo_configs())
    for name, path in repo_configs().items():
        plan = load_config(path)
        assert configs[name].axes == tuple((k, len(v)) for k, v in plan.axes.items()), name
        assert configs[name].output == str(plan.output), name  # relative to where the sweep runs
        modules = configs[name].files[1:]
        assert all((path.parent / m).is_file() for m in modules), name


def test_list_shows_each_shipped_config_on_one_line_with_plant_section_and_grid(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    lines = out.splitlines()
    start = lines.index("Shipped configs (rfpt-sweep init NAME [DIR] writes one to edit and run):")
    rows = {line.split()[0]: line for line in lines[start + 1 :]}
    assert set(rows) == set(repo_configs())
    # the README's sizes: the section 4.1 sweep is 301 x 19, TORA 1056 points
    assert re.search(r"^  affine +affine +thesis 4\.1 +5719 points: A_c 301 x K_c 19$", rows["affine"])
    assert "thesis 4.1.1 / 5.1.3" in rows["tora"] and "1056 points" in rows["tora"]
    assert "plant module duffing.py" in rows["duffing"] and "example" in rows["duffing"]
    for name, path in repo_configs().items():
        raw = yaml.safe_load(path.read_text())
        size = math.prod(
            len(v) if isinstance(v, list) else next(iter(v.values()))[2] for v in (raw.get("grid") or {}).values()
        )
        assert f" {size} point" in rows[name], rows[name]


def test_init_writes_the_config_and_the_copy_runs_where_it_was_written(tmp_path):
    p = cli("init", "affine", "edit", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    written = tmp_path / "edit" / "affine.yaml"
    assert written.read_bytes() == (REPO / "configs/affine.yaml").read_bytes()
    assert p.stdout.splitlines()[0] == "wrote edit/affine.yaml"
    assert "rfpt-sweep edit/affine.yaml" in p.stdout and "sweeps/affine.h5" in p.stdout
    # G'(r*) = 1 - 3.8 A_c at K_c = -6 (thesis 4.1): A_c = 0.1 converges monotonically (0.62),
    # A_c = 0.4 with alternating sign (-0.52)
    p = cli("edit/affine.yaml", "-q", "--set", "grid.A_c=[0.1, 0.4]", "--set", "grid.K_c=[-6.0]", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    import rfpt_jax as rj

    regime = rj.load_result(tmp_path / "sweeps/affine.h5", fields=["regime"]).data["regime"]
    np.testing.assert_array_equal(regime.ravel(), [rj.Regime.MONOTONE, rj.Regime.PRECURSOR])


def test_init_of_an_example_brings_its_plant_module_and_the_config_loads_from_there(tmp_path, capsys):
    from rfpt_jax.config.schema import load_config

    code, out, _ = run(capsys, "init", "duffing", tmp_path / "mine")
    assert code == 0
    assert out.splitlines()[:2] == [f"wrote {tmp_path}/mine/duffing.yaml", f"wrote {tmp_path}/mine/duffing.py"]
    assert (tmp_path / "mine/duffing.py").read_bytes() == (REPO / "examples/duffing.py").read_bytes()
    plan = load_config(tmp_path / "mine/duffing.yaml")  # module: ./duffing.py, beside the copy
    assert plan.config.plant["module"] == "./duffing.py" and {k: len(v) for k, v in plan.axes.items()} == {
        "A_c": 9,
        "k3": 3,
    }


def test_init_refuses_to_overwrite_writes_nothing_then_overwrites_with_force(tmp_path, capsys):
    assert run(capsys, "init", "duffing", tmp_path)[0] == 0
    (tmp_path / "duffing.py").write_text("# edited\n")
    (tmp_path / "duffing.yaml").unlink()
    code, _, err = run(capsys, "init", "duffing", tmp_path)
    assert code == 2 and err.count("\n") == 1
    assert f"{tmp_path}/duffing.py exists: not overwritten (add --force)" in err
    assert not (tmp_path / "duffing.yaml").exists() and (tmp_path / "duffing.py").read_text() == "# edited\n"
    assert run(capsys, "init", "duffing", tmp_path, "--force")[0] == 0
    assert (tmp_path / "duffing.py").read_bytes() == (REPO / "examples/duffing.py").read_bytes()


def test_init_of_an_unknown_name_or_into_a_file_is_one_line_exit_2(tmp_path):
    p = cli("init", "toraa", cwd=tmp_path)
    one_error_line(p, "unknown shipped config 'toraa'", "did you mean 'tora'?", *repo_configs())
    (tmp_path / "afile").write_text("")
    one_error_line(cli("init", "affine", "afile", cwd=tmp_path), "'afile' is not a directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_a_missing_config_that_names_a_shipped_one_says_how_to_get_it(tmp_path):
    one_error_line(
        cli("configs/tora.yaml", cwd=tmp_path),
        "'configs/tora.yaml' does not exist",
        "did you mean `rfpt-sweep init tora`",
    )
    p = cli("nosuch.yaml", cwd=tmp_path)
    one_error_line(p, "'nosuch.yaml' does not exist")
    assert "did you mean" not in p.stderr


def test_citation_metadata_is_cff_1_2_and_names_the_software_version_and_the_thesis():
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0"
    assert {"cff-version", "message", "title", "authors"} <= set(cff)  # required by the CFF 1.2.0 schema
    assert all(isinstance(a, dict) and ("name" in a or "family-names" in a) for a in cff["authors"])
    version = re.search(r'^version = "(.+)"$', (REPO / "pyproject.toml").read_text(), re.M).group(1)
    assert str(cff["version"]) == version == metadata.version("rfpt-jax")
    (thesis,) = [r for r in cff["references"] if r["type"] == "thesis"]
    assert {"title", "authors"} <= set(thesis) and thesis["institution"]["name"] == "Óbuda University"
    index = (REPO / "docs/index.md").read_text(encoding="utf-8")
    assert thesis["title"] in index and f"version = {{{version}}}" in index and "CITATION.cff" in index


@pytest.mark.slow
def test_the_built_wheel_holds_every_shipped_config_and_example(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "build", "--outdir", str(tmp_path), str(REPO)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder in FOLDERS:
        for path in (REPO / folder).iterdir():
            if path.is_file() and path.suffix != ".pyc":
                assert f"rfpt_jax/shipped/{folder}/{path.name}" in names, path
    assert "rfpt_jax/py.typed" in names and "rfpt_jax/shipped/__init__.py" in names
