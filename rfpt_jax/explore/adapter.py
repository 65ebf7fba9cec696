"""The explorer's one contact with the sweep API: load a target, re-grid a config, sweep a grid.

Everything the explorer needs from configs, problems and sweeps goes through these functions, so
a change of the public sweep API is a change here only.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from rfpt_jax.config.errors import UserCodeError
from rfpt_jax.config.plan import SweepPlan
from rfpt_jax.config.schema import HDF5_SIGNATURE, ConfigError, apply_overrides, load_config, parse_config
from rfpt_jax.config.userhooks import check_plan
from rfpt_jax.io.storage import load_result

#: points per chunk of the explorer's sweeps: a zoomed window at any resolution above it and the
#: first map share one compiled program (a new window does not recompile)
CHUNK = 4096


class Cancelled(Exception):
    """A sweep was abandoned (the user zoomed elsewhere); nothing of it is kept."""


@dataclass(frozen=True)
class Target:
    """What an explorer session was started on.

    ``kind``: ``"config"`` (a live session: the config is swept in the session) or ``"result"``
    (a file session: the map is the file, recomputation uses the config stored in it).
    ``resolved`` is ``None`` when the file's config cannot be resolved (then nothing is
    recomputed: ``problem_note`` says why)."""

    path: Path
    kind: str
    raw: dict  # the config as a mapping (written back, with a new grid, by "save this view")
    resolved: Optional[SweepPlan]
    result: Any = None  # rfpt_jax.io.storage.Result of a file session
    problem_note: str = ""


def user_module_section(raw: dict) -> Optional[dict]:
    """The section of a config mapping that names a user's module (``plant: {module: ...}`` or
    ``map: {module: ...}``: runs code), or ``None``."""
    for key in ("plant", "map"):
        section = raw.get(key) if isinstance(raw, dict) else None
        if isinstance(section, dict) and section.get("module") is not None:
            return section
    return None


def names_plant_module(raw: dict) -> bool:
    """Whether a config mapping names a user's plant or map module (runs code)."""
    return user_module_section(raw) is not None


def load_target(
    path,
    *,
    trust_plant_module: bool = False,
    overrides: Union[Sequence[str], Mapping] = (),
    check_code: bool = True,
) -> Target:
    """A config (``.yaml``/``.yml``, with ``overrides`` applied as :func:`load_config` applies
    them) or a result file (anything HDF5; no overrides: its config is the file's);
    raises :class:`ConfigError` with one line for a bad target. A file whose stored config names
    a plant module is opened without loading that module unless ``trust_plant_module``.
    ``check_code``: trace a user module's hooks now (:func:`load_config`); without it, call
    :func:`check_target` once the devices are chosen."""
    path = Path(path)
    if not path.exists():
        raise ConfigError([f"target {str(path)!r} does not exist (give a YAML config or an rfpt-sweep result file)"])
    if path.is_dir():
        raise ConfigError([f"target {str(path)!r} is a directory (give a YAML config or an rfpt-sweep result file)"])
    if _is_hdf5(path):
        if overrides:
            raise ConfigError(
                [f"--set: {str(path)!r} is a result file, whose config is fixed; --set applies to a config"]
            )
        return _load_result_target(path, trust_plant_module, check_code)
    import yaml

    resolved = load_config(path, overrides, check_code=check_code)
    raw = yaml.safe_load(path.read_text()) or {}
    apply_overrides(raw, overrides)
    section = user_module_section(raw)
    if section is not None:  # make the module path absolute so a saved view finds it again
        module = path.parent / str(section["module"])
        if module.is_file():
            section["module"] = str(module.resolve())
    return Target(path=path, kind="config", raw=raw, resolved=resolved)


def _is_hdf5(path: Path) -> bool:
    with open(path, "rb") as f:
        return f.read(len(HDF5_SIGNATURE)) == HDF5_SIGNATURE


def check_target(target: Target) -> None:
    """Trace the hooks of the target's user module (if any) once; raises :class:`UserCodeError`."""
    if target.resolved is not None:
        check_plan(target.resolved)


