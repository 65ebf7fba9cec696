"""The ``curves`` group of a result file: continued curves, their special points and cascades.

One subgroup per ``curves:`` request, ``curves/<i>/`` (``i`` its position in the config), written
whole by :func:`write_request` and marked ``complete`` last, so a resumed sweep keeps every
finished request (:func:`finished_requests`) and rewrites an unfinished one::

    curves/<i>/                 attrs request, type, n_curves, complete
        curve_<k>/              attrs type, period, along, ends, fixed, request, parameters
            step, component     index dimension scales (n steps, dim state components)
            <parameter>         (step,) float64, one per varied parameter (``along``)
            x                   (step, component) float64, a point of the cycle
            multipliers_real    (step, component) float64 } the multipliers of the period-th
            multipliers_imag    (step, component) float64 } iterate's Jacobian
            stable              (step,) int8, 1 where every multiplier is inside the unit circle
        special_points/         a table, one row per point; attrs parameters
            point, component    index dimension scales
            label, one_sided    (point,) strings (one_sided: JSON, "null" for a smooth point)
            period, curve, index  (point,) int32 (curve: k of curve_<k>)
            coefficient         (point,) float64, NaN where there is none
            smooth              (point,) int8
            x, multipliers_real, multipliers_imag  (point, component) float64
            <parameter>         (point,) float64, one per parameter of the map
        cascade/                (a cascade request) attrs along, accumulation; flips (level,),
                                deltas (ratio,), branches (int32: k of each branch's curve_<k>)

Every dataset has a CF ``long_name`` and, where known, ``units`` (:mod:`rfpt_jax.io.cf`). Writing
is deterministic (no timestamps, fixed order, JSON with sorted keys, no compression): the same
results give the same bytes. A dataset name that a parameter shares with a column (``x``,
``label``, ...) is stored as ``parameter_<name>``; the attribute ``parameters`` maps each
parameter to its dataset. NumPy and h5py only (reading a file never imports JAX).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence, Union

import h5py
import numpy as np

from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve, SpecialPoint
from rfpt_jax.io import cf

GROUP = "curves"
CURVE_COLUMNS = ("step", "component", "x", "multipliers_real", "multipliers_imag", "stable")
POINT_COLUMNS = (
    *("point", "component", "label", "one_sided", "period", "curve", "index", "coefficient", "smooth"),
    *("x", "multipliers_real", "multipliers_imag"),
)
#: the keys of a special point's dict (``SpecialPoint.as_dict``) that are not parameters
POINT_KEYS = ("label", "period", "x", "multipliers", "coefficient", "smooth", "one_sided", "curve", "index")
FLAG: dict[str, Any] = {"flag_values": np.array([0, 1], np.int8)}

Result = Union[Sequence[ContinuedCurve], Cascade]


@dataclass(frozen=True)
class StoredCurves:
    """The ``curves`` group read back: every curve of the finished requests in request order (a
    special point's ``curve`` is its position in ``curves``), their special points, the cascades."""

    curves: list[ContinuedCurve] = field(default_factory=list)
    special_points: list[SpecialPoint] = field(default_factory=list)
    cascades: list[Cascade] = field(default_factory=list)


# ---------------------------------------------------------------------------------------------
# writing


def write_request(
    f: h5py.File, index: int, result: Result, units: Optional[cf.Units] = None, kind: Optional[str] = None
) -> None:
    """Write the result of ``curves:`` request ``index`` (its curves, or a :class:`Cascade`) into
    ``curves/<index>/`` of the open file ``f``, replacing an unfinished or earlier one; mark it
    ``complete`` last and flush. ``units``: the plant's (default: those of the plant the file's
    ``config`` attribute names); ``kind``: the request's type (default: ``cascade`` for a
    cascade, else the curves' type)."""
    cascade = result if isinstance(result, Cascade) else None
    curves: tuple[ContinuedCurve, ...] = cascade.branches if cascade is not None else tuple(result)  # type: ignore[arg-type]
    units = units if units is not None else _file_units(f)
    root = f.require_group(GROUP)
    if "long_name" not in root.attrs:
        root.attrs["long_name"] = "continued curves, one group per curves: request"
    name = str(int(index))
    if name in root:
        del root[name]
    g = root.create_group(name)
    kind = kind or ("cascade" if cascade is not None else (curves[0].type if curves else ""))
    g.attrs.update({"request": int(index), "type": kind, "n_curves": len(curves), "complete": False})
    g.attrs["long_name"] = f"curves of request {index} ({kind})"
    for k, curve in enumerate(curves):
        _write_curve(g.create_group(f"curve_{k}"), curve, units)
    points = [(k, p) for k, c in enumerate(curves) for p in c.special]
    _write_points(g.create_group("special_points"), points, _dim(curves), units)
    if cascade is not None:
        _write_cascade(g.create_group("cascade"), cascade, curves, units)
    g.attrs["complete"] = True
    f.flush()


def finished_requests(f: h5py.File) -> set[int]:
    """The requests whose group in ``curves/`` is complete (a resumed sweep skips them)."""
    if GROUP not in f:
        return set()
    return {int(g.attrs["request"]) for g in f[GROUP].values() if bool(g.attrs.get("complete", False))}


def _file_units(f: h5py.File) -> cf.Units:
    from rfpt_jax.io.storage import stored_config  # (storage reads this module)

    return cf.units_from_config(stored_config(f.attrs.get("config")))


def _dim(curves: Sequence[ContinuedCurve]) -> int:
    dims = {int(np.shape(c.x)[1]) for c in curves if np.ndim(c.x) == 2}
    dims |= {int(np.size(p.x)) for c in curves for p in c.special}
    if len(dims) > 1:
        raise ValueError(f"curves of one request have states of different dimensions {sorted(dims)}")
    return dims.pop() if dims else 0


def _json(value: Any) -> str:
    """Deterministic JSON (sorted keys) of numbers, arrays and mappings."""

    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, complex):
            return [v.real, v.imag]
        raise TypeError(f"not JSON: {type(v).__name__}")

    return json.dumps(value, sort_keys=True, default=plain)


