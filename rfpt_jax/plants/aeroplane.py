"""Small aeroplane, linearised: two decoupled LTI subsystems ``x' = A x + B u_c`` (thesis 6.1.2,
(6.3)). ``plant.subsystem`` picks one (one RFPT controller each).

**Matrices.** The printed ``A_long`` is garbled: read as MATLAB column blocks, the first 24
printed numbers are columns 1-4 row by row and the last two printed rows are columns 5 and 6
(:func:`longitudinal_matrix`; our reconstruction: ``theta' = q``, ``h' = sin(th) u - cos(th) w
+ Va theta`` with ``Va = 23``, ``-g cos(th) = -9.7967``; eigenvalues short period ``-4.43 +- 10.1i``,
phugoid ``-0.055 +- 0.57i``, ``-2.90`` and ``~0`` (the height); the literal reading has
``+8.2 +- 16.4i``). ``A_lat`` as printed (eigenvalues ``-19.7``, ``-1.32 +- 5.60i``, spiral
``+0.061``, heading 0).

**Longitudinal** (``x = (u, w, q, theta, h, Omega)``, inputs elevator and throttle; controlled
``u`` with the response ``u''`` and ``w`` with ``w'``, ``orders = (2, 1)``: (6.3) is ``(Lam +
d/dt)^3 Int e_u = 0`` and ``(Lam + d/dt)^2 Int e_w = 0``, i.e. ``kinematics.form: pid``). The
throttle acts on ``Omega'`` only, so ``u''`` (the time derivative of row 1) brings it in.
Our reading of the under-determined inverse: the elevator ``e_n`` solves row 2 at ``w'_Req``
(``w' = A_2 x + B_21 e``), its rate is the backward difference ``(e_n - e_{n-1}) / dt`` ("the
elevator signal can be integrated from an initial estimation according to its time-derivative"),
and the throttle solves the differentiated row 1 at ``u''_Req``:
``u'' = A_1 (A x + B u_c) + B_11 e'``. The exact plant holds ``u_c`` over the cycle; the state
keeps the previous and the held elevator (``hold``), so ``u' = A_1 x + B_11 e`` is measurable
and the realized ``u''`` of a cycle is ``A_1 x' + B_11 (e_n - e_{n-1}) / dt`` (the jump of ``u'``
at the elevator step, spread over the cycle; ``dt`` is bound by ``with_cycle``). A throttle
disturbance ``d(t)`` (shape n.g. in Fig 6.13: ``plant.disturbance``, a nominal-like signal times
``d_gain``) enters the exact plant only; a clock in the state carries the time (its tangent is
cut, so it adds no neutral Lyapunov direction).

**Lateral** (``x = (v, p, r, phi, psi)``, inputs aileron and rudder; controlled ``v, r`` with the
responses ``v', r'``): a 2x2 solve of rows ``v, r`` of the model.

**Model** (cases of 6.1.2.3/6.1.2.4): ``A^ = A_ratio A``, ``B^ = B_ratio B`` (0.8/0.8 or
0.9/1). **Scaling** ("the smaller components were multiplied by a factor of 50";
which components is our guess): the map deforms ``(s_1 r_1, s_2 r_2)`` with ``scale = (s_1, s_2)`` (the
engine's allocation hook, ``control_d`` unscales); default ``(1, 50)`` on ``w'`` resp. ``r'``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Literal, Optional

import numpy as np
from pydantic import Field, model_validator

from rfpt_jax.controllers.kinematics import NominalSpec
from rfpt_jax.controllers.signal_config import NominalConfig
from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import Plant, PlantConfig, build_plant

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

#: ``A_long`` as printed, row by row
A_LONG_PRINTED = (
    -0.2197,
    +0.6002,
    -1.4882,
    -9.7967,
    -0.5820,
    -4.1204,
    22.4024,
    -0.6461,
    +0.4823,
    -4.5284,
    -4.7512,
    +0.0000,
    +0.0000,
    +0.0000,
    +1.0000,
    +0.0000,
    +0.0658,
    -0.9978,
    +0.0000,
    22.9997,
    32.1012,
    2.1170,
    +0.0000,
    +0.0000,
    -0.0001,
    +0.0009,
    +0.0000,
    +0.0000,
    +0.0000,
    -0.0295,
    +0.0108,
    +0.0000,
    -0.0084,
    +0.0000,
    +0.0000,
    -2.7813,
)
B_LONG = ((0.3246, 0.0), (-2.1520, 0.0), (-29.8216, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 448.5357))
A_LAT = (
    (-0.6373, 1.5135, -22.9498, 9.7967, 0.0),
    (-4.1919, -20.6283, 9.9282, 0.0, 0.0),
    (0.6798, -2.6757, -1.0377, 0.0, 0.0),
    (0.0, 1.0000, 0.0659, 0.0, 0.0),
    (0.0, 0.0, 1.0022, 0.0, 0.0),
)
B_LAT = ((-1.2510, 3.1931), (-109.8373, 1.9763), (-4.3307, -20.1754), (0.0, 0.0), (0.0, 0.0))


def longitudinal_matrix(printed=A_LONG_PRINTED) -> np.ndarray:
    """The printed 36 numbers as MATLAB column blocks: the first 24 are columns 1-4 row by
    row, the next 6 column 5, the last 6 column 6."""
    v = np.asarray(printed, float)
    A = np.zeros((6, 6))
    A[:, :4] = v[:24].reshape(6, 4)
    A[:, 4], A[:, 5] = v[24:30], v[30:36]
    return A


class Config(PlantConfig):
    """``plant: {name: aeroplane, subsystem: longitudinal|lateral, ...}`` (see the module)."""

    subsystem: Literal["longitudinal", "lateral"] = "longitudinal"
    A_ratio: float = Field(0.8, gt=0, description="model A^ = A_ratio A (case 1: 0.8, case 2: 0.9)")
    B_ratio: float = Field(0.8, gt=0, description="model B^ = B_ratio B (case 1: 0.8, case 2: 1)")
    scale: list[float] = Field([1.0, 50.0], description="factors of the two deformed components (thesis 6.1.2: 50)")
    d_gain: float = Field(1.0, description="throttle disturbance multiplier (longitudinal; 0: none)")
    disturbance: NominalConfig = Field(NominalConfig(), description="shape of the throttle disturbance d(t)")
    x0: Optional[list[float]] = None  # initial deviation from trim (6 resp. 5 components)
    limit: float = Field(1e3, gt=0, description="|state| above this counts as divergence")

    @model_validator(mode="after")
    def _dims(self):
        n = 6 if self.subsystem == "longitudinal" else 5
        if self.x0 is None:
            self.x0 = [0.0] * n
        elif len(self.x0) != n:
            raise ValueError(f"x0 has {len(self.x0)} components but the {self.subsystem} subsystem has {n} states")
        if len(self.scale) != 2 or not all(s > 0 for s in self.scale):
            raise ValueError("scale needs 2 positive factors (one per deformed component)")
        return self


@dataclass(frozen=True)
class _Linear(Plant):
    """What both subsystems share: the model matrices, the scaled deformation space, validity."""

    x0: tuple
    scale: tuple = (1.0, 50.0)

    n_u = 2
    n_out = 2
    n_d = 2

    def exact(self, dtype):
        return jnp.asarray(self.A, dtype), jnp.asarray(self.B, dtype)

    def model(self, p, dtype):
        A, B = self.exact(dtype)
        return p["A_ratio"] * A, p["B_ratio"] * B

    def allocate(self, x, r, p):
        return r * jnp.asarray(self.scale, r.dtype)

    def control_d(self, x, r_d, p):
        return self.control(x, r_d / jnp.asarray(self.scale, r_d.dtype), p)

    def is_valid(self, x, p):
        return jnp.max(jnp.abs(x[: self.n_plant])) < p["limit"]


@dataclass(frozen=True)
class Longitudinal(_Linear):
    """State ``(u, w, q, theta, h, Omega, e_prev, e, tau)``: the plant, the previous and the held
    elevator, the clock."""

    dt: float = 1e-3  # the control cycle (bound by with_cycle)
    disturbance: NominalSpec = NominalSpec()

    A = tuple(map(tuple, longitudinal_matrix()))
    B = B_LONG
    n_plant = 6
    n_x = 9
    order = 2
    orders = (2, 1)
    output_names = ("u", "w")
    input_names = ("elevator", "throttle")
    units = {"t": "s", "u": "m/s", "w": "m/s", "elevator": "rad", "throttle": "1"}

    def with_cycle(self, dt):
        return replace(self, dt=float(dt))

    def initial_state(self, p, dtype):
        return jnp.concatenate([jnp.asarray(self.x0, dtype), jnp.zeros(3, dtype)])

    def throttle_disturbance(self, tau, p):
        return p["d_gain"] * self.disturbance.derivatives(tau, 0)[0]

    def dynamics(self, x, u, p):
        A, B = self.exact(x.dtype)
        uc = jnp.stack([u[0], u[1] + self.throttle_disturbance(x[8], p)])
        z = 0.0 * x[0]
        return jnp.concatenate([A @ x[:6] + B @ uc, jnp.stack([z, z, 1.0 + z])])

    def hold(self, x, u, p):
        return x.at[6].set(x[7]).at[7].set(u[0])

    def project(self, x, p):
        return x.at[8].set(jax.lax.stop_gradient(x[8]))  # the clock is time, not a dynamical direction

    def outputs(self, x, p):
        A, B = self.exact(x.dtype)
        du = A[0] @ x[:6] + B[0, 0] * x[7]
        return jnp.stack([jnp.stack([x[0], du]), jnp.stack([x[1], 0.0 * x[1]])])

    def response(self, x, xdot, p):
        """``(u'', w')``: ``u'' = A_1 x' + B_11 (e_n - e_{n-1}) / dt`` (the held state after ``hold``)."""
        A, B = self.exact(x.dtype)
        return jnp.stack([A[0] @ xdot[:6] + B[0, 0] * (x[7] - x[6]) / self.dt, xdot[1]])

    def control(self, x, r, p):
        """Row 2 of the model at ``w'_Req`` -> elevator; differentiated row 1 at ``u''_Req`` ->
        throttle (our reading, module docstring); ``x[7]`` is the previous elevator."""
        A, B = self.model(p, x.dtype)
        s = x[:6]
        e = (r[1] - A[1] @ s) / B[1, 0]
        e_rate = (e - x[7]) / self.dt
        free = A[0] @ (A @ s + B[:, 0] * e) + B[0, 0] * e_rate
        return jnp.stack([e, (r[0] - free) / (A[0, 5] * B[5, 1])])


@dataclass(frozen=True)
class Lateral(_Linear):
    """State ``(v, p, r, phi, psi)``."""

    A = A_LAT
    B = B_LAT
    n_plant = 5
    n_x = 5
    order = 1
    output_names = ("v", "r")
    input_names = ("aileron", "rudder")
    units = {"t": "s", "v": "m/s", "r": "rad/s", "aileron": "rad", "rudder": "rad"}
    rows = (0, 2)

    def initial_state(self, p, dtype):
        return jnp.asarray(self.x0, dtype)

    def dynamics(self, x, u, p):
        A, B = self.exact(x.dtype)
        return A @ x + B @ u

    def outputs(self, x, p):
        return jnp.stack([x[0], x[2]])[:, None]

    def response(self, x, xdot, p):
        return jnp.stack([xdot[0], xdot[2]])

    def control(self, x, r, p):
        """Rows ``v, r`` of the model solved for (aileron, rudder)."""
        A, B = self.model(p, x.dtype)
        rows = jnp.asarray(self.rows)
        return jnp.linalg.solve(B[rows], r - A[rows] @ x)


def build(cfg: Config):
    if cfg.subsystem == "longitudinal":
        return build_plant(
            Longitudinal, cfg, x0=tuple(cfg.x0 or ()), scale=tuple(cfg.scale or ()), disturbance=cfg.disturbance.spec()
        )
    return build_plant(Lateral, cfg, x0=tuple(cfg.x0 or ()), scale=tuple(cfg.scale or ()))
