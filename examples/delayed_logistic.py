"""Your own map: the delayed logistic map ``x' = r x (1 - y), y' = x`` (Maynard Smith 1968).

The fixed point ``x = y = 1 - 1/r`` is stable for ``1 < r < 2`` (complex multipliers) and loses
stability at ``r = 2`` in a Neimark-Sacker bifurcation (multipliers ``exp(+-i pi/3)``): beyond it
the orbit fills an invariant circle (quasi-periodic, Lyapunov exponent 0) with locked periodic
windows, until the circle breaks up near ``r = 2.27``.

Run it with ``rfpt-sweep examples/delayed_logistic.yaml``.
"""

import jax.numpy as jnp
from pydantic import BaseModel, Field


class Config(BaseModel):
    r: float = Field(2.1, description="growth rate r")
    x0: list[float] = [0.3, 0.3]


def step(x, p):
    return jnp.stack([p["r"] * x[0] * (1.0 - x[1]), x[0]])
