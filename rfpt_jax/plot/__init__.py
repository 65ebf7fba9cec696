"""Figures of sweep results (each function returns a ``matplotlib.figure.Figure``); the functions
behind ``rfpt-plot``. NumPy, h5py and matplotlib only: drawing a file never imports JAX."""

from rfpt_jax.plot.figures import (  # noqa: F401
    DEFAULT_PANELS,
    TRACE_PANELS,
    PlotError,
    SweepData,
    attractor,
    bifurcation_diagram,
    choose_trace,
    from_arrays,
    grid_index,
    is_categorical,
    is_log_spaced,
    load,
    load_trace,
    lyapunov_map,
    lyapunov_range,
    map_axes,
    parse_assignments,
    regime_map,
    select_indices,
    trace,
)
