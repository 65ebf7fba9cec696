"""Sweep configuration: YAML -> validated :class:`SweepConfig` -> resolved :class:`~rfpt_jax.config.plan.SweepPlan`.

Format (see README)::

    plant: {name: affine, a: 1.0, b: 1.0, r_nom: 5.0, r0: -10.0}
    controller: {variant: siso, sigmoid: rational, K_c: -6.0, B_c: 1.0, A_c: 0.2, Lam: 0.9}
    run: {steps: 4000, tail: 1000}
    grid:
      A_c: {logspace: [-2, 1, 301]}     # or {linspace: [start, stop, n]} or a list of values
      K_c: {linspace: [-20, -2, 19]}
    output: sweeps/affine.h5           # or {path: sweeps/affine.h5, fields: [regime, {lyapunov: float32}]}

Every problem is reported as a :class:`ConfigError` holding one line per problem
(``field.path: message (line N)``); nothing else escapes :func:`load_config`.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import os
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from rfpt_jax.analysis.precision import float32_warnings
from rfpt_jax.config import closedloop as clc
from rfpt_jax.config.curves import CurveRequest, curve_problems
from rfpt_jax.config.errors import ConfigError, line_for, line_map, pydantic_problems, short_repr
from rfpt_jax.config.grid import Grid
from rfpt_jax.config.plan import ContinuationAxis, Refinement, SweepPlan
from rfpt_jax.config.userhooks import UserModule, check_plan, guarded_call
from rfpt_jax.constraints import NonZero, strict
from rfpt_jax.controllers.maps import MAPS, NEEDS_K_S
from rfpt_jax.controllers.sigmoids import SIGMOIDS
from rfpt_jax.engine.iteration import CONTROLLER_PARAMS, MapIteration
from rfpt_jax.engine.rawmap import STATE, RawMapIteration, UserMap, build_map
from rfpt_jax.plants.registry import PLANTS, is_closed_loop
from rfpt_jax.plants.response import build_response
from rfpt_jax.plants.user import SectionModule, is_response_module, load_map_module, load_plant_module
from rfpt_jax.shipped import suggestion

_strict = strict
MAX_INT32 = 2**31 - 1
MAX_AXIS = 10**7  #: values per grid axis
MAX_POINTS = 2**31 - 1  #: points per grid (flat indices are folded into random keys as uint32)
MAX_DEVICES = 4096  #: CPU devices of one process (run.devices, --devices)
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"  #: the first bytes of an HDF5 file


class ControllerConfig(BaseModel):
    """``controller:`` section. Constraints: all finite; ``A_c >= 0``, ``B_c != 0``, ``K_s > 0``
    (bounded variants, (3.5)), ``eps > 0`` (truncated sigmoid (5.1))."""

    model_config = _strict()
    variant: Literal[tuple(MAPS)] = "siso"  # type: ignore[valid-type]
    sigmoid: Literal[tuple(SIGMOIDS)] = "rational"  # type: ignore[valid-type]
    K_c: Optional[float] = None
    B_c: Optional[NonZero] = None
    A_c: Optional[float] = Field(None, ge=0)
    K_s: Optional[float] = Field(None, gt=0)
    eps: Optional[float] = Field(None, gt=0)
    Lam: Optional[float] = None


class RunConfig(BaseModel):
    model_config = _strict()
    steps: int = Field(4000, gt=0, le=MAX_INT32)
    tail: int = Field(1000, gt=0)
    store_tail: bool = False
    chunk: int = Field(65536, gt=0, le=MAX_INT32, description="points per vmapped chunk")
    bound: float = Field(1e12, gt=0, description="|r| above this counts as divergence")
    dtype: Literal["float64", "float32"] = "float64"
    devices: Optional[int] = Field(None, gt=0, le=MAX_DEVICES, description="CPU devices; default: one per core")
    seed: int = Field(0, ge=0, lt=2**32, description="seed of the observation noise")
    early_exit: bool = Field(True, description="stop a chunk's transient once every point is settled")
    zero_one: bool = Field(True, description="0-1 test for chaos over the tail (open-loop maps); false stores NaN")
    convergence_rate: bool = Field(True, description="convergence-rate accumulator (open-loop maps); false stores NaN")
    continuation: Optional[str] = Field(
        None, description="grid axis to follow an attractor along (rfpt_jax.sweep.continuation)"
    )
    continuation_reverse: bool = False


class ClassifyConfig(BaseModel):
    """Thresholds of :mod:`rfpt_jax.analysis.classify`; ``None`` picks the dtype default."""

    model_config = _strict()
    tol: Optional[float] = Field(None, gt=0)
    sol_tol: Optional[float] = Field(None, gt=0)
    lyap_tol: float = Field(0.01, ge=0)
    max_period: int = Field(64, ge=1, le=1024)


class RefineConfig(BaseModel):
    """``refine:``: re-sweep the cells of regime-boundary points at ``factor`` times the resolution,
    ``levels`` times, each level around the boundaries of the previous one (:mod:`rfpt_jax.sweep.refine`)."""

    model_config = _strict()
    factor: int = Field(gt=1, le=1024)
    levels: int = Field(1, ge=1, le=16, description="refinement levels (level l: factor^l x the coarse resolution)")


LAYOUT_KEYS = ("chunk", "devices", "early_exit")  #: run keys that never change a result: not hashed
DTYPE_TOLERANCES = {"float64": (1e-9, 1e-6), "float32": (1e-4, 1e-3)}


class Range(BaseModel):
    model_config = _strict()
    linspace: Optional[tuple[float, float, int]] = None
    logspace: Optional[tuple[float, float, int]] = None

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("linspace", "logspace") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("a range is {linspace: [start, stop, n]} or {logspace: [log10 start, log10 stop, n]}")
        a, b, n = getattr(self, given[0])
        if n < 1:
            raise ValueError(f"{given[0]}: n must be >= 1, got {n}")
        if n > MAX_AXIS:
            raise ValueError(f"{given[0]}: n must be <= {MAX_AXIS}, got {n}")
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ValueError(f"{given[0]}: start and stop must be finite")
        with np.errstate(over="ignore"):
            if not np.all(np.isfinite(self.values())):
                raise ValueError(f"{given[0]}: the values overflow to infinity (got {[a, b, n]})")
        return self

    def values(self) -> np.ndarray:
        if self.linspace is not None:
            start, stop, n = self.linspace
            return np.linspace(start, stop, n)
        assert self.logspace is not None  # one of the two, checked on validation
        start, stop, n = self.logspace
        return np.logspace(start, stop, n)


GridValue = Annotated[
    Union[Annotated[Range, Tag("range")], Annotated[list[float], Field(min_length=1), Tag("values")]],
    Discriminator(lambda v: "values" if isinstance(v, list) else "range"),
]


STORE_DTYPES = ("float32", "float64")  #: dtypes a float field may be stored as (output.fields)


class OutputConfig(BaseModel):
    """``output:`` as a mapping: ``{path: FILE, fields: [regime, {lyapunov: float32}]}``. ``fields``
    (default: every field) names the stored results, each a name or ``{name: dtype}`` to store a
    float field as ``float32`` (or ``float64``); ``regime`` is required (readers, plots and
    refinement read it)."""

    model_config = _strict()
    path: Optional[str] = None
    fields: Optional[list[Union[str, dict[str, Literal[STORE_DTYPES]]]]] = Field(None, min_length=1)  # type: ignore[valid-type]

    @field_validator("fields")
    @classmethod
    def _field_names(cls, fields):
        if fields is None:
            return fields
        names = []
        for item in fields:
            if isinstance(item, dict) and len(item) != 1:
                raise ValueError(f"each entry is a field name or {{name: dtype}} with one name, got {item}")
            names.append(item if isinstance(item, str) else next(iter(item)))
        if "regime" not in names:
            raise ValueError("must include regime (readers, plots and refinement read it)")
        if len(set(names)) < len(names):
            raise ValueError(f"a field is named twice: {names}")
        return fields

    def stored(self) -> Optional[dict[str, Optional[str]]]:
        """Field name -> storage dtype (``None``: as computed), or ``None`` for every field."""
        if self.fields is None:
            return None
        return dict(((f, None) if isinstance(f, str) else next(iter(f.items()))) for f in self.fields)


OutputValue = Annotated[
    Union[Annotated[str, Tag("output-path")], Annotated[OutputConfig, Tag("output-mapping")]],
    Discriminator(lambda v: "output-path" if isinstance(v, str) else "output-mapping"),
]


class SweepConfig(BaseModel):
    model_config = _strict()
    name: str = "sweep"
    plant: Optional[dict[str, Any]] = None  # required unless map: is given
    map: Optional[dict[str, Any]] = None  # your own map (rfpt_jax.engine.rawmap), instead of plant and controller
    controller: ControllerConfig = ControllerConfig()
    run: RunConfig = RunConfig()
    classify: ClassifyConfig = ClassifyConfig()
    grid: dict[str, GridValue] = {}
    output: Optional[OutputValue] = None  # a path, or {path, fields} (OutputConfig)
    # closed-loop plants only (rfpt_jax.config.closedloop)
    simulation: Optional[clc.SimulationConfig] = None
    kinematics: Optional[clc.KinematicsConfig] = None
    tuning: Optional[clc.TuningConfig] = None
    traces: list[dict[str, float]] = []
    refine: Optional[RefineConfig] = None
    curves: list[CurveRequest] = Field(
        [], description="continuation requests (rfpt_jax.config.curves): fixed points, cascades, LP/PD/NS curves"
    )

    @field_validator("grid")
    @classmethod
    def _grid_values(cls, grid):
        size = math.prod(len(v) if isinstance(v, list) else len(v.values()) for v in grid.values())
        if size > MAX_POINTS:
            raise ValueError(f"the grid has {size} points; at most {MAX_POINTS} are supported")
        return grid

    def axes(self) -> dict[str, np.ndarray]:
        """Grid axes in the order written; their cartesian product is the grid."""
        return {k: (v.values() if isinstance(v, Range) else np.asarray(v, float)) for k, v in self.grid.items()}

    def output_path(self) -> Optional[str]:
        return self.output if isinstance(self.output, str) else (self.output.path if self.output else None)

    def output_fields(self) -> Optional[dict[str, Optional[str]]]:
        """Stored fields of a lean output (:meth:`OutputConfig.stored`); ``None``: every field."""
        return self.output.stored() if isinstance(self.output, OutputConfig) else None

    def log_axes(self) -> dict[str, bool]:
        """Which grid axes are ``logspace`` ranges (refinement interpolates them geometrically)."""
        return {k: isinstance(v, Range) and v.logspace is not None for k, v in self.grid.items()}

    def tolerances(self) -> tuple[float, float]:
        tol, sol_tol = DTYPE_TOLERANCES[self.run.dtype]
        return self.classify.tol or tol, self.classify.sol_tol or sol_tol

    def resolved_dict(self) -> dict:
        d = json.loads(self.model_dump_json())
        for k in (
            *clc.SECTIONS,
            "refine",
            "curves",
            "map",
            "plant",
        ):  # absent optional sections leave configs (and hashes) as before
            if d.get(k) in (None, []):
                d.pop(k, None)
        if "map" in d:  # a map is iterated as written: no controller
            d.pop("controller", None)
        return d

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.resolved_dict(), sort_keys=False)

    def hash(self) -> str:
        """SHA-256 of the resolved config without ``run.chunk``, ``run.devices``, ``run.early_exit``.

        Those only change how the work is split or skipped, never a result (see :mod:`rfpt_jax.sweep.driver`),
        so a sweep can be resumed with another chunk size or device count; every other key,
        including ``--set`` overrides, changes the hash.
        """
        d = self.resolved_dict()
        for k in LAYOUT_KEYS:
            d["run"].pop(k, None)
        text = json.dumps(d, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


def _owner(cfg, plant_cfg, axis: str) -> tuple[str, BaseModel]:
    """The config section (name, validated model) that declares grid axis ``axis``."""
    if cfg.map is not None:
        return "map", plant_cfg
    if axis in CONTROLLER_PARAMS:
        return "controller", cfg.controller
    if axis in clc.TUNING_PARAMS:
        return "tuning", cfg.tuning or clc.TuningConfig()
    if cfg.simulation is not None and axis in type(cfg.simulation).model_fields:
        return "simulation", cfg.simulation
    return "plant", plant_cfg


def _grid_value_problems(model: BaseModel, section: str, axis: str, values, lines) -> list[str]:
    """Check every value of grid axis ``axis`` against the constraints of ``model``'s field.

    The model (the validated controller or plant section) is validated again with each value in
    place of the base value, so field constraints, annotated validators and model validators of
    any plant apply to grid values exactly as to the base value. Reports the first bad value.
    """
    for v in np.unique(values):
        msg = _value_problem(model, axis, float(v))
        if msg is not None:
            return [
                f"grid.{axis}: value {float(v)!r} is not allowed for {section}.{axis}: {msg}"
                f"{line_for(lines, ('grid', axis))}"
            ]
    return []


def _value_problem(model: BaseModel, name: str, value: float) -> Optional[str]:
    """Why ``model`` does not allow ``value`` for its field ``name`` (validated with it in place), or ``None``."""
    try:
        type(model).model_validate({**model.model_dump(), name: value})
    except ValidationError as e:
        return e.errors()[0]["msg"].removeprefix("Value error, ")
    return None


def _yaml_problem(e: yaml.YAMLError) -> str:
    """What is wrong, on one line (a reader error, e.g. a control character, has no ``problem``)."""
    return " ".join(str(getattr(e, "problem", None) or e).split())


def set_override(raw: dict, assignment: str) -> None:
    """Apply ``--set a.b.c=VALUE`` (VALUE parsed as YAML) to a raw config dict."""
    if "=" not in assignment:
        raise ConfigError([f"--set {assignment!r}: expected KEY=VALUE, e.g. controller.A_c=0.3"])
    key, value = assignment.split("=", 1)
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError as e:
        raise ConfigError([f"--set {key}: value is not valid YAML ({_yaml_problem(e)})"]) from None
    set_value(raw, key, parsed)


def set_value(raw: dict, key: str, value: Any) -> None:
    """Set the dotted ``key`` (``controller.A_c``) of a raw config dict to ``value``."""
    node = raw
    parts = key.strip().split(".")
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part) if isinstance(node, dict) else None
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            whole = ".".join(parts[: i + 1])
            raise ConfigError(
                [f"--set {key}: {whole} is {short_repr(nxt)}, not a section; set it whole: --set '{whole}=...'"]
            )
        node = nxt
    node[parts[-1]] = value


def parse_config(
    raw: Any, *, name: str = "sweep", text: str = "", base_dir: Optional[Path] = None, check_code: bool = True
) -> SweepPlan:
    """Validate a raw config mapping and resolve it into a :class:`SweepPlan`.

    ``text``: the YAML source (problems then name their line); ``base_dir``: where a user's
    ``plant.module`` is looked up; ``check_code``: trace the hooks of a user's module once
    (:func:`~rfpt_jax.config.userhooks.check_plan`, which starts JAX; the CLIs call it after
    choosing the devices). Raises :class:`ConfigError` with every problem found
    (:class:`~rfpt_jax.config.errors.UserCodeError` for a user's module that is wrong).
    """
    lines = line_map(text) if text else {}
    if not isinstance(raw, dict):
        raise ConfigError(
            [f"<config>: expected a mapping with plant, controller, run, grid (got {type(raw).__name__})"]
        )
    raw = copy.deepcopy(raw)
    raw.setdefault("name", name)
    cfg, problems = _validate_sections(raw, lines)
    # a plant or map that is not a section: one line, the one saying what a section holds
    problems = [p for p in problems if not p.startswith(("plant: ", "map: "))]
    if "map" in raw:
        return _parse_map(raw, cfg, problems, base_dir, lines, check_code)
    plant_mod, plant_cfg, plant_problems = _validate_plant(raw, base_dir, lines)
    problems += plant_problems
    if cfg is None or plant_cfg is None:
        raise ConfigError(problems)
    user = _user_module(raw["plant"], base_dir)
    plant, plant_base = guarded_call(user, "build", lambda: plant_mod.build(plant_cfg))
    if user is not None:
        user = dataclasses.replace(user, declared=tuple(plant.param_names))
    closed = is_closed_loop(plant)
    plant_label = raw["plant"].get("name") or raw["plant"].get("module")
    what = f"plant {raw['plant'].get('name')!r} is an open-loop response map"
    problems += _loop_problems(cfg, plant, closed, what, lines)
    problems += _grid_problems(cfg, plant, plant_cfg, closed, lines)
    problems += _run_problems(cfg, raw.get("run"), closed, plant_label, lines)
    problems += _refine_problems(cfg, lines)
    problems += _controller_problems(cfg, lines)
    closed_loop = f"continuation needs a map; plant {plant_label!r} is a closed loop (curves are for open-loop maps)"
    base = {} if closed else _base_params(cfg, plant_base, closed)  # a closed loop is refused before its base is read
    problems += _curves_problems(cfg, plant, plant_cfg, base, closed_loop if closed else None, lines)
    if problems:
        raise ConfigError(problems)
    base = _base_params(cfg, plant_base, closed)
    cfg = cfg.model_copy(update={"plant": plant_cfg.model_dump(exclude_none=closed)})
    plan = guarded_call(user, "", lambda: build_plan(cfg, plant, base, user))
    if check_code:
        check_plan(plan)
    return plan


def _user_module(plant_raw: dict, base_dir: Optional[Path]) -> Optional[UserModule]:
    """The user's module named by ``plant.module`` (its parameters filled in once built), or ``None``."""
    spec = plant_raw.get("module")
    if spec is None:
        return None
    file = getattr(load_plant_module(str(spec), base_dir), "__file__", None)  # loaded already: cached
    return UserModule("plant.module", Path(file or str(spec)), ())


def _parse_map(
    raw: dict, cfg: Optional[SweepConfig], problems: list[str], base_dir, lines, check_code: bool
) -> SweepPlan:
    """:func:`parse_config` of a config with a ``map:`` section (your own map, no plant or controller)."""
    for k in ("plant", "controller"):
        if k in raw:
            problems.append(
                f"{k}: not with map: (a map: section is iterated as its step(x, p) is written; "
                f"plant: and controller: are for RFPT maps){line_for(lines, (k,))}"
            )
    map_mod, map_cfg, map_problems = _validate_user_section(raw, "map", base_dir, lines)
    problems += map_problems
    if cfg is None or map_cfg is None:
        raise ConfigError(problems)
    system, base = map_mod.build(map_cfg)
    if not base:
        problems.append(
            f"map: the Config of {system.module!r} declares no float parameter "
            f"(at least one, e.g. x0: float){line_for(lines, ('map',))}"
        )
    problems += _loop_problems(cfg, system, False, "a map: section is an open-loop map", lines)
    problems += _grid_problems(cfg, system, map_cfg, False, lines)
    problems += _run_problems(cfg, raw.get("run"), False, system.module, lines, start=STATE)
    problems += _refine_problems(cfg, lines)
    problems += _curves_problems(cfg, system, map_cfg, base, None, lines)
    if problems:
        raise ConfigError(problems)
    section = map_cfg.model_dump()
    cfg = cfg.model_copy(update={"map": {"module": section.pop("module"), **section}})
    user = UserModule("map.module", Path(getattr(map_mod.module, "__file__", None) or system.module), tuple(base))
    plan = guarded_call(user, "", lambda: build_plan(cfg, system, base, user))
    if check_code:
        check_plan(plan)  # step(x, p) traced once at x0 (rfpt_jax.config.userhooks)
    return plan


def _validate_sections(raw: dict, lines) -> tuple[Optional[SweepConfig], list[str]]:
    """Every section but the plant's parameters, validated by :class:`SweepConfig`."""
    try:
        return SweepConfig.model_validate(raw), []
    except ValidationError as e:
        return None, pydantic_problems(e, (), lines)


def _validate_plant(raw: dict, base_dir: Optional[Path], lines) -> tuple[Any, Optional[BaseModel], list[str]]:
    """The plant's module (shipped, or a user's ``plant.module``) and its validated ``Config``."""
    plant_raw = raw.get("plant")
    if not isinstance(plant_raw, dict):
        if "plant" in raw:
            return None, None, [f"plant: expected a section (a mapping of keys to values){line_for(lines, ('plant',))}"]
        allowed = ", ".join(PLANTS)
        return (
            None,
            None,
            [f"plant: missing section; allowed plants: {allowed} (or your own map: map: {{module: ...}})"],
        )
    if plant_raw.get("module") is not None:  # bring-your-own plant (rfpt_jax.plants.user)
        return _validate_user_section(raw, "plant", base_dir, lines)
    name = plant_raw.get("name")
    if not isinstance(name, str) or name not in PLANTS:
        return (
            None,
            None,
            [f"plant.name: got {name!r}; allowed: {', '.join(PLANTS)}{line_for(lines, ('plant', 'name'))}"],
        )
    plant_mod = PLANTS[name]
    try:
        return plant_mod, plant_mod.Config.model_validate(plant_raw), []
    except ValidationError as e:
        return plant_mod, None, pydantic_problems(e, ("plant",), lines)


def _validate_user_section(
    raw: dict, section: str, base_dir: Optional[Path], lines
) -> tuple[Any, Optional[BaseModel], list[str]]:
    """A user's module named by ``<section>.module`` (a plant, a response function or a map; see
    :mod:`rfpt_jax.plants.user`) as a plant module (``Config``, ``build``) and its validated section."""
    body = raw.get(section)
    where = line_for(lines, (section, "module"))
    if not isinstance(body, dict):
        return None, None, [f"{section}: expected a section {{module: ./my_{section}.py, <parameter>: <value>}}{where}"]
    spec = body.get("module")
    if not isinstance(spec, str) or not spec:
        return None, None, [f"{section}.module: required: the Python file of your {section} (./my_{section}.py){where}"]
    try:
        if section == "map":
            module: Any = SectionModule(load_map_module(spec, base_dir), spec, build_map)
        else:
            module = load_plant_module(spec, base_dir)
            if is_response_module(module):
                module = SectionModule(module, spec, build_response)
        model = module.Config
    except (ValueError, TypeError) as e:
        return None, None, [f"{section}.module: {e}{where}"]
    own = isinstance(module, SectionModule)  # a section the user's Config alone describes
    unknown = [k for k in body if k not in model.model_fields] if own else []
    if unknown:
        names = ", ".join(k for k in model.model_fields if k != "module")
        return (
            None,
            None,
            [
                f"{section}.{k}: not a parameter of {spec!r} (its Config declares: {names}){line_for(lines, (section, k))}"
                for k in unknown
            ],
        )
    try:
        cfg = model.model_validate(body)
        if own:
            module.build(cfg)  # x0, r0 and r_nom are checked by building
    except ValidationError as e:
        return None, None, pydantic_problems(e, (section,), lines)
    except ValueError as e:
        return None, None, [f"{section}.module: {e}{where}"]
    return module, cfg, []


def _loop_problems(cfg: SweepConfig, plant, closed: bool, what: str, lines) -> list[str]:
    """The closed-loop sections: checked for closed-loop plants, refused for open loops
    (``what`` says what the open loop is)."""
    if closed:
        return clc.check(cfg, plant, lambda loc: line_for(lines, loc))
    return [
        f"{k}: only for closed-loop plants ({what}){line_for(lines, (k,))}" for k in clc.SECTIONS if getattr(cfg, k)
    ]


def _grid_problems(cfg: SweepConfig, plant, plant_cfg: BaseModel, closed: bool, lines) -> list[str]:
    """Unknown grid axes, vector parameters as axes, and grid values their field does not allow."""
    allowed = ([] if cfg.map is not None else list(CONTROLLER_PARAMS)) + list(plant.param_names)
    if closed:
        allowed += list(clc.loop_param_names())
    problems = []
    for axis in cfg.grid:
        if axis not in allowed:
            problems.append(
                f"grid.{axis}: unknown grid axis; allowed: {', '.join(allowed)}{line_for(lines, ('grid', axis))}"
            )
        elif axis in plant.param_names and isinstance(getattr(plant_cfg, axis, None), list):
            problems.append(f"grid.{axis}: plant.{axis} is a vector; only scalar parameters can be grid axes")
        else:
            section, model = _owner(cfg, plant_cfg, axis)
            problems += _grid_value_problems(model, section, axis, cfg.axes()[axis], lines)
    return problems


#: ``run`` keys of the open-loop iteration alone, with what a closed loop has instead
OPEN_LOOP_RUN_KEYS = {
    "steps": "its length is simulation.duration",
    "tail": "it is evaluated after simulation.transient",
    "store_tail": "traces: stores the time series of chosen points",
    "bound": "its divergence bound is simulation.bound",
    "early_exit": "an open-loop diagnostic",
    "zero_one": "an open-loop diagnostic",
    "convergence_rate": "an open-loop diagnostic",
    "continuation": "an open-loop analysis",
    "continuation_reverse": "an open-loop analysis",
}


def _run_problems(cfg: SweepConfig, run_raw, closed: bool, plant_label, lines, start: str = "r0") -> list[str]:
    """``run``: a closed loop refuses an open-loop key set to anything but its default (it would
    change nothing; a resolved config, as a result file stores it, holds the defaults); an open
    loop's tail is at most its steps, and ``run.continuation`` follows a grid axis other than
    the initial state ``start`` (``r0``, a map's ``x0``)."""
    if closed:
        given = run_raw if isinstance(run_raw, dict) else {}
        fields = RunConfig.model_fields
        return [
            f"run.{k}: only for open-loop response maps; plant {plant_label!r} is a closed loop ({hint})"
            f"{line_for(lines, ('run', k))}"
            for k, hint in OPEN_LOOP_RUN_KEYS.items()
            if k in given and getattr(cfg.run, k) != fields[k].default
        ]
    run = cfg.run
    if run.tail > run.steps:
        return [f"run: tail ({run.tail}) must be <= steps ({run.steps}){line_for(lines, ('run',))}"]
    cont = run.continuation
    where = line_for(lines, ("run", "continuation"))
    if cont is not None and (cont not in cfg.grid or cont == start):
        return [
            f"run.continuation: got {cont!r}; must be a grid axis other than {start} "
            f"(grid axes: {', '.join(cfg.grid) or 'none'}){where}"
        ]
    return []


def _curves_problems(cfg: SweepConfig, system, model: BaseModel, base, refused: Optional[str], lines) -> list[str]:
    """``curves:`` entries (:func:`rfpt_jax.config.curves.curve_problems`) over the scalar
    parameters a grid axis may be (``system``: the plant or map, ``model`` its validated section);
    ``refused``: why this config has no curves (a closed loop: continuation needs a map)."""
    if not cfg.curves:
        return []
    names = [] if cfg.map is not None else list(CONTROLLER_PARAMS)
    names += [k for k in system.param_names if not isinstance(getattr(model, k, None), list)]

    def check_value(name: str, value: float) -> Optional[str]:
        section, owner = _owner(cfg, model, name)
        msg = _value_problem(owner, name, value)
        return None if msg is None else f"{section}.{name}: {msg}"

    dim = 1 if refused is not None else int(system.dim)  # (a closed loop is refused before its state is read)
    return curve_problems(cfg.curves, names, check_value, base, lines, dim=dim, refused=refused)


def _refine_problems(cfg: SweepConfig, lines) -> list[str]:
    """``refine:``: the flat indices of the finest grid must fit in int64."""
    if cfg.refine is None:
        return []
    K = cfg.refine.factor**cfg.refine.levels
    fine = math.prod((len(v) - 1) * K + 1 for v in cfg.axes().values())
    if fine < 2**62:
        return []
    return [
        f"refine: factor^levels = {cfg.refine.factor}^{cfg.refine.levels} makes a finest grid of "
        f"{float(fine):.3g} points; at most 2^62 (fewer levels or a smaller factor){line_for(lines, ('refine',))}"
    ]


def _controller_problems(cfg: SweepConfig, lines) -> list[str]:
    """Controller parameters the variant and sigmoid need, set neither in the section nor as axes."""
    ctrl = cfg.controller
    needed = ["K_c", "B_c", "A_c", "Lam"]
    if ctrl.variant in NEEDS_K_S:
        needed.append("K_s")
    if ctrl.sigmoid == "truncated":
        needed.append("eps")
    problems = []
    for k in needed:
        if getattr(ctrl, k) is None and k not in cfg.grid:
            why = {"K_s": f" for variant {ctrl.variant}", "eps": " for sigmoid truncated"}.get(k, "")
            problems.append(
                f"controller.{k}: required{why} (set it here or make it a grid axis){line_for(lines, ('controller',))}"
            )
    return problems


def _base_params(cfg: SweepConfig, plant_base: dict[str, float], closed: bool) -> dict[str, float]:
    """Every parameter's value at a point: controller (unset ones 1.0: they are grid axes), plant, loop."""
    base = {k: getattr(cfg.controller, k) for k in CONTROLLER_PARAMS}
    base = {k: (1.0 if v is None else float(v)) for k, v in base.items()}
    base.update(plant_base)
    if closed:
        base.update(clc.base_params(cfg))
    return base


def _orbit_options(cfg: SweepConfig) -> dict[str, Any]:
    """The options of an open-loop orbit problem (:class:`~rfpt_jax.engine.iteration.OrbitProblem`)
    from the run and classify sections."""
    r = cfg.run
    return dict(
        steps=r.steps,
        tail=r.tail,
        store_tail=r.store_tail,
        bound=r.bound,
        max_period=cfg.classify.max_period,
        tol=cfg.tolerances()[0],
        lyap_tol=cfg.classify.lyap_tol,
        seed=r.seed,
        early_exit=64 if r.early_exit else 0,
        zero_one=r.zero_one,
        convergence_rate=r.convergence_rate,
    )


def open_loop_problem(cfg: SweepConfig, plant, base: Mapping[str, float]) -> MapIteration:
    """The open-loop iteration of response map ``plant`` under the controller and run sections."""
    c = cfg.controller
    noisy = "noise" in plant.param_names and (base.get("noise", 0.0) > 0 or "noise" in cfg.grid)
    return MapIteration(
        plant=plant,
        variant=c.variant,
        sigmoid=c.sigmoid,
        sol_tol=cfg.tolerances()[1],
        noisy=noisy,
        **_orbit_options(cfg),
    )


def _values(name: str, axes: Mapping[str, np.ndarray], base: Mapping[str, float]):
    return axes[name] if name in axes else base.get(name, 0.0)


def build_plan(cfg: SweepConfig, plant, base: dict[str, float], user_module: Optional[UserModule] = None) -> SweepPlan:
    """Resolve validated config ``cfg`` (its plant or map section already filled in) for ``plant``
    (from ``user_module``, if a user's)."""
    grid = Grid(cfg.axes(), base)
    run = cfg.run
    warnings: list[str] = []
    if isinstance(plant, UserMap):  # your own map: no controller, nothing RFPT-specific to warn about
        problem: Any = RawMapIteration(system=plant, **_orbit_options(cfg))
    elif is_closed_loop(plant):
        problem = clc.build_problem(cfg, plant)
    else:
        problem = open_loop_problem(cfg, plant, base)
    if not isinstance(plant, UserMap):
        warnings = float32_warnings(
            run.dtype,
            cfg.controller.variant,
            cfg.tolerances()[0],
            _values("K_c", grid.axes, base),
            _values("r_nom", grid.axes, base),
        )
    return SweepPlan(
        name=cfg.name,
        config=cfg,
        plant=plant,
        problem=problem,
        grid=grid,
        log_axes=MappingProxyType(cfg.log_axes()),
        output=Path(cfg.output_path() or Path("sweeps") / f"{cfg.name}.h5"),
        fields=None if cfg.output_fields() is None else MappingProxyType(dict(cfg.output_fields() or {})),
        config_hash=cfg.hash(),
        config_yaml=cfg.to_yaml(),
        dtype=np.dtype(run.dtype),
        chunk=run.chunk,
        devices=run.devices,
        steps=problem.steps,
        traces=tuple(MappingProxyType(dict(t)) for t in cfg.traces),
        refine=None if cfg.refine is None else Refinement(cfg.refine.factor, cfg.refine.levels),
        continuation=None if run.continuation is None else ContinuationAxis(run.continuation, run.continuation_reverse),
        warnings=tuple(warnings),
        curves=tuple(cfg.curves),
        user_module=user_module,
    )


def load_config(
    path: str | os.PathLike, overrides: Union[Sequence[str], Mapping[str, Any], str] = (), *, check_code: bool = True
) -> SweepPlan:
    """Read a YAML config file, apply ``overrides``, validate it and resolve it into a
    :class:`SweepPlan`; raises :class:`ConfigError` with one line per problem
    (:class:`~rfpt_jax.config.errors.UserCodeError` for a user's plant module that is wrong).

    ``overrides``: ``KEY=VALUE`` strings as ``--set`` takes them (a list, or one string), or a
    mapping ``{"controller.A_c": 0.3}`` of dotted keys to Python values; ``check_code``: as
    :func:`parse_config` takes it."""
    path = Path(path)
    if not path.exists():
        shipped = suggestion(str(path))
        hint = f"; did you mean `rfpt-sweep init {shipped}` (writes the shipped config {shipped}.yaml here)?"
        raise ConfigError([f"config file {str(path)!r} does not exist" + (hint if shipped else "")])
    if path.is_dir():
        raise ConfigError([f"config file {str(path)!r} is a directory"])
    try:
        data = path.read_bytes()
        if data.startswith(HDF5_SIGNATURE):
            raise ConfigError(
                [
                    f"config file {str(path)!r} is an HDF5 file (a result file?), not a YAML config: "
                    f"rfpt-sweep info {path} describes a result file, rfpt-plot draws it"
                ]
            )
        text = data.decode()
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError([f"config file {str(path)!r} cannot be read: {e}"]) from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark else ""
        raise ConfigError([f"config file {str(path)!r} is not valid YAML: {_yaml_problem(e)}{where}"]) from None
    if raw is None and not overrides:
        raise ConfigError([f"config file {str(path)!r} is empty (a config has plant, controller and grid sections)"])
    if raw is None:
        raw = {}
    if isinstance(raw, dict):
        apply_overrides(raw, overrides)
    return parse_config(raw, name=path.stem, text=text, base_dir=path.parent, check_code=check_code)


def apply_overrides(raw: dict, overrides: Union[Sequence[str], Mapping[str, Any], str]) -> None:
    """Apply ``overrides`` to a raw config dict: ``--set`` strings (a list, or one string), or a
    mapping of dotted keys to Python values."""
    if isinstance(overrides, Mapping):
        for key, value in overrides.items():
            set_value(raw, str(key), value)
        return
    for assignment in [overrides] if isinstance(overrides, str) else overrides:
        set_override(raw, assignment)


def as_plan(plan: Union[SweepPlan, str, os.PathLike]) -> SweepPlan:
    """``plan`` itself, or the plan of the config file at that path (:func:`load_config`)."""
    if isinstance(plan, SweepPlan):
        return plan
    if isinstance(plan, (str, os.PathLike)):
        return load_config(plan)
    raise TypeError(
        f"plan: expected a SweepPlan (rfpt_jax.load_config(path)) or a config path, got {type(plan).__name__}"
    )
