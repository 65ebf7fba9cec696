"""Bring your own plant: ``plant: {module: ./my_plant.py, ...}`` or ``plant: {module: pkg.mod}``.

The module must define the same interface as the registered plant modules: ``Config`` (a
pydantic model accepting the ``plant:`` section, e.g. a subclass of
:class:`rfpt_jax.plants.base.MechanicalConfig`) and ``build(cfg) -> (plant, base_params)``,
where ``plant`` implements :mod:`rfpt_jax.plants.base`: its parameters are the float fields of
``Config`` (declared once; :func:`rfpt_jax.plants.base.build_plant` or ``build_mechanical`` pass
their names to the plant, and ``base_params`` holds their values). A path ending in ``.py`` is resolved
against the config file's directory, then the working directory; anything else is imported.
When the problem is built, every hook is traced once and a mistake is one line naming the line
of the module (:mod:`rfpt_jax.config.userhooks`).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Optional

_LOADED: dict[str, ModuleType] = {}


def load_plant_module(spec: str, base_dir: Optional[Path] = None) -> ModuleType:
    """Load (once) and return the plant module named by ``spec``; raises ``ValueError``."""
    if spec.endswith(".py") or "/" in spec:
        candidates = [Path(spec)] if Path(spec).is_absolute() else [(base_dir or Path(".")) / spec, Path(spec)]
        path = next((c.resolve() for c in candidates if c.is_file()), None)
        if path is None:
            raise ValueError(f"plant module file {spec!r} not found")
        key = str(path)
        if key not in _LOADED:
            name = f"rfpt_user_plant_{path.stem}_{abs(hash(key)) % 10**8}"
            mod_spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(mod_spec)  # type: ignore[arg-type]
            sys.modules[name] = module
            try:
                mod_spec.loader.exec_module(module)  # type: ignore[union-attr]
            except Exception as e:  # any error in user code is a config problem
                del sys.modules[name]
                raise ValueError(f"plant module {spec!r} failed to load: {type(e).__name__}: {e}") from None
            _LOADED[key] = module
        module = _LOADED[key]
    else:
        try:
            module = importlib.import_module(spec)
        except Exception as e:
            raise ValueError(f"plant module {spec!r} cannot be imported: {type(e).__name__}: {e}") from None
    missing = [a for a in ("Config", "build") if not hasattr(module, a)]
    if missing:
        raise ValueError(f"plant module {spec!r} lacks {' and '.join(missing)}")
    return module
