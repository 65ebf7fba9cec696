"""Sweep configs: the YAML schema (pydantic models), errors that name the field and its YAML line,
and resolution, once, into an immutable plan.

* :mod:`~rfpt_jax.config.schema`: the top-level sections, ``load_config`` / ``parse_config`` and
  the resolution of a validated config into a plan.
* :mod:`~rfpt_jax.config.errors`: :class:`~rfpt_jax.config.errors.ConfigError` and the YAML lines.
* :mod:`~rfpt_jax.config.plan`: :class:`~rfpt_jax.config.plan.SweepPlan`, what a sweep needs
  (problem, grid, output, hash, refinement, continuation, ...); data only, it imports nothing of
  ``schema`` (``schema`` imports ``plan``, never the reverse).
* :mod:`~rfpt_jax.config.grid`: :class:`~rfpt_jax.config.grid.Grid`, the cartesian product of
  the axes over the base parameter values.
* :mod:`~rfpt_jax.config.closedloop`: the closed-loop sections (``simulation``, ``kinematics``,
  ``tuning``, ``traces``) and the construction of the closed-loop problem.
"""
