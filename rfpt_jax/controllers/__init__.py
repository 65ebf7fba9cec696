"""Controllers: the RFPT maps and their sigmoids, the A_c tuning rules, the kinematic block
(nominal trajectories, error prescriptions) and the polynomial differentiator.

Pure JAX functions and frozen structure objects; no plant, loop or file knowledge. Imports only
:mod:`rfpt_jax.constraints`.

* :mod:`~rfpt_jax.controllers.sigmoids`: the sigmoid functions of the maps.
* :mod:`~rfpt_jax.controllers.maps`: the RFPT maps ``G(r, f, r_des)`` (thesis chapters 2, 3, 5).
* :mod:`~rfpt_jax.controllers.tuning`: ``A_c`` tuning rules (thesis 4.1.1.1, 4.2, 4.3).
* :mod:`~rfpt_jax.controllers.kinematics`: nominal motion and the PID-type prescription (3.4).
* :mod:`~rfpt_jax.controllers.signal_config`: config models of time signals.
* :mod:`~rfpt_jax.controllers.differentiator`: the polynomial differentiator (6.16).
"""
