"""Figures of sweep results (the functions behind ``rfpt-plot``; each returns a matplotlib Figure).
NumPy, h5py and matplotlib only: drawing a file never imports JAX.

Every function takes a result file path or a :class:`SweepData` (``load(path)`` or
``from_arrays(axes, results)`` for in-memory sweeps in notebooks):

* :func:`regime_map`: regimes over two axes, categorical colours, a legend naming all six regimes
  (the regime pictures of thesis 4.1/4.2).
* :func:`lyapunov_map`: largest exponent over two axes; a two-slope colour scale centred on 0 whose
  ends are robust percentiles of the bounded points, so weak chaos (+0.3) shows beside -7.
* :func:`bifurcation_diagram`: tail iterates against one axis coloured by regime, with the
  Lyapunov exponent underneath (the thesis section 4.1 picture; needs ``run.store_tail``).
* :func:`attractor`: the tail of one point; 2-D scatter of ``r`` (thesis Figs 3.4, 3.13), or the
  return map ``r_{n+1}`` against ``r_n`` for scalar ``r``.
* :func:`curves`: one- and two-parameter bifurcation diagrams of the continued curves of a file
  (its ``curves`` group; a file with curves and no grid too) or of lists of curves;
  :func:`overlay_curves` draws them over any axes, and ``curves=True`` over the maps and the
  orbit diagram.
* :func:`trace`: time-series panels of a closed-loop trace stored under ``traces/<name>/``
  (:data:`DEFAULT_PANELS` by default). :func:`load_trace` reads that trace's series.

Axes: an axis with at most :data:`CATEGORICAL_MAX` values is drawn as categories (equal cells,
its values as ticks); a longer one is logarithmic when its values are positive and geometrically
spaced (``logspace``). Labels carry the units the file declares. Titles name the plant, map,
sigmoid, steps and every fixed value. Points a sweep has not computed yet are hatched, with a note.

Selection: axes that are neither plotted nor in ``select`` are fixed at their *first* value, with
a note (:func:`select_indices`; ``rfpt-plot`` prints notes on stderr). A ``select`` value must be a
grid value; ``nearest=True`` snaps to the nearest one instead (with a note).

Figures are plain :class:`matplotlib.figure.Figure` objects (no pyplot state, no GUI backend):
``fig.savefig(path)`` writes them (``rfpt-plot`` uses Agg), and Jupyter displays them inline.
Reading and drawing use NumPy, h5py and matplotlib only (never JAX).

Modules, one per kind of figure: :mod:`~rfpt_jax.plot.regime`, :mod:`~rfpt_jax.plot.lyapunov`,
:mod:`~rfpt_jax.plot.orbit` (bifurcation diagram), :mod:`~rfpt_jax.plot.attractors`,
:mod:`~rfpt_jax.plot.closed_loop` (traces), :mod:`~rfpt_jax.plot.continuation` (continued
curves: :func:`curves`, :func:`overlay_curves`; ``curves=True`` on the maps and the orbit diagram); shared: :mod:`~rfpt_jax.plot.data` (reading and
selecting), :mod:`~rfpt_jax.plot.layout` (map axes and cells), :mod:`~rfpt_jax.plot.style` (colours).
"""

from rfpt_jax.plot.attractors import attractor
from rfpt_jax.plot.closed_loop import DEFAULT_PANELS, TRACE_PANELS, choose_trace, load_trace, trace
from rfpt_jax.plot.continuation import curves, overlay_curves
from rfpt_jax.plot.data import PlotError, SweepData, from_arrays, grid_index, load, parse_assignments, select_indices
from rfpt_jax.plot.layout import is_categorical, is_log_spaced, map_axes
from rfpt_jax.plot.lyapunov import lyapunov_map, lyapunov_range
from rfpt_jax.plot.orbit import bifurcation_diagram
from rfpt_jax.plot.regime import regime_map

__all__ = [
    "DEFAULT_PANELS",
    "TRACE_PANELS",
    "PlotError",
    "SweepData",
    "attractor",
    "bifurcation_diagram",
    "choose_trace",
    "curves",
    "from_arrays",
    "grid_index",
    "is_categorical",
    "is_log_spaced",
    "load",
    "load_trace",
    "lyapunov_map",
    "lyapunov_range",
    "map_axes",
    "overlay_curves",
    "parse_assignments",
    "regime_map",
    "select_indices",
    "trace",
]
