"""Plants: the closed-loop plant interface (:mod:`~rfpt_jax.plants.base`), the thesis plants (one
module each), parts they share (:mod:`~rfpt_jax.plants.components`), users' plant modules
(:mod:`~rfpt_jax.plants.user`) and the registry (:mod:`~rfpt_jax.plants.registry`): name -> module
exposing ``Config`` (pydantic model) and ``build(config)``.

``affine`` is an open-loop response map (swept by :class:`rfpt_jax.engine.iteration.MapIteration`); the
others are closed-loop plants (interface in :mod:`rfpt_jax.plants.base`, swept by
:class:`rfpt_jax.engine.closedloop.ClosedLoop`). A config can also name a plant outside the package:
``plant: {module: ./my_plant.py, ...}`` (see :mod:`rfpt_jax.plants.user`).
"""
