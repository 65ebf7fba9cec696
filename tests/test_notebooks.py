"""The notebooks (jupytext percent .py sources in notebooks/) run top to bottom on tiny grids.

Each is converted to .ipynb in a temporary folder with jupytext and executed by nbmake
(``pytest --nbmake``) in a subprocess with ``RFPT_TINY=1``, as CI runs them: two by default,
every one with ``-m slow`` (``.ci/run`` runs both sets).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.py"))
#: run by default (a bifurcation diagram and a closed loop); the others with ``-m slow`` (CI runs both)
DEFAULT = ("01_affine_fixed_point", "04_tora_precursor")


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 3 and {p.stem for p in NOTEBOOKS} >= set(DEFAULT)


@pytest.mark.parametrize(
    "source",
    [pytest.param(p, marks=() if p.stem in DEFAULT else pytest.mark.slow) for p in NOTEBOOKS],
    ids=[p.stem for p in NOTEBOOKS],
)
def test_notebook_runs_tiny(source, tmp_path):
    nb = tmp_path / f"{source.stem}.ipynb"
    subprocess.run(
        [sys.executable, "-m", "jupytext", "--quiet", "--to", "ipynb", "-o", str(nb), str(source)],
        check=True,
        capture_output=True,
        timeout=120,
    )
    # the tiny runs are dominated by XLA compile time; without its optimisation passes the
    # closed-loop notebooks compile 20-35 % faster (results are not asserted here)
    env = {**os.environ, "RFPT_TINY": "1", "MPLBACKEND": "Agg", "JAX_DISABLE_MOST_OPTIMIZATIONS": "1"}
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider", "--nbmake-timeout=600", str(nb)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]
