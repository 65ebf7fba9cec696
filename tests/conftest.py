"""Test setup: float64 (rfpt_jax enables it on import) and two CPU devices so sharding is exercised."""

import os

os.environ.setdefault("XLA_FLAGS", "--xla_force_host_platform_device_count=2")
os.environ.setdefault("RFPT_JAX_CACHE", "off")  # in-process CLI calls: no persistent cache (hermetic)

import jax  # noqa: E402

import rfpt_jax  # noqa: E402,F401  (enables x64)

assert jax.config.jax_enable_x64
