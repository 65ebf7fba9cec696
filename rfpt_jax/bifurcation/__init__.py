"""Bifurcation analysis by continuation: fixed points and cycles of maps ``x' = F(x, p)``
followed in one and two parameters with JAX derivatives (see the user guide's bifurcation page).

Results are the NumPy containers of :mod:`rfpt_jax.bifurcation.types`.
"""
