"""Summaries of closed-loop time series (the traces of :func:`rfpt_jax.sweep.traces.compute_trace`
or :func:`rfpt_jax.io.traces.read_trace`): RMS tracking errors over time windows and divergence.

A trace holds ``t`` (seconds), ``y_nominal``, ``y`` and ``frozen`` (the adaptive run; ``frozen``
is true from the cycle it diverged) and the same series of the non-adaptive run with the suffix
``_baseline``.
"""

from __future__ import annotations

from typing import Literal, Mapping, Optional

import numpy as np

Run = Literal["adaptive", "non-adaptive"]


def rms(a, axis=0) -> np.ndarray:
    """Root mean square of ``a`` along ``axis``."""
    return np.sqrt(np.mean(np.asarray(a) ** 2, axis=axis))


def _suffix(run: Run) -> str:
    if run not in ("adaptive", "non-adaptive"):
        raise ValueError(f"run: got {run!r}; allowed: 'adaptive', 'non-adaptive'")
    return "" if run == "adaptive" else "_baseline"


def window(trace: Mapping[str, np.ndarray], t_from: float = 0.0, t_to: Optional[float] = None) -> np.ndarray:
    """Mask of the cycles with ``t_from <= t`` (and ``t < t_to`` when given)."""
    t = np.asarray(trace["t"])
    return (t >= t_from) & (t < t_to) if t_to is not None else t >= t_from


def tracking_rms(
    trace: Mapping[str, np.ndarray], run: Run = "adaptive", t_from: float = 0.0, t_to: Optional[float] = None
) -> np.ndarray:
    """RMS of the tracking error ``y_nominal - y`` of ``run`` over the window, one value per output."""
    error = np.asarray(trace["y_nominal"]) - np.asarray(trace["y" + _suffix(run)])
    return rms(error[window(trace, t_from, t_to)])


def divergence_time(trace: Mapping[str, np.ndarray], run: Run = "adaptive") -> Optional[float]:
    """The time ``run`` diverged (its first frozen cycle), or ``None`` if it did not."""
    frozen = np.asarray(trace["frozen" + _suffix(run)])
    return float(np.asarray(trace["t"])[np.argmax(frozen)]) if frozen.any() else None


def trace_summary(trace: Mapping[str, np.ndarray], run: Run = "adaptive", t_from: float = 0.0) -> str:
    """``"<run> RMS [...]"`` (tracking error from ``t_from``), or ``"<run> diverged at t = ... s"``."""
    t_div = divergence_time(trace, run)
    if t_div is not None:
        return f"{run} diverged at t = {t_div:.2f} s"
    return f"{run} RMS {tracking_rms(trace, run, t_from)}"


def second_difference_rms(x, axis=0) -> np.ndarray:
    """RMS of the second difference ``x_n - 2 x_{n-1} + x_{n-2}`` along ``axis``: the size of the
    cycle-to-cycle fluctuation (chattering) of a series."""
    return rms(np.diff(np.asarray(x), 2, axis=axis), axis=axis)
