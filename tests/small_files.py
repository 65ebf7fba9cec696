"""Small result files for the file, CLI and figure tests (TORA with traces, affine maps)."""

from rfpt_jax.sweep.runner import sweep_to_file
from tests.cl_helpers import resolved

#: TORA (thesis 4.1.1) on a 3 x 2 x 1 x 2 x 2 grid, 1 s of simulated time, the three traces of the config
TORA_SMALL = (
    "grid.A_c={logspace: [-7, -3, 3]}",
    "grid.Lam=[10.0]",
    "simulation.duration=1.0",
    "simulation.transient=0.5",
)


def tora_file(directory):
    path = directory / "tora.h5"
    sweep_to_file(resolved("configs/tora.yaml", *TORA_SMALL), path, force=True)
    return path
