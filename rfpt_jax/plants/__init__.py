"""Plant registry: name -> module exposing ``Config`` (pydantic model) and ``build(config)``."""

from __future__ import annotations

from types import ModuleType

from rfpt_jax.plants import affine

PLANTS: dict[str, ModuleType] = {"affine": affine}


def get_plant_module(name: str) -> ModuleType:
    try:
        return PLANTS[name]
    except KeyError:
        raise ValueError(f"unknown plant {name!r}; allowed: {', '.join(PLANTS)}") from None
