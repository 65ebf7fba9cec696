"""The ``curves:`` config section: continuation requests, validated before any work.

Each entry asks the continuation engine (:mod:`rfpt_jax.bifurcation`) for one result::

    curves:
      - {type: fixed_points, along: A_c, bounds: {A_c: [0.01, 3.0]}}
      - {type: cascade, along: A_c, depth: 6, bounds: {A_c: [0.01, 3.0]}}
      - {type: PD, along: [A_c, K_c], bounds: {A_c: [0.01, 3.0], K_c: [-20, -2]}}

``type``: one of :data:`~rfpt_jax.bifurcation.types.CURVE_TYPES`; ``along``: the varied
parameter (``fixed_points``, ``cascade``) or the two of an ``LP``/``PD``/``NS`` curve (the first is
the one continued to the nearest such point before the curve is followed in both); ``from``: the
start (parameter values, optionally the state ``x``; default: the config's values and the
attractor reached from the initial state); ``bounds``: ``[lo, hi]`` of every ``along`` parameter,
where the curve stops (never taken from the grid, so curves do not change with it).

:func:`curve_problems` checks the entries against the problem's parameters; every problem is one
line naming the entry (``curves[1].along: ...``).
"""

from __future__ import annotations

import math
from typing import Callable, Literal, Mapping, Optional, Sequence

from pydantic import BaseModel, Field, field_validator

from rfpt_jax.bifurcation.types import CURVE_TYPES
from rfpt_jax.config.errors import line_for
from rfpt_jax.constraints import strict

MAX_CURVE_PERIOD = 4096
MAX_DEPTH = 20  #: cascade levels (double precision resolves about 12 on the logistic map)
TWO_PARAMETER = ("LP", "PD", "NS")  #: types that are curves in two parameters
STATE = "x"  #: the key of ``from`` that holds the start state


class CurveRequest(BaseModel):
    """One entry of ``curves:``: a request to the continuation engine, computed after the grid into
    the same result file (the user guide's page on configs, section Curves)."""

    model_config = strict(populate_by_name=True, serialize_by_alias=True)
    type: Literal[CURVE_TYPES] = Field(description="what to continue")  # type: ignore[valid-type]
    period: int = Field(1, ge=1, le=MAX_CURVE_PERIOD, description="period p of the cycle (a fixed point of F^p)")
    along: list[str] = Field(
        min_length=1,
        max_length=2,
        description="the varied parameter, or the two of an LP/PD/NS curve (a name or a list)",
    )
    from_: dict[str, float | list[float]] = Field(
        default_factory=dict,
        alias="from",
        description="start: parameter values and optionally the state x (default: the config's values "
        "and the attractor reached from the initial state)",
    )
    bounds: dict[str, tuple[float, float]] = Field(
        default_factory=dict, description="[lo, hi] of every along parameter: the curve stops there"
    )
    depth: Optional[int] = Field(
        None, ge=1, le=MAX_DEPTH, description="cascade: period doublings to follow (default 8)"
    )
    max_steps: int = Field(2000, gt=0, le=10**6, description="continuation steps per direction")
    ds: float = Field(0.01, gt=0, description="first pseudo-arclength step")
    ds_max: float = Field(0.1, gt=0, description="largest pseudo-arclength step")
    tol: float = Field(1e-10, gt=0, description="Newton tolerance of the corrector and of located special points")

    @field_validator("along", mode="before")
    @classmethod
    def _one_name(cls, v):
        return [v] if isinstance(v, str) else v

    @property
    def start(self) -> dict[str, float]:
        """The parameter values of ``from`` (without the state)."""
        return {k: float(v) for k, v in self.from_.items() if k != STATE and not isinstance(v, list)}

    @property
    def state(self) -> Optional[list[float]]:
        """The state ``x`` of ``from``, or ``None`` (the attractor reached from the initial state)."""
        x = self.from_.get(STATE)
        return None if x is None else [float(v) for v in (x if isinstance(x, list) else [x])]

    @property
    def cascade_depth(self) -> int:
        return 8 if self.depth is None else self.depth


def where(i: int, *keys) -> str:
    """``curves[i].key...``: how a problem names an entry and its key."""
    return f"curves[{i}]" + "".join(f".{k}" for k in keys)