def _columns(names: Sequence[str], reserved: Sequence[str]) -> dict[str, str]:
    """Parameter name -> dataset name (``parameter_<name>`` where a column has that name)."""
    return {n: f"parameter_{n}" if n in reserved else n for n in names}


def _scale(g: h5py.Group, name: str, n: int, long_name: str) -> None:
    g.create_dataset(name, data=np.arange(n, dtype=np.int32)).make_scale(name)
    g[name].attrs["long_name"] = long_name


def _dataset(g: h5py.Group, name: str, data, dims: Sequence[str], attrs: Mapping[str, Any]) -> None:
    ds = g.create_dataset(name, data=data)
    cf.write_attributes(ds, dict(attrs))
    for axis, dim in enumerate(dims):
        ds.dims[axis].attach_scale(g[dim])


def _strings(g: h5py.Group, name: str, values: Sequence[str], long_name: str) -> None:
    ds = g.create_dataset(name, data=np.array(list(values), dtype=object), dtype=h5py.string_dtype())
    ds.attrs["long_name"] = long_name
    ds.dims[0].attach_scale(g["point"])


def _state_attrs(units: cf.Units) -> dict:
    unit = units.resolve("response")
    return {"long_name": "state: a point of the cycle", **({"units": unit} if unit else {})}


def _multipliers(g: h5py.Group, values, dims: Sequence[str]) -> None:
    m = np.asarray(values, np.complex128)
    for part, data in (("real", m.real), ("imag", m.imag)):
        attrs = {"long_name": f"multipliers ({part} part)", "units": "1"}
        _dataset(g, f"multipliers_{part}", np.ascontiguousarray(data, np.float64), dims, attrs)


