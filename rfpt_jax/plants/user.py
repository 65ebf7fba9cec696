"""Bring your own plant: ``plant: {module: ./my_plant.py, ...}`` or ``plant: {module: pkg.mod}``;
or your own map: ``map: {module: ./my_map.py, ...}``.

A plant module defines the same interface as the registered plant modules: ``Config`` (a
pydantic model accepting the ``plant:`` section, e.g. a subclass of
:class:`rfpt_jax.plants.base.MechanicalConfig`) and ``build(cfg) -> (plant, base_params)``,
where ``plant`` implements :mod:`rfpt_jax.plants.base`: its parameters are the float fields of
``Config`` (declared once; :func:`rfpt_jax.plants.base.build_plant` or ``build_mechanical`` pass
their names to the plant, and ``base_params`` holds their values). A module with ``Config`` and
``response(r, p)`` instead of ``build`` is a static response function
(:mod:`rfpt_jax.plants.response`); a map module has ``Config`` and ``step(x, p)``
(:mod:`rfpt_jax.engine.rawmap`). A path ending in ``.py`` is resolved against the config file's
directory, then the working directory; anything else is imported. When the problem is built,
every hook is traced once and a mistake is one line naming the line of the module
(:mod:`rfpt_jax.config.userhooks`).
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Callable, Optional

if TYPE_CHECKING:
    from pydantic import BaseModel

_LOADED: dict[str, ModuleType] = {}


def load_plant_module(spec: str, base_dir: Optional[Path] = None) -> ModuleType:
    """Load (once) and return the plant module named by ``spec`` (``Config`` and ``build``, or
    ``Config`` and ``response``); raises ``ValueError``."""
    module = load_user_module(spec, base_dir, "plant")
    response = hasattr(module, "response") and not hasattr(module, "build")
    hooks = ("Config",) if response else ("Config", "build")
    missing = [a for a in hooks if not hasattr(module, a)]
    if missing:
        raise ValueError(
            f"plant module {spec!r} lacks {' and '.join(missing)}"
            + (" (or a static response function response(r, p))" if "build" in missing else "")
        )
    return module


def load_map_module(spec: str, base_dir: Optional[Path] = None) -> ModuleType:
    """Load (once) and return the map module named by ``spec`` (``Config`` and ``step``); raises ``ValueError``."""
    module = load_user_module(spec, base_dir, "map")
    missing = [a for a in ("Config", "step") if not hasattr(module, a)]
    if missing:
        raise ValueError(f"map module {spec!r} lacks {' and '.join(missing)}")
    return module


def is_response_module(module: ModuleType) -> bool:
    """A user's plant module that is a static response function (``response``, no ``build``)."""
    return not hasattr(module, "build")


def float_parameters(cfg, vectors: tuple[str, ...] = ()) -> dict[str, float]:
    """Base values of the parameters of a user's response or map ``Config``: its fields annotated
    ``float``, and those of ``vectors`` whose value is a number (not a list)."""
    out = {}
    for name, info in type(cfg).model_fields.items():
        value = getattr(cfg, name)
        is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if is_number and (info.annotation is float or name in vectors):
            out[name] = float(value)
    return out


def load_user_module(spec: str, base_dir: Optional[Path] = None, kind: str = "plant") -> ModuleType:
    """Load (once) and return the user's module named by ``spec``; raises ``ValueError``."""
    if spec.endswith(".py") or "/" in spec:
        candidates = [Path(spec)] if Path(spec).is_absolute() else [(base_dir or Path(".")) / spec, Path(spec)]
        path = next((c.resolve() for c in candidates if c.is_file()), None)
        if path is None:
            raise ValueError(f"{kind} module file {spec!r} not found")
        key = str(path)
        if key not in _LOADED:
            name = f"rfpt_user_{kind}_{path.stem}_{abs(hash(key)) % 10**8}"
            mod_spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(mod_spec)  # type: ignore[arg-type]
            sys.modules[name] = module
            try:
                mod_spec.loader.exec_module(module)  # type: ignore[union-attr]
            except Exception as e:  # any error in user code is a config problem
                del sys.modules[name]
                raise ValueError(f"{kind} module {spec!r} failed to load: {type(e).__name__}: {e}") from None
            _LOADED[key] = module
        module = _LOADED[key]
    else:
        try:
            module = importlib.import_module(spec)
        except Exception as e:
            raise ValueError(f"{kind} module {spec!r} cannot be imported: {type(e).__name__}: {e}") from None
    return module


@functools.lru_cache(maxsize=None)
def section_model(config_cls: type) -> type[BaseModel]:
    """A user's pydantic ``Config`` extended by its section's ``module`` key, with unknown keys
    refused (so the validated section, dumped, is the section as a result file stores it);
    raises ``TypeError`` where ``config_cls`` is not a pydantic model."""
    from pydantic import BaseModel, ConfigDict

    if not (isinstance(config_cls, type) and issubclass(config_cls, BaseModel)):
        raise TypeError("Config must be a pydantic model (class Config(pydantic.BaseModel))")

    base: type[BaseModel] = config_cls

    class Section(base):  # type: ignore[valid-type, misc]
        model_config = ConfigDict(**{**base.model_config, "extra": "forbid"})
        module: Optional[str] = None

    Section.__name__ = Section.__qualname__ = config_cls.__name__
    return Section


@dataclass(frozen=True)
class SectionModule:
    """A user's response-function or map module as the config sees a plant module: ``Config``
    (the user's, with the section's ``module`` key) and ``build(cfg) -> (object, base_params)``,
    ``builder(module, cfg, spec)`` (:func:`rfpt_jax.plants.response.build_response`,
    :func:`rfpt_jax.engine.rawmap.build_map`)."""

    module: ModuleType
    spec: str
    builder: Callable[[ModuleType, Any, str], tuple[Any, dict[str, float]]]

    @property
    def Config(self) -> type[BaseModel]:  # noqa: N802 (the plant-module interface's name)
        return section_model(self.module.Config)

    def build(self, cfg) -> tuple[Any, dict[str, float]]:
        return self.builder(self.module, cfg, self.spec)
