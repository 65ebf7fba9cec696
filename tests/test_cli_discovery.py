"""rfpt-sweep list / info / --dry-run / --version / --help as a new user sees them."""

import re
import subprocess
import sys

import pytest

from rfpt_jax.cli.sweep import main
from tests.cl_helpers import REPO
from tests.small_files import tora_file


def run(capsys, *argv):
    with pytest.raises(SystemExit) as e:
        main(list(argv))
    out = capsys.readouterr()
    return e.value.code or 0, out.out, out.err


@pytest.fixture(scope="module")
def tora(tmp_path_factory):
    return tora_file(tmp_path_factory.mktemp("cli"))


def test_list_names_plants_with_sections_loops_parameters_and_every_option(capsys):
    from rfpt_jax.controllers.kinematics import FORMS
    from rfpt_jax.controllers.maps import MAPS
    from rfpt_jax.controllers.sigmoids import SIGMOIDS
    from rfpt_jax.controllers.tuning import RULES
    from rfpt_jax.plants.registry import PLANTS

    code, out, _ = run(capsys, "list")
    assert code == 0
    lines = out.splitlines()
    for name in PLANTS:
        assert any(line.split()[:1] == [name] for line in lines), name
    assert "  tora              thesis 4.1.1, 5.1.3; closed loop" in lines
    assert any(line.startswith("  affine") and "open loop" in line for line in lines)
    assert "      m = 20 [kg]  dial mass" in lines  # a parameter with its default and units
    for section, names in (
        ("Map variants", MAPS),
        ("Sigmoids", SIGMOIDS),
        ("Tuning rules", RULES),
        ("Kinematic forms", FORMS),
    ):
        start = next(i for i, line in enumerate(lines) if line.startswith(section))
        listed = {line.split()[0] for line in lines[start + 1 : start + 1 + len(names)]}
        assert listed == set(names), section
    assert "``" not in out and not re.search(r"\([a-z]* ?[A-Z]\d+", out)


def test_info_describes_a_file(capsys, tora):
    code, out, _ = run(capsys, "info", str(tora))
    assert code == 0
    assert "grid: A_c[3] x v_plus[2] x Lam[1] x K_c[2] x B_c[2] = 24 points" in out
    assert "completeness: complete; 1 of 1 chunks" in out
    assert "regimes: monotone " in out and "divergent " in out
    assert "versions: rfpt-jax " in out and ", jax " in out
    assert "created: 20" in out and "wall time: " in out and " s" in out
    assert "traces: 3" in out and "config:" in out and "name: tora" in out


def test_info_of_a_missing_file_is_one_line(capsys, tmp_path):
    code, _, err = run(capsys, "info", str(tmp_path / "none.h5"))
    assert code == 2 and err.count("\n") == 1 and "does not exist" in err


def test_dry_run_reports_and_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out_file = tmp_path / "never.h5"
    code, out, _ = run(
        capsys,
        str(REPO / "configs/affine.yaml"),
        "--dry-run",
        "-o",
        str(out_file),
        "--set",
        "grid.A_c={linspace: [0.05, 2.0, 7]}",
        "--set",
        "run.steps=200",
        "--set",
        "run.tail=100",
    )
    assert code == 0
    assert "points: 133 (A_c[7] x K_c[19])" in out
    assert "chunks: 1 of 133 points" in out
    assert "steps per point: 200" in out
    assert "estimated file size: " in out and "estimated time: " in out and "probe: " in out
    assert list(tmp_path.iterdir()) == []  # no result file, no sweeps/ folder


def test_version_on_every_command(capsys):
    for argv in (
        ["--version"],
        ["list", "--version"],
        ["info", "--version"],
        ["merge", "--version"],
        ["init", "--version"],
    ):
        code, out, _ = run(capsys, *argv)
        assert code == 0 and out.startswith("rfpt-sweep "), argv


def test_help_is_plain_text(capsys):
    for argv in (["--help"], ["list", "--help"], ["info", "--help"], ["merge", "--help"], ["init", "--help"]):
        code, out, _ = run(capsys, *argv)
        assert code == 0 and "Usage:" in out
        assert "``" not in out and "<bool>" not in out and "\u256d" not in out, argv  # no reST, no boxes


def test_shell_completion_is_offered(capsys):
    _, out, _ = run(capsys, "--help")
    assert "--install-completion" in out and "--show-completion" in out


def test_a_config_named_like_a_command_is_given_as_a_path(tmp_path):
    (tmp_path / "list").write_text("plant: {name: nonexistent}\n")
    r = subprocess.run(
        [sys.executable, "-m", "rfpt_jax.cli.sweep", "./list", "--dry-run"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "nonexistent" in r.stderr  # read as a config, not the list command


def test_info_of_an_incomplete_file(capsys, tora, tmp_path):
    import shutil

    import h5py

    path = tmp_path / "part.h5"
    shutil.copy(tora, path)
    with h5py.File(path, "r+") as f:  # as a killed sweep leaves it
        f["chunks_done"][0] = 0
        f["regime"][0] = -1
        f.attrs["complete"] = False
    code, out, _ = run(capsys, "info", str(path))
    assert code == 0 and "completeness: INCOMPLETE" in out and "0 of 1 chunks" in out and "missing 8" in out
