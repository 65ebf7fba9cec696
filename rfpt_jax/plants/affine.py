"""Affine response plant of thesis sections 4.1 and 4.2.

Scalar form ``f(r) = a r + b`` (thesis: ``a = b = 1``) and vector form ``f(r) = a M r + b`` with a
user-given matrix ``M`` (to explore symmetric, skew and indefinite Jacobians, section 3.3). The
nominal ``r_nom`` is constant; the P-type desired response is applied by the iteration driver.

Sweepable scalars: ``a`` (gain on ``M``), ``b``, ``r_nom``, ``r0`` (initial input), ``noise``
(standard deviation of a zero-mean Gaussian observation noise on the response, default 0: the
controller sees ``f(r) + noise * N(0, 1)``, independently per component and step); in the vector
form ``b``, ``r_nom`` and ``r0`` are broadcast over the components unless given as lists.

Constraints (checked for base values and for every grid value): all values finite, ``a != 0``
(a response independent of the input cannot be controlled), ``noise >= 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional, Union

import numpy as np
from pydantic import BaseModel, Field, field_validator, model_validator

from rfpt_jax.constraints import NonZero, strict
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

Scalar = float
VectorOrScalar = Union[float, list[float]]


class Config(BaseModel):
    """``plant:`` section for ``name: affine``. Defaults are the thesis values (4.1)."""

    model_config = strict()
    name: str = "affine"
    a: NonZero = 1.0
    b: VectorOrScalar = 1.0
    r_nom: VectorOrScalar = 5.0
    r0: VectorOrScalar = -10.0
    M: Optional[list[list[float]]] = None
    noise: float = Field(0.0, ge=0, description="std of the Gaussian observation noise on f")

    @field_validator("M")
    @classmethod
    def _square(cls, m):
        if m is not None:
            n = len(m)
            if n == 0 or any(len(row) != n for row in m):
                raise ValueError("M must be a non-empty square matrix (list of equal-length rows)")
            if not np.all(np.isfinite(np.asarray(m, dtype=float))):
                raise ValueError("M entries must be finite")
        return m

    @model_validator(mode="after")
    def _dims(self):
        dim = len(self.M) if self.M is not None else 1
        for field in ("b", "r_nom", "r0"):
            v = getattr(self, field)
            if isinstance(v, list) and len(v) != dim:
                raise ValueError(f"{field} has {len(v)} components but the plant has dimension {dim}")
        return self


@dataclass(frozen=True)
class Affine:
    """Static structure of the affine plant; parameter values are passed to each method."""

    M: tuple[tuple[float, ...], ...] = ((1.0,),)
    b_vec: Optional[tuple[float, ...]] = None
    r_nom_vec: Optional[tuple[float, ...]] = None
    r0_vec: Optional[tuple[float, ...]] = None

    #: scalar parameters that can be grid axes
    param_names = ("a", "b", "r_nom", "r0", "noise")
    units = {"r": "1"}  # the affine map is dimensionless; time is the iteration count

    @property
    def dim(self) -> int:
        return len(self.M)

    def _vec(self, fixed, scalar, like):
        return jnp.asarray(fixed, like.dtype) if fixed is not None else jnp.full(self.dim, scalar, like.dtype)

    def response(self, r, p, key=None):
        """``f(r) = a M r + b``; observed as ``f + noise * N(0, 1)`` when a random ``key`` is given."""
        f = p["a"] * (jnp.asarray(self.M, r.dtype) @ r) + self._vec(self.b_vec, p["b"], r)
        if key is not None:
            f = f + p["noise"] * jax.random.normal(key, f.shape, f.dtype)
        return f

    def nominal(self, p, like):
        return self._vec(self.r_nom_vec, p["r_nom"], like)

    def initial(self, p, like):
        return self._vec(self.r0_vec, p["r0"], like)

    def jacobian(self, p):
        """``df/dr = a M`` (NumPy, for analysis and tests)."""
        return p["a"] * np.asarray(self.M)


def build(cfg: Config) -> tuple[Affine, dict[str, float]]:
    """Plant structure and the base values of its sweepable scalars from a validated config."""

    def split(v):
        return (tuple(float(x) for x in v), 0.0) if isinstance(v, list) else (None, float(v))

    b_vec, b = split(cfg.b)
    r_nom_vec, r_nom = split(cfg.r_nom)
    r0_vec, r0 = split(cfg.r0)
    M = tuple(tuple(float(x) for x in row) for row in cfg.M) if cfg.M is not None else ((1.0,),)
    plant = Affine(M=M, b_vec=b_vec, r_nom_vec=r_nom_vec, r0_vec=r0_vec)
    return plant, {"a": cfg.a, "b": b, "r_nom": r_nom, "r0": r0, "noise": cfg.noise}
