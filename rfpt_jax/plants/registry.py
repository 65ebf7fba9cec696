"""Plant registry: name -> module exposing ``Config`` (pydantic model) and ``build(config)``."""

from __future__ import annotations

from types import ModuleType

from rfpt_jax.plants import (
    aeroplane,
    affine,
    brusselator,
    brusselator_cstr,
    cartbeam3dof,
    caster_cart,
    luenberger,
    spring4,
    springs2dof,
    tora,
    twomass,
    vanderpol,
    wing,
    wmr_dc,
)

PLANTS: dict[str, ModuleType] = {
    "affine": affine,
    "tora": tora,
    "vanderpol": vanderpol,
    "springs2dof": springs2dof,
    "cartbeam3dof": cartbeam3dof,
    "brusselator": brusselator,
    "brusselator_cstr": brusselator_cstr,
    "luenberger": luenberger,
    "spring4": spring4,
    "wing": wing,
    "twomass": twomass,
    "wmr_dc": wmr_dc,
    "aeroplane": aeroplane,
    "caster_cart": caster_cart,
}


def get_plant_module(name: str) -> ModuleType:
    try:
        return PLANTS[name]
    except KeyError:
        raise ValueError(f"unknown plant {name!r}; allowed: {', '.join(PLANTS)}") from None


def is_closed_loop(plant) -> bool:
    """A plant object with exact ``dynamics`` (closed loop) rather than a ``response`` map."""
    return hasattr(plant, "dynamics") and hasattr(plant, "control")