def _write_curve(g: h5py.Group, c: ContinuedCurve, units: cf.Units) -> None:
    n = len(c)
    dim = int(np.asarray(c.x).shape[-1]) if np.asarray(c.x).ndim > 1 else 1  # (a curve of no steps has a dimension too)
    x = np.asarray(c.x, np.float64).reshape(n, dim)
    columns = _columns(list(c.along), CURVE_COLUMNS)
    g.attrs.update(
        {
            "long_name": f"continued {c.type} curve, period {c.period}",
            "type": c.type,
            "period": int(c.period),
            "along": _json(list(c.along)),
            "ends": _json(list(c.ends)),
            "fixed": _json({k: float(v) for k, v in c.fixed.items()}),
            "request": int(c.request),
            "parameters": _json(columns),
        }
    )
    _scale(g, "step", n, "step along the curve")
    _scale(g, "component", x.shape[1], "state component")
    for name, column in columns.items():
        _dataset(g, column, np.asarray(c.params[name], np.float64), ["step"], cf.variable_attributes(name, units))
    _dataset(g, "x", x, ["step", "component"], _state_attrs(units))
    _multipliers(g, np.asarray(c.multipliers).reshape(n, dim), ["step", "component"])
    stable = np.asarray(c.stable, bool).astype(np.int8)
    attrs = {"long_name": "stable: every multiplier inside the unit circle", **FLAG, "flag_meanings": "unstable stable"}
    _dataset(g, "stable", stable, ["step"], attrs)


def _write_points(g: h5py.Group, points: Sequence[tuple[int, SpecialPoint]], dim: int, units: cf.Units) -> None:
    names = list(dict.fromkeys(k for _, p in points for k in p.params))
    columns = _columns(names, POINT_COLUMNS)
    g.attrs.update({"long_name": "special points of the curves", "parameters": _json(columns)})
    _scale(g, "point", len(points), "special point")
    _scale(g, "component", dim, "state component")
    _strings(g, "label", [p.label for _, p in points], "label of the special point (LP, PD, NS, BP, CP, ...)")
    one_sided = [_json(None if p.one_sided is None else dict(p.one_sided)) for _, p in points]
    _strings(g, "one_sided", one_sided, "one-sided derivatives at a non-smooth point (JSON; null: smooth)")
    ints = {
        "period": ("period of the cycle", [p.period for _, p in points]),
        "curve": ("curve of the point (k of curve_<k>)", [k for k, _ in points]),
        "index": ("nearest step on its curve", [p.index for _, p in points]),
    }
    for name, (long_name, values) in ints.items():
        _dataset(g, name, np.asarray(values, np.int32), ["point"], {"long_name": long_name})
    coefficient = [np.nan if p.coefficient is None else float(p.coefficient) for _, p in points]
    _dataset(
        g,
        "coefficient",
        np.asarray(coefficient, np.float64),
        ["point"],
        {"long_name": "normal-form coefficient (NaN: none)"},
    )
    smooth = np.asarray([bool(p.smooth) for _, p in points], np.int8)
    flags = {"long_name": "map smooth at the point", **FLAG, "flag_meanings": "not_smooth smooth"}
    _dataset(g, "smooth", smooth, ["point"], flags)
    x = np.asarray([np.asarray(p.x, np.float64).ravel() for _, p in points], np.float64).reshape(len(points), dim)
    _dataset(g, "x", x, ["point", "component"], _state_attrs(units))
    m = np.asarray([np.asarray(p.multipliers, np.complex128).ravel() for _, p in points]).reshape(len(points), dim)
    _multipliers(g, m, ["point", "component"])
    for name, column in columns.items():
        column_values = np.asarray([float(p.params.get(name, np.nan)) for _, p in points], np.float64)
        _dataset(g, column, column_values, ["point"], cf.variable_attributes(name, units))


