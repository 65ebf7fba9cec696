"""A user's static response function ``f(r, p)`` as an open-loop plant: ``plant: {module: ./resp.py, ...}``.

So that RFPT maps of nonlinear responses can be studied as those of the affine plant (thesis 4.1)
are: the module (one Python file, :mod:`rfpt_jax.plants.user`) defines

* ``Config``: a pydantic model of the ``plant:`` section (without ``module``). Its fields
  annotated ``float`` are the plant's parameters (each can be a grid axis). ``r0`` (the initial
  input) and ``r_nom`` (the nominal response) are required, each a float or a list of floats as
  in the affine plant (a list fixes the dimension; a float is broadcast over it and is a
  parameter). A ``float`` field ``noise`` is, as in the affine plant, the standard deviation of a
  Gaussian observation noise on the response.
* ``response(r, p)``: the response ``f(r)``; ``r`` is a 1-D array, ``p`` a mapping of parameter
  names to scalars (the controller's among them); written with ``jax.numpy``, it returns an array
  of the shape of ``r``.

No ``build``: the module is wrapped in :class:`Response`, which implements the interface of an
open-loop plant (``response``, ``nominal``, ``initial``, ``param_names``) as
:mod:`rfpt_jax.plants.affine` does. Example (``examples/cubic_response.py``)::


    class Config(BaseModel):
        a: float = 1.0
        b: float = 1.0
        c: float = 0.05
        r_nom: float = 5.0
        r0: float = -10.0

    def response(r, p):
        return p["a"] * r + p["b"] + p["c"] * r**3
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional

from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.user import float_parameters

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

VECTORS = ("r0", "r_nom")  #: the fields that may be lists (they fix the dimension)


@dataclass(frozen=True)
class Response:
    """An open-loop plant from a user's ``response(r, p)``; values come as ``p``.

    ``r0``, ``r_nom``: the fixed vectors where the config gives lists, else ``None`` (the scalar
    parameter of that name, broadcast over the dimension ``dim``)."""

    fn: Callable
    param_names: tuple[str, ...]
    dim: int = 1
    r0: Optional[tuple[float, ...]] = None
    r_nom: Optional[tuple[float, ...]] = None
    module: str = ""
    units = {"r": "1"}  # as the affine plant: dimensionless, time is the iteration count

    def _vec(self, fixed, p, name, like):
        return jnp.asarray(fixed, like.dtype) if fixed is not None else jnp.full(self.dim, p[name], like.dtype)

    def response(self, r, p, key=None):
        """``f(r) = response(r, p)``; observed as ``f + noise * N(0, 1)`` when a random ``key`` is given."""
        f = jnp.asarray(self.fn(r, p), r.dtype)
        if key is not None:
            f = f + p["noise"] * jax.random.normal(key, f.shape, f.dtype)
        return f

    def nominal(self, p, like):
        return self._vec(self.r_nom, p, "r_nom", like)

    def initial(self, p, like):
        return self._vec(self.r0, p, "r0", like)


def build_response(module, cfg, spec: str = "") -> tuple[Response, dict[str, float]]:
    """The :class:`Response` plant of a loaded response module and its validated ``Config``, and
    the base values of its parameters; raises ``ValueError`` where ``r0`` or ``r_nom`` is
    missing or the lists disagree in length."""
    base = float_parameters(cfg)
    vectors, dims = {}, set()
    for name in VECTORS:
        value = getattr(cfg, name, None)
        if isinstance(value, (list, tuple)) and value:
            vectors[name] = tuple(float(v) for v in value)
            dims.add(len(value))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            base[name] = float(value)
        else:
            raise ValueError(f"plant module {spec!r}: Config needs {name}, a float or a list of floats (got {value!r})")
    if len(dims) > 1:
        raise ValueError(f"plant module {spec!r}: r0 and r_nom have different lengths ({sorted(dims)})")
    dim = dims.pop() if dims else 1
    plant = Response(module.response, tuple(base), dim, vectors.get("r0"), vectors.get("r_nom"), spec)
    return plant, base
