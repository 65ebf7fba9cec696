"""The engine: one grid point, rolled with ``lax.scan``.

* :mod:`~rfpt_jax.engine.orbit`: generic orbit rollout of a map with fused diagnostics
  (transient, tail, tangent for the Lyapunov exponent).
* :mod:`~rfpt_jax.engine.iteration`: the open-loop RFPT iteration on a response map (thesis 4.1, 4.2).
* :mod:`~rfpt_jax.engine.closedloop`: closed-loop RFPT control of a plant (chapters 4 and 6), in
  parts: integrators, kinematic block, adaptation (tuning, voting), accumulators, the loop.
* :mod:`~rfpt_jax.engine.tangent`: tangent renormalisation and divergence freezing, shared by both.

A *problem* (``MapIteration``, ``ClosedLoop``) is a frozen, hashable structure with
``point(params) -> dict``; the sweep layer vmaps it over grids. Imports controllers, plants, analysis.
"""
