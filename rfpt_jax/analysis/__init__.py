"""Analysis of orbits: regime classification (the regime codes of the file format), the fused
orbit diagnostics (0-1 test, spectrum, convergence rate), the float32 trust rule and the
refinement algorithm (boundaries, cells, level maps).

:mod:`~rfpt_jax.analysis.classify`, :mod:`~rfpt_jax.analysis.precision` and
:mod:`~rfpt_jax.analysis.refinement` use NumPy only (readers and plots import them without JAX);
:mod:`~rfpt_jax.analysis.diagnostics` are JAX accumulators.
"""
