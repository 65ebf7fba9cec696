"""Config models of a time signal ``constant + sum of sines + spline`` (times a smooth start):
the nominal trajectories of ``kinematics.nominal`` and signals in plant configs (the aeroplane's
throttle disturbance). :meth:`NominalConfig.spec` gives the static
:class:`~rfpt_jax.controllers.kinematics.NominalSpec` the engine evaluates."""

from __future__ import annotations

from typing import Optional

from pydantic import BaseModel, Field, model_validator

from rfpt_jax.constraints import strict
from rfpt_jax.controllers.kinematics import NominalSpec


def _strict():
    return strict()


class Sine(BaseModel):
    model_config = _strict()
    amplitude: float
    omega: float
    phase: float = 0.0


class Spline(BaseModel):
    model_config = _strict()
    t: list[float]
    y: list[float]

    @model_validator(mode="after")
    def _knots(self):
        if len(self.t) < 2 or len(self.t) != len(self.y):
            raise ValueError("spline needs t and y of equal length >= 2")
        if not all(b > a for a, b in zip(self.t, self.t[1:])):
            raise ValueError("spline knots t must be strictly increasing")
        return self


class NominalConfig(BaseModel):
    """Nominal of one output: ``constant + sum of sines + spline``, times the smooth start if ``tau``."""

    model_config = _strict()
    constant: float = 0.0
    sines: list[Sine] = []
    spline: Optional[Spline] = None
    tau: Optional[float] = Field(None, gt=0, description="smooth start time constant [s]")

    def spec(self) -> NominalSpec:
        sp = self.spline
        return NominalSpec.make(
            self.constant,
            [(s.amplitude, s.omega, s.phase) for s in self.sines],
            sp.t if sp else (),
            sp.y if sp else (),
            self.tau,
        )