def _write_cascade(g: h5py.Group, c: Cascade, curves: Sequence[ContinuedCurve], units: cf.Units) -> None:
    unit = cf.variable_attributes(c.along, units).get("units")
    g.attrs.update(
        {
            "long_name": "period-doubling cascade",
            "along": c.along,
            "accumulation": float(c.accumulation),
            "request": int(c.request),
        }
    )
    attrs = {"long_name": f"flip parameters a_k of the cascade ({c.along})", **({"units": unit} if unit else {})}
    g.create_dataset("flips", data=np.asarray(c.flips, np.float64))
    cf.write_attributes(g["flips"], attrs)
    g.create_dataset("deltas", data=np.asarray(c.deltas, np.float64))
    cf.write_attributes(g["deltas"], {"long_name": "Feigenbaum ratio estimates delta_k", "units": "1"})
    g.create_dataset("branches", data=np.arange(len(curves), dtype=np.int32))
    g["branches"].attrs["long_name"] = "curve of each branch (k of curve_<k>)"


# ---------------------------------------------------------------------------------------------
# reading


def read_curves(f: h5py.File) -> StoredCurves:
    """Every finished request of the ``curves`` group of the open file ``f`` (an unfinished one,
    left by an interrupted sweep, is skipped); empty without the group."""
    if GROUP not in f:
        return StoredCurves()
    groups = sorted((g for g in f[GROUP].values() if bool(g.attrs.get("complete", False))), key=_request)
    curves: list[ContinuedCurve] = []
    points: list[SpecialPoint] = []
    cascades: list[Cascade] = []
    for g in groups:
        offset = len(curves)
        own = _read_points(g["special_points"], offset)
        read = [_read_curve(g[f"curve_{k}"], [p for p in own if p.curve == offset + k]) for k in range(_n(g))]
        curves += read
        points += own
        if "cascade" in g:
            cascades.append(_read_cascade(g["cascade"], read))
    return StoredCurves(curves, points, cascades)


def _request(g: h5py.Group) -> int:
    return int(g.attrs["request"])


def _n(g: h5py.Group) -> int:
    return int(g.attrs["n_curves"])


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def _complex(g: h5py.Group) -> np.ndarray:
    return g["multipliers_real"][()] + 1j * g["multipliers_imag"][()]


def _read_curve(g: h5py.Group, special: list[SpecialPoint]) -> ContinuedCurve:
    a = g.attrs
    columns = json.loads(_text(a["parameters"]))
    ends = json.loads(_text(a["ends"]))
    return ContinuedCurve(
        type=_text(a["type"]),
        period=int(a["period"]),
        along=tuple(json.loads(_text(a["along"]))),
        params={name: g[column][()] for name, column in columns.items()},
        x=g["x"][()],
        multipliers=_complex(g),
        stable=g["stable"][()].astype(bool),
        ends=(ends[0], ends[1]),
        special=tuple(special),
        request=int(a["request"]),
        fixed=json.loads(_text(a["fixed"])),
    )


def _read_points(g: h5py.Group, offset: int) -> list[SpecialPoint]:
    columns = json.loads(_text(g.attrs["parameters"]))
    table = {name: g[name][()] for name in POINT_COLUMNS if name not in ("point", "component")}
    params = {name: g[column][()] for name, column in columns.items()}
    multipliers = _complex(g)
    out = []
    for i in range(len(table["label"])):
        coefficient = float(table["coefficient"][i])
        one_sided = json.loads(_text(table["one_sided"][i]))
        out.append(
            SpecialPoint(
                label=_text(table["label"][i]),
                period=int(table["period"][i]),
                params={k: float(v[i]) for k, v in params.items() if not math.isnan(v[i])},
                x=table["x"][i],
                multipliers=multipliers[i],
                coefficient=None if math.isnan(coefficient) else coefficient,
                smooth=bool(table["smooth"][i]),
                one_sided=one_sided,
                curve=offset + int(table["curve"][i]),
                index=int(table["index"][i]),
            )
        )
    return out


def _read_cascade(g: h5py.Group, curves: list[ContinuedCurve]) -> Cascade:
    return Cascade(
        along=_text(g.attrs["along"]),
        flips=g["flips"][()],
        deltas=g["deltas"][()],
        accumulation=float(g.attrs["accumulation"]),
        branches=tuple(curves[int(k)] for k in g["branches"][()]),
        request=int(g.attrs["request"]),
    )
