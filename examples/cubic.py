"""Your own map: the cubic map ``x' = a x - x^3``, odd, so its attractors come in symmetric pairs.

Fixed points ``0`` (multiplier ``a``) and ``+-sqrt(a - 1)`` for ``a > 1`` (multiplier
``3 - 2 a``): for ``1 < a < 2`` every start in ``(0, sqrt a)`` goes to ``+sqrt(a - 1)`` (the map
sends that interval into itself) and its mirror image to ``-sqrt(a - 1)``; starts in
``sqrt a < |x0| < sqrt(a + 1)`` land on either side, in interleaved bands, and starts beyond
``sqrt(a + 1)`` diverge. The approach is monotone for ``a < 1.5`` and oscillating above; the pair
flips at ``a = 2``, and the attractors merge into one symmetric chaotic band at larger ``a``.

Run it with ``rfpt-sweep examples/cubic.yaml``: its grid over ``x0`` (a parameter, since it is a
float) maps the two basins.
"""

from pydantic import BaseModel, Field


class Config(BaseModel):
    a: float = Field(1.8, description="slope a at the origin")
    x0: float = Field(0.5, description="initial state x_0")


def step(x, p):
    return p["a"] * x - x**3
