"""The data behind every figure: :class:`SweepData` (read from a result file by :func:`load`,
or wrapped by :func:`from_arrays`), grid selection, and the titles naming the run."""

from __future__ import annotations

import contextlib
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

import numpy as np

from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.io.levels import level_count


class PlotError(ValueError):
    """A user error (missing file, unknown axis, missing field); the message is one line."""


@dataclass
class SweepData:
    """Grid axes (in order) and grid-shaped result arrays of one sweep, with what the file says
    about them (``units``: name -> CF units; ``config``: the resolved config)."""

    axes: dict[str, np.ndarray]
    fields: dict[str, np.ndarray]
    codes: dict[int, str] = field(default_factory=lambda: dict(REGIME_NAMES))
    source: str = "sweep"
    refined: int = 0  # complete refinement levels in the file ``source`` (rfpt_jax.sweep.refine)
    units: dict[str, str] = field(default_factory=dict)
    config: dict = field(default_factory=dict)

    def need(self, name: str, hint: str = "") -> np.ndarray:
        """The field ``name``, else a :class:`PlotError` (with ``hint``; for a lean file, which
        fields its config stored)."""
        if name not in self.fields:
            output = self.config.get("output")
            stored = output.get("fields") if isinstance(output, dict) else None
            if stored is not None and not hint:
                hint = f" (a lean file: its config's output.fields stored {', '.join(sorted(self.fields))})"
            raise PlotError(f"{self.source} has no {name!r} dataset{hint}")
        return self.fields[name]

    def need_tail(self) -> np.ndarray:
        """The ``tail`` dataset, else how to get one: an open-loop sweep stores it on request
        (``run.store_tail``), a closed loop never (its time series are traces)."""
        if self.config.get("simulation"):
            return self.need(
                "tail", " (a closed-loop sweep stores no tail; its time series are traces: rfpt-plot trace)"
            )
        return self.need("tail", " (run the sweep with run.store_tail: true)")

    def label(self, name: str) -> str:
        """``name [units]`` (or the name alone where the file gives no units)."""
        unit = self.units.get(name)
        return f"{name} [{unit}]" if unit else name


Data = Union[str, Path, SweepData]


def from_arrays(axes: dict, results: dict, source: str = "sweep", config: Optional[dict] = None) -> SweepData:
    """Wrap ``sweep_to_arrays`` output (or continuation output with matching axes)."""
    return SweepData(
        {k: np.asarray(v, float) for k, v in axes.items()}, dict(results), source=source, config=dict(config or {})
    )


@contextlib.contextmanager
def open_file(path):
    """The result file, read-only; an unreadable one (missing, half-created, foreign, truncated,
    damaged) is a one-line :class:`PlotError` (:func:`rfpt_jax.io.storage.open_result`)."""
    from rfpt_jax.io.storage import ResultFileError, open_result

    try:
        with open_result(path) as f:
            yield f
    except ResultFileError as e:
        raise PlotError(str(e)) from None


def _units_of(ds) -> Optional[str]:
    u = ds.attrs.get("units")
    return u.decode() if isinstance(u, bytes) else u


def load(path) -> SweepData:
    """Read a result file written by ``rfpt-sweep`` (README "HDF5 layout") into memory."""
    import yaml

    with open_file(path) as f:
        if "regime" not in f and "curves" in f:
            raise PlotError(f"{path} holds continued curves and no grid: draw them with rfpt-plot curves {path}")
        if "regime" not in f:
            raise PlotError(f"{str(path)!r} is not an rfpt-sweep result file (no 'regime' dataset)")
        from rfpt_jax.io.storage import missing_sources

        missing = missing_sources(f, path)
        if missing:
            raise PlotError(f"{path}: a virtual merge whose part {missing[0]} is missing (parts must stay in place)")
        reg = f["regime"]
        names = [reg.dims[i].keys()[0] if reg.dims[i].keys() else f"dim{i}" for i in range(reg.ndim)]
        axes = {n: f[n][()].astype(float) for n in names}
        fields = {
            k: f[k][()]
            for k, v in f.items()
            if hasattr(v, "shape") and v.shape[: reg.ndim] == reg.shape and k not in axes and k != "chunks_done"
        }
        units = {k: _units_of(f[k]) for k in [*axes, *fields] if _units_of(f[k])}
        codes = {int(k): v for k, v in json.loads(reg.attrs.get("codes", "{}")).items()} or dict(REGIME_NAMES)
        refined = level_count(f)
        try:
            config = yaml.safe_load(f.attrs.get("config", "")) or {}
        except yaml.YAMLError:
            config = {}
        if not bool(f.attrs.get("complete", True)):
            from rfpt_jax.io.storage import IncompleteResultWarning

            warnings.warn(
                f"{path} is incomplete: the sweep was interrupted or is still running; points not yet "
                "computed are hatched; finish it with rfpt-sweep CONFIG --resume",
                IncompleteResultWarning,
                stacklevel=2,
            )
    return SweepData(axes, fields, codes, source=str(path), refined=refined, units=units, config=config)