def curve_problems(
    requests: Sequence[CurveRequest],
    parameters: Sequence[str],
    check_value: Callable[[str, float], Optional[str]],
    base: Mapping[str, float],
    lines: dict,
    *,
    dim: int = 1,
    refused: Optional[str] = None,
) -> list[str]:
    """One line per problem of the ``curves:`` entries.

    ``parameters``: the scalar parameters a curve can vary or start from; ``check_value(name,
    value)``: why a value is not allowed for a parameter (its config field's constraint), or
    ``None``; ``base``: the config's parameter values (a curve starts there unless ``from`` says
    otherwise); ``dim``: the dimension of the state (of ``from.x``); ``refused``: why this problem has no curves at all (e.g. a closed loop), or ``None``.
    """
    if not requests:
        return []
    if refused is not None:
        return [f"curves: {refused}{line_for(lines, ('curves',))}"]
    out: list[str] = []
    for i, req in enumerate(requests):
        at = _line_of(lines, i)
        entry = _entry_problems(i, req, list(parameters), check_value, at)
        state = req.state
        if state is not None and len(state) != dim:
            entry.append(
                f"{where(i, 'from', STATE)}: expected {dim} value(s), the map's state (got {len(state)}){at('from', STATE)}"
            )
        out += entry or _start_problems(i, req, base, at)
    return out


def _entry_problems(i: int, req: CurveRequest, parameters: list[str], check_value, at) -> list[str]:
    allowed = ", ".join(parameters)
    out = []
    want = 2 if req.type in TWO_PARAMETER else 1
    unknown = [a for a in req.along if a not in parameters]
    if unknown:
        out.append(f"{where(i, 'along')}: unknown parameter {unknown[0]!r}; allowed: {allowed}{at('along')}")
    elif len(req.along) != want or len(set(req.along)) != len(req.along):
        other = next((p for p in parameters if p != req.along[0]), "b")
        example = f"[{req.along[0]}, {other}]"
        need = f"two distinct parameters, e.g. along: {example}" if want == 2 else "one parameter"
        out.append(f"{where(i, 'along')}: type {req.type} is continued along {need} (got {req.along}){at('along')}")
    if req.depth is not None and req.type != "cascade":
        out.append(f"{where(i, 'depth')}: only for type cascade (got type {req.type}){at('depth')}")
    if req.ds_max < req.ds:
        out.append(f"{where(i, 'ds_max')}: must be >= ds ({req.ds}){at('ds_max')}")
    out += _bounds_problems(i, req, at)
    out += _from_problems(i, req, parameters, check_value, at)
    return out


def _bounds_problems(i: int, req: CurveRequest, at) -> list[str]:
    out = []
    for name, (lo, hi) in req.bounds.items():
        if name not in req.along:
            out.append(
                f"{where(i, 'bounds', name)}: not an along parameter (along: {', '.join(req.along)})"
                f"{at('bounds', name)}"
            )
        elif not lo < hi:
            out.append(
                f"{where(i, 'bounds', name)}: expected [lo, hi] with lo < hi (got [{lo}, {hi}]){at('bounds', name)}"
            )
    missing = [a for a in req.along if a not in req.bounds]
    if missing:
        text = ", ".join(f"{a}: [lo, hi]" for a in missing)
        out.append(f"{where(i, 'bounds')}: missing {text} (every along parameter needs bounds){at('bounds')}")
    return out


def _from_problems(i: int, req: CurveRequest, parameters: list[str], check_value, at) -> list[str]:
    out = []
    for name, value in req.from_.items():
        if name == STATE:
            continue
        if name not in parameters:
            allowed = ", ".join([*parameters, STATE])
            out.append(f"{where(i, 'from', name)}: unknown parameter; allowed: {allowed}{at('from', name)}")
        elif isinstance(value, list):
            out.append(f"{where(i, 'from', name)}: expected a number (only {STATE} is a list){at('from', name)}")
        elif (why := check_value(name, float(value))) is not None:
            out.append(f"{where(i, 'from', name)}: value {float(value)!r} is not allowed: {why}{at('from', name)}")
        elif name in req.bounds and not _inside(float(value), req.bounds[name]):
            lo, hi = req.bounds[name]
            out.append(f"{where(i, 'from', name)}: {float(value)!r} is outside bounds [{lo}, {hi}]{at('from', name)}")
    return out


def _start_problems(i: int, req: CurveRequest, base: Mapping[str, float], at) -> list[str]:
    """An ``along`` parameter whose config value (the start where ``from`` does not set it) is out of bounds."""
    out = []
    for name in req.along:
        if name not in req.from_ and name in req.bounds and not _inside(base[name], req.bounds[name]):
            lo, hi = req.bounds[name]
            out.append(
                f"{where(i, 'bounds', name)}: the start {name} = {base[name]!r} (the config's value) is outside "
                f"[{lo}, {hi}]; widen the bounds or start elsewhere with from: {{{name}: ...}}{at('bounds', name)}"
            )
    return out


def _inside(value: float, bounds: tuple[float, float]) -> bool:
    lo, hi = bounds
    return math.isfinite(value) and lo <= value <= hi


def _line_of(lines: dict, i: int):
    return lambda *keys: line_for(lines, ("curves", i, *keys))
