"""Test setup: float64 (rfpt_jax enables it on import) and two CPU devices so sharding is exercised.

The persistent compilation cache: unless ``RFPT_JAX_CACHE`` is set, one fresh cache directory per
test run, shared by the xdist workers and every CLI subprocess (the environment is inherited),
and by the sweeps inside the test processes, so a program compiled by one test is read by the
next (the same program, the same bits; the cache's own tests set their directories). It is
deleted when the run ends.
"""

import os
import shutil
import tempfile

os.environ.setdefault("XLA_FLAGS", "--xla_force_host_platform_device_count=2")
_CACHE = None
if "RFPT_JAX_CACHE" not in os.environ:  # the controller process (workers inherit the variable)
    _CACHE = tempfile.mkdtemp(prefix="rfpt-jax-test-cache-")
    os.environ["RFPT_JAX_CACHE"] = _CACHE

import jax  # noqa: E402

import rfpt_jax  # noqa: E402,F401  (enables x64)
from rfpt_jax.sweep.driver import enable_compilation_cache  # noqa: E402

assert jax.config.jax_enable_x64
enable_compilation_cache()  # also for the sweeps run inside the test processes


def pytest_unconfigure(config):
    if _CACHE is not None:
        shutil.rmtree(_CACHE, ignore_errors=True)
