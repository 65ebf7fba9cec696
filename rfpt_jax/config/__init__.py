"""Sweep configs: the YAML schema (pydantic models), errors that name the field and its YAML line,
and resolution into a problem, a grid and base parameter values.

* :mod:`~rfpt_jax.config.schema`: the top-level sections, ``load_config`` / ``parse_config``.
* :mod:`~rfpt_jax.config.closedloop`: the closed-loop sections (``simulation``, ``kinematics``,
  ``tuning``, ``traces``) and the construction of the closed-loop problem.
"""
