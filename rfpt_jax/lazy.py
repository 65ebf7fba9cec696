"""Modules imported on first use, so that reading and validating a config never imports JAX.

Modules on the config path import JAX through a stand-in that imports the real module when one
of its attributes is first read (inside a function, at trace time), while type checkers see the
real module::

    from typing import TYPE_CHECKING

    from rfpt_jax.lazy import lazy_module

    if TYPE_CHECKING:
        import jax.numpy as jnp
    else:
        jnp = lazy_module("jax.numpy")

Nothing evaluated at import time (decorators, defaults, module constants) may read such a
module. ``importlib.util.LazyLoader`` is no substitute: finding ``jax.numpy``'s spec imports ``jax``.
"""

from __future__ import annotations

import importlib
import types
from typing import Any


class LazyModule(types.ModuleType):
    """Stand-in for the module named ``__name__``: the first attribute read imports it; each
    attribute read is then kept, so later reads cost what a real module's do."""

    def __getattr__(self, attr: str) -> Any:
        value = getattr(importlib.import_module(self.__name__), attr)
        setattr(self, attr, value)
        return value

    def __repr__(self) -> str:
        return f"<lazy module {self.__name__!r}>"


_STAND_INS: dict[str, LazyModule] = {}


def lazy_module(name: str) -> Any:
    """The stand-in of module ``name`` (one per name), importing it on first attribute access."""
    if name not in _STAND_INS:
        _STAND_INS[name] = LazyModule(name)
    return _STAND_INS[name]
