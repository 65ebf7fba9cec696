"""Your own map: the logistic map ``x' = r x (1 - x)`` (May 1976).

Fixed point ``x* = 1 - 1/r`` with multiplier ``2 - r``: monotone convergence for ``1 < r < 2``,
oscillating for ``2 < r < 3``; the period-doubling cascade from ``r = 3`` (period 2),
``1 + sqrt 6 = 3.449...`` (period 4), ... accumulates at ``r = 3.5699...``; the period-3 window
opens at ``1 + sqrt 8 = 3.828...``; at ``r = 4`` the map is chaotic with Lyapunov exponent ``ln 2``.

Run it with ``rfpt-sweep examples/logistic.yaml`` (the config names this file with
``map: {module: ./logistic.py, ...}``). The float fields of ``Config`` are the parameters (grid
axes); ``x0`` is the initial state (a float: it is a parameter too).
"""

from pydantic import BaseModel, Field


class Config(BaseModel):
    r: float = Field(3.5, description="growth rate r")
    x0: float = Field(0.2, description="initial state x_0")


def step(x, p):
    return p["r"] * x * (1.0 - x)