def _load_result_target(path: Path, trust: bool, check_code: bool) -> Target:
    import warnings

    import yaml

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an incomplete file is shown as it is (missing points grey)
            result = load_result(path)
    except (OSError, ValueError, KeyError) as e:
        raise ConfigError([f"target {str(path)!r} is not an rfpt-sweep result file ({e})"]) from None
    raw = yaml.safe_load(result.attrs["config"]) or {}
    section = user_module_section(raw)
    if section is not None and not trust:
        note = (
            f"the stored config names the module {section['module']!r}, which runs code: "
            "not loaded (start with --trust-plant-module to recompute)"
        )
        return Target(path=path, kind="result", raw=raw, resolved=None, result=result, problem_note=note)
    try:
        resolved = parse_config(
            copy.deepcopy(raw), name=str(raw.get("name", path.stem)), base_dir=path.parent, check_code=check_code
        )
    except UserCodeError:
        raise
    except ConfigError as e:
        note = f"the stored config cannot be resolved here ({e.problems[0]}); nothing is recomputed"
        return Target(path=path, kind="result", raw=raw, resolved=None, result=result, problem_note=note)
    return Target(path=path, kind="result", raw=raw, resolved=resolved, result=result)


def axes_of(resolved: SweepPlan) -> dict[str, np.ndarray]:
    """Grid axes as the result file stores them (a continuation axis last)."""
    from rfpt_jax.sweep.continuation import file_layout

    return dict(file_layout(resolved).file_axes)


def log_axes(resolved: SweepPlan) -> dict[str, bool]:
    return dict(resolved.log_axes)


def with_grid(raw: dict, grid: dict, *, name: Optional[str] = None, output: Optional[str] = None) -> dict:
    """A copy of the config mapping ``raw`` with ``grid`` (YAML grid entries) in place of its grid."""
    out = copy.deepcopy(raw)
    out["grid"] = grid
    out.pop("traces", None)  # stored traces name points of the original grid
    out.pop("refine", None)  # a window is a plain grid
    if name is not None:
        out["name"] = name
    if output is not None:
        out["output"] = output
    return out


def resolve(raw: dict, base_dir: Optional[Path] = None) -> SweepPlan:
    """The plan of a window or view of the target (whose plant was checked when it was loaded)."""
    return parse_config(copy.deepcopy(raw), name=str(raw.get("name", "sweep")), base_dir=base_dir, check_code=False)


def problem_of(resolved: SweepPlan):
    """The per-point problem (open-loop map or closed loop) of a resolved config."""
    return resolved.problem


def is_closed_loop(resolved: SweepPlan) -> bool:
    from rfpt_jax.plants.registry import is_closed_loop as closed

    return bool(closed(resolved.plant))


def sweep_grid(
    resolved: SweepPlan,
    *,
    chunk: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
    cancelled: Callable[[], bool] = lambda: False,
) -> dict[str, np.ndarray]:
    """Sweep the config's grid in memory, exactly as ``rfpt-sweep`` sweeps it into a file.

    Arrays have the file's grid shape (:func:`axes_of`). ``progress(done, total)`` is called
    after every chunk; when ``cancelled()`` turns true the sweep stops with :class:`Cancelled`.
    """
    from rfpt_jax.sweep.continuation import file_layout
    from rfpt_jax.sweep.driver import field_specs, local_devices, run_chunks

    chunk = chunk or CHUNK
    sp = file_layout(resolved)
    dtype = resolved.dtype
    specs = field_specs(resolved.problem, sp.grid.base, dtype)
    per = sp.per_point
    out = {k: np.empty((sp.grid.size * per, *s.trailing), s.dtype) for k, s in specs.items()}
    step = max(1, chunk // per)
    done = [0]

    def store(i, start, stop, res):
        if cancelled():
            raise Cancelled()
        for k, v in res.items():
            out[k][start * per : stop * per] = v.reshape(-1, *v.shape[2:]) if per > 1 else v
        done[0] += stop - start
        if progress is not None:
            progress(done[0], sp.grid.size)

    if cancelled():
        raise Cancelled()
    run_chunks(sp.problem, sp.grid, chunk=step, dtype=dtype, n_devices=len(local_devices()), on_chunk=store)
    shape = tuple(len(v) for v in sp.file_axes.values())
    return {k: v.reshape(shape + specs[k].trailing) for k, v in out.items()}


def write_result(resolved: SweepPlan, path: Path) -> None:
    """Sweep the config into a result file, as ``rfpt-sweep CONFIG --out PATH --force`` does, in
    chunks of :data:`CHUNK` points (the chunk size never changes a result; this one reuses the
    program compiled for the window)."""
    from rfpt_jax.sweep.runner import sweep_to_file

    sweep_to_file(dataclasses.replace(resolved, chunk=CHUNK), Path(path), force=True)


def configure_devices(resolved: Optional[SweepPlan] = None) -> None:
    """One CPU device per core (or ``run.devices``), as ``rfpt-sweep`` does; before JAX is used."""
    from rfpt_jax.sweep.driver import configure_cpu_devices, enable_compilation_cache

    configure_cpu_devices(resolved.devices if resolved is not None else None)
    enable_compilation_cache()
