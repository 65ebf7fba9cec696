"""Result files as :class:`xarray.Dataset` (:func:`open_dataset`; NumPy, h5py and xarray only).

The root holds the grid axes as coordinates and every result as a variable with CF ``long_name``
and ``units`` (:mod:`rfpt_jax.io.cf`); ``regime`` keeps its integer codes (``flag_values``,
``flag_meanings``) and ``regime_name`` holds the decoded names (``"missing"`` for points not
computed). ``group="traces/<i>"`` gives one closed-loop trace over ``t``; ``level=k`` the
regime map of refinement level ``k`` on its fine grid.
"""

from __future__ import annotations

import json
from typing import Optional

import numpy as np

from rfpt_jax.analysis.classify import REGIME_NAMES
from rfpt_jax.io import cf

BOOKKEEPING = ("chunk", "chunks_done")
MISSING = "missing"


def open_dataset(path, group: Optional[str] = None, level: Optional[int] = None):
    """A result file (``group=None``), one of its groups (e.g. ``"traces/0"``) or the regime map
    of refinement level ``level`` as an ``xarray.Dataset`` (loaded into memory, file closed).

    Example::

        import rfpt_jax as rj
        ds = rj.open_dataset("sweeps/tora.h5")
        ds.regime_name.sel(K_c=-1e4, B_c=1.0, Lam=10.0)
        tr = rj.open_dataset("sweeps/tora.h5", group="traces/0")
        tr.y.sel(output="q2").plot()
    """
    import h5py

    if level is not None:
        return _level_dataset(path, int(level))
    with h5py.File(path, "r") as f:
        if group is not None and group not in f:
            raise KeyError(f"{path} has no group {group!r}; groups: {', '.join(_groups(f)) or 'none'}")
        scaled = group is None or "t" not in f[group] or f[group]["t"].is_scale
        n_levels = _level_count(f) if group is None else 0
    if not scaled:  # a trace written before traces had dimension scales
        return _legacy_trace(path, group)
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf", group=group, phony_dims="sort") as ds:
        ds = ds.drop_vars([v for v in BOOKKEEPING if v in ds.variables]).load()
    if "regime" in ds:
        ds = _decode_regime(ds)
    if group is None:
        ds.attrs["refinement_levels"] = n_levels
    return ds


def _groups(f) -> list[str]:
    out = []
    f.visit(lambda name: out.append(name) if not hasattr(f[name], "shape") else None)
    return out


def _level_count(f) -> int:
    from rfpt_jax.io.levels import level_count

    return level_count(f)


def _decode_regime(ds):
    codes = ds["regime"].values
    names = np.array([REGIME_NAMES[i] for i in range(len(REGIME_NAMES))] + [MISSING], dtype=object)
    idx = np.where((codes >= 0) & (codes < len(REGIME_NAMES)), codes, len(REGIME_NAMES)).astype(np.int64)
    ds["regime_name"] = (ds["regime"].dims, names[idx].astype(str))
    ds["regime_name"].attrs.update(long_name="regime of the orbit", categories=cf.REGIME_FLAG_MEANINGS)
    ds["regime"].attrs.update(cf.regime_flags())  # files written before the flags were stored
    ds["regime"].attrs.setdefault("long_name", "regime of the orbit")
    return ds


def _level_dataset(path, level: int):
    import xarray as xr

    from rfpt_jax.io.levels import level_regime_map

    reg, axes = level_regime_map(path, level)
    ds = xr.Dataset({"regime": (tuple(axes), reg)}, coords={k: (k, v) for k, v in axes.items()})
    ds.attrs["refinement_level"] = level
    return _decode_regime(ds)


def _legacy_trace(path, group: str):
    """A trace group without dimension scales: ``t`` as the time dimension, components by size."""
    import h5py
    import xarray as xr

    with h5py.File(path, "r") as f:
        g = f[group]
        parent = f[group.rsplit("/", 1)[0]] if "/" in group else f
        names = {key: json.loads(parent.attrs.get(key, "[]")) for key in ("outputs", "inputs")}
        series = {k: v[()] for k, v in g.items() if hasattr(v, "shape")}
        attrs = dict(g.attrs)
    t = series.pop("t")
    data, coords = {}, {"t": ("t", t)}
    for k, v in series.items():
        dims = ["t"] if v.ndim and len(v) == len(t) else [f"{k}_dim0"]
        for axis in range(1, v.ndim):
            label = names["inputs" if k.startswith("u_") else "outputs"]
            dim = ("input" if k.startswith("u_") else "output") if len(label) == v.shape[axis] else f"{k}_dim{axis}"
            if dim in ("input", "output"):
                coords[dim] = (dim, np.array(label))
            dims.append(dim)
        data[k] = (tuple(dims), v, dict(zip(("long_name",), cf.SERIES.get(k, (k,))[:1])))
    return xr.Dataset(data, coords=coords, attrs=attrs)
