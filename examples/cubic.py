"""Your own map: the cubic map ``x' = a x - x^3``, odd, so its attractors come in symmetric pairs.

Fixed points ``0`` (multiplier ``a``) and ``+-sqrt(a - 1)`` for ``a > 1`` (multiplier
``3 - 2 a``): for ``1 < a < 2`` every start in ``(-x_max, 0)`` goes to ``-sqrt(a - 1)`` and every
start in ``(0, x_max)`` to ``+sqrt(a - 1)``, where ``x_max = sqrt(a + 1)`` (beyond it the orbit
diverges); monotone for ``a < 1.5``, oscillating above. The pair flips at ``a = 2``; the two
attractors merge into one symmetric chaotic band near ``a = 2.6`` and escape beyond ``a = 3``.

Run it with ``rfpt-sweep examples/cubic.yaml``: its grid over ``x0`` (a parameter, since it is a
float) maps the two basins.
"""

from pydantic import BaseModel, Field


class Config(BaseModel):
    a: float = Field(1.8, description="slope a at the origin")
    x0: float = Field(0.5, description="initial state x_0")


def step(x, p):
    return p["a"] * x - x**3
