"""Command-line entry points: ``rfpt-sweep`` (:mod:`~rfpt_jax.cli.sweep`) and ``rfpt-plot``
(:mod:`~rfpt_jax.cli.plot`)."""
