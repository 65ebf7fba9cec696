"""Figures of sweep results (each function returns a ``matplotlib.figure.Figure``); the functions
behind ``rfpt-plot``."""

from rfpt_jax.plot.figures import (  # noqa: F401
    PlotError,
    SweepData,
    attractor,
    bifurcation_diagram,
    from_arrays,
    is_log_spaced,
    load,
    load_trace,
    lyapunov_map,
    map_axes,
    parse_assignments,
    regime_map,
    select_indices,
    trace,
)