def as_data(d: Data) -> SweepData:
    if isinstance(d, (str, Path)):
        return load(d)
    if isinstance(d, SweepData):
        return d
    return SweepData(dict(d.axes), dict(d.fields), dict(d.codes), source=d.source)  # an in-memory sweep (rj.sweep)


def parse_assignments(items) -> dict[str, float]:
    """``["A_c=2,K_c=-6", "Lam=0.9"]`` -> ``{"A_c": 2.0, "K_c": -6.0, "Lam": 0.9}``."""
    out = {}
    for item in items or ():
        for part in str(item).split(","):
            if not part.strip():
                continue
            name, eq, value = part.partition("=")
            try:
                if not eq:
                    raise ValueError
                out[name.strip()] = float(value)
            except ValueError:
                raise PlotError(f"expected AXIS=VALUE (e.g. A_c=2), got {part.strip()!r}") from None
    return out


def _check_axis(data: SweepData, name: str, what: str):
    if name not in data.axes:
        raise PlotError(f"{what} axis {name!r} is not in {data.source}; axes: {', '.join(data.axes) or 'none'}")


def grid_index(values: np.ndarray, value: float, name: str, nearest: bool = False) -> tuple[int, Optional[str]]:
    """Index of ``value`` on the axis ``values`` (relative tolerance 1e-6); with ``nearest`` the
    nearest value (and a note where it differs), else :class:`PlotError` naming the nearest.
    Grid values are shown to 7 significant digits (within the tolerance, so a value copied from
    a message is accepted)."""
    values = np.asarray(values, float)
    i = int(np.argmin(np.abs(values - value)))
    if np.isclose(values[i], value, rtol=1e-6, atol=1e-300):
        return i, None
    if nearest:
        return i, f"{name} = {value:.7g} is not a grid value: using the nearest, {name} = {values[i]:.7g}"
    raise PlotError(
        f"{name} = {value:.7g} is not a grid value of {name}; nearest: {values[i]:.7g} (or pass --nearest to snap)"
    )


def select_indices(
    data: SweepData, plotted, select: Optional[dict] = None, nearest: bool = False
) -> tuple[dict[str, int], list[str]]:
    """Grid index of every axis not in ``plotted``: that of ``select[axis]`` (a grid value, or
    the nearest with ``nearest=True``), else the first value (with a note). Raises
    :class:`PlotError` for an unknown axis or a value off the grid."""
    select = dict(select or {})
    for name in plotted:
        _check_axis(data, name, "plotted")
    for name in select:
        _check_axis(data, name, "selected")
        if name in plotted:
            raise PlotError(f"axis {name!r} is plotted and cannot also be selected")
    idx, notes = {}, []
    for name, values in data.axes.items():
        if name in plotted:
            continue
        if name in select:
            idx[name], note = grid_index(values, select[name], name, nearest)
            notes += [note] if note else []
        else:
            idx[name] = 0
            if len(values) > 1:
                notes.append(f"{name} not selected: using {name} = {values[0]:g} (first of {len(values)} values)")
    return idx, notes


def slice_grid(data: SweepData, arr: np.ndarray, plotted, idx: dict[str, int]) -> np.ndarray:
    """Index ``arr`` (grid shape + trailing) at ``idx``, keeping plotted axes in ``plotted`` order."""
    names = list(data.axes)
    key = tuple(idx[n] if n not in plotted else slice(None) for n in names)
    out = arr[key]
    kept = [n for n in names if n in plotted]
    order = [kept.index(p) for p in plotted]
    return np.moveaxis(out, order, list(range(len(order)))) if order != sorted(order) else out


def describe(config: dict) -> str:
    """``plant, map, sigmoid, steps`` of a resolved config (empty without one)."""
    if not config:
        return ""
    if config.get("map"):  # your own map: no controller
        return f"map {config['map'].get('module', '?')}, {(config.get('run') or {}).get('steps', '?')} steps"
    plant = (config.get("plant") or {}).get("name") or (config.get("plant") or {}).get("module") or "?"
    ctrl = config.get("controller") or {}
    sim = config.get("simulation")
    if sim:
        dt = float(sim.get("dt", 0) or 0)
        steps = int(round(float(sim.get("duration", 0)) / dt)) if dt else 0
        steps_text = f"{steps} cycles of {dt:g} s"
    else:
        steps_text = f"{(config.get('run') or {}).get('steps', '?')} steps"
    return f"{plant}, {ctrl.get('variant', '?')} map, {ctrl.get('sigmoid', '?')} sigmoid, {steps_text}"


def state_name(config: dict) -> str:
    """The name of the iterated state: ``x`` for your own map, ``r`` (the deformed input) for the RFPT maps."""
    return "x" if (config or {}).get("map") else "r"


def title_of(data: SweepData, idx: dict[str, int], extra: str = "") -> str:
    fixed = ", ".join(f"{n} = {data.axes[n][i]:g}" for n, i in idx.items() if len(data.axes[n]) > 1)
    head = ", ".join(t for t in (describe(data.config), extra) if t)
    return "\n".join(t for t in (head, fixed) if t)
