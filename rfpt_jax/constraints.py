"""Reusable pydantic constraints for config models (controller, run, plants).

Every parameter model sets ``allow_inf_nan=False`` (finite values only) and states its physical
constraints as field annotations (``Field(gt=0)``, :data:`NonZero`, ...). Grid values are checked
against the same model (:func:`rfpt_jax.config.schema.parse_config` validates the model with each grid
value in place of the base value), so a new plant gets its grid checks for free by declaring its
constraints on its ``Config`` fields.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, ConfigDict


def _nonzero(x: float) -> float:
    if x == 0:
        raise ValueError("must be nonzero")
    return x


#: a float that must not be zero (e.g. ``B_c``: ``B_c = 0`` turns the RFPT map into the identity)
NonZero = Annotated[float, AfterValidator(_nonzero)]


def strict(**kw) -> ConfigDict:
    """Model config of every config section: unknown keys and NaN/Inf are errors."""
    return ConfigDict(extra="forbid", allow_inf_nan=False, **kw)  # type: ignore[typeddict-item]
