"""A user's raw map ``x' = F(x, p)`` as a sweep problem: ``map: {module: ./my_map.py, ...}``.

The module (one Python file, loaded as a user's plant is, :mod:`rfpt_jax.plants.user`) defines

* ``Config``: a pydantic model of the ``map:`` section (without ``module``). Its fields annotated
  ``float`` are the map's parameters (each can be a grid axis); ``x0`` is the initial state, a
  float (then ``x0`` is a parameter too, so a grid over it maps basins) or a list of floats (the
  dimension of the state).
* ``step(x, p)``: the next state; ``x`` is a 1-D array (length 1 for a scalar ``x0``), ``p`` a
  mapping of parameter names to scalars; written with ``jax.numpy``, it returns an array of the
  shape of ``x``.

:class:`RawMapIteration` iterates it from ``x0`` with the orbit machinery and the classification
of the RFPT maps (:class:`rfpt_jax.engine.iteration.OrbitProblem`). There is no solution ``r*``:
every fixed point the orbit converges to is "the" fixed point, so codes 0 ``monotone`` and 1
``precursor`` read as monotone and oscillating (alternating) convergence to a fixed point, and 5
``spurious`` never occurs.

Example (``examples/logistic.py``)::


    class Config(BaseModel):
        r: float = 3.5
        x0: float = 0.2

    def step(x, p):
        return p["r"] * x * (1 - x)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional

from rfpt_jax.engine.iteration import OrbitProblem
from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.user import float_parameters

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

STATE = "x0"  #: the initial state's field of a map's ``Config``


@dataclass(frozen=True)
class UserMap:
    """A user's map: ``step(x, p)``, its parameter names and its initial state.

    ``x0``: the fixed initial state of a vector map, or ``None`` when ``x0`` is a scalar
    parameter. ``module``: the module as the config names it (for messages)."""

    step: Callable
    param_names: tuple[str, ...]
    x0: Optional[tuple[float, ...]]
    module: str = ""
    units = {"r": "1"}  # a raw map is dimensionless; time is the iteration count

    @property
    def dim(self) -> int:
        return 1 if self.x0 is None else len(self.x0)

    def initial(self, p, dtype):
        """The initial state (1-D) at parameter values ``p``."""
        if self.x0 is None:
            return jnp.reshape(jnp.asarray(p[STATE], dtype), (1,))
        return jnp.asarray(self.x0, dtype)

    def next(self, x, p):
        """``step(x, p)`` as an array of ``x``'s dtype."""
        return jnp.asarray(self.step(x, p), x.dtype)


def build_map(module, cfg, spec: str = "") -> tuple[UserMap, dict[str, float]]:
    """The :class:`UserMap` of a loaded map ``module`` and its validated ``Config`` ``cfg``, and
    the base values of its parameters; raises ``ValueError`` for an ``x0`` that is neither a
    number nor a non-empty list of numbers."""
    x0 = getattr(cfg, STATE, None)
    base = float_parameters(cfg, (STATE,))
    if STATE in base:
        vector = None
    elif isinstance(x0, (list, tuple)) and x0 and all(isinstance(v, (int, float)) for v in x0):
        vector = tuple(float(v) for v in x0)
    else:
        raise ValueError(f"map module {spec!r}: Config needs x0, a float or a non-empty list of floats (got {x0!r})")
    return UserMap(module.step, tuple(base), vector, spec), base


@dataclass(frozen=True)
class RawMapIteration(OrbitProblem):
    """The orbit of a user's map from its ``x0``, classified as the RFPT maps are (no solution
    ``r*``: a converged orbit is at "the" fixed point, so ``spurious`` never occurs).

    ``params`` holds the map's parameters (and optionally ``_index``, unused: a raw map has no
    noise)."""

    system: UserMap = None  # type: ignore[assignment]

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return self.system.param_names

    def param_dtype(self, params):
        return jnp.asarray(params[self.system.param_names[0]]).dtype

    def map_fn(self, params, key=None):
        """The one-step map ``x, n -> step(x, p)`` (``key`` is ignored: no noise)."""
        p = {k: v for k, v in params.items() if k != "_index"}

        def step(x, n=0):
            return self.system.next(x, p)

        return step

    def initial(self, p):
        return self.system.initial(p, self.param_dtype(p))

    def at_solution(self, x, p):
        return jnp.ones((), bool)
