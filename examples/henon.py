"""Your own map: the Henon map ``x' = 1 - a x^2 + y, y' = b x`` (Henon 1976).

At the classical ``a = 1.4, b = 0.3`` the attractor is chaotic with Lyapunov exponents about
``0.4192`` and ``-1.6232`` (their sum is ``ln b``, the log of the constant Jacobian determinant
``-b``). The fixed points exist for ``a > -(1 - b)^2 / 4`` (a fold there) and the stable one
flips at ``a = 3 (1 - b)^2 / 4``.

Run it with ``rfpt-sweep examples/henon.yaml``. The state is two-dimensional (``x0`` a list);
the Lyapunov spectrum is stored (``lyapunov_spectrum``).
"""

import jax.numpy as jnp
from pydantic import BaseModel, Field


class Config(BaseModel):
    a: float = Field(1.4, description="Henon parameter a")
    b: float = Field(0.3, description="Henon parameter b (minus the Jacobian determinant)")
    x0: list[float] = [0.1, 0.1]


def step(x, p):
    return jnp.stack([1.0 - p["a"] * x[0] ** 2 + x[1], p["b"] * x[0]])
