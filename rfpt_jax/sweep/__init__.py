"""Sweeps: the chunked and sharded driver over devices, the runner that writes a result file
from a :class:`~rfpt_jax.config.plan.SweepPlan`, the in-memory sweep, continuation (orbit
diagrams), boundary refinement and closed-loop traces.

Imports the engine, io and config layers; used by the CLI, notebooks and the explorer.
"""
