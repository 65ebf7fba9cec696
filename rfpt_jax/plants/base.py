"""The closed-loop plant interface and a base for mechanical (second-order) plants.

A closed-loop plant is a frozen (hashable) object; parameter *values* arrive as the dict ``p``
(traced, sweepable), structure (dimensions, initial state, which outputs are controlled) is
static. The engine (:mod:`rfpt_jax.engine.closedloop`) uses only:

``param_names``            scalar parameters that can be grid axes
``n_x, n_out, n_u, order`` state, controlled-output and input dimensions; ``order`` = ``rho``, the
                           derivative of the outputs that is the controlled response
``output_names, input_names``
``initial_state(p, dtype) -> x``                        ``(n_x,)``
``dynamics(x, u, p) -> x'``                             the *exact* plant
``outputs(x, p) -> Y``                                  ``(n_out, rho)``: ``[y, y', ..., y^(rho-1)]``
``response(x, xdot, p) -> f``                           ``(n_out,)``: ``y^(rho)`` along ``x' = xdot``
``control(x, r, p) -> u``                               ``(n_u,)``: the controller's approximate inverse
                                                        model (or the MRAC reference model) at response ``r``
``is_valid(x, p) -> bool``                              False = physically meaningless state (counts as divergence)

Optional measurement model (a plant without it is measured exactly):

``sensor_init(x0, p, dtype) -> m``                      sensor memory (any array, part of the loop state)
``measure(m, x, p, dt, r_prev, u_prev)``                ``-> (m, Y_hat, x_hat)``: estimated outputs ``(n_out, rho)`` or ``(n_out, rho + 1)``
                                                        (last column: estimated response, ``observe: sensor``)
                                                        and the state estimate passed to ``control`` (may carry
                                                        extra controller signals); ``r_prev, u_prev``: last
                                                        deformed input and exerted control
``float64_only``                                        optional: a reason string where float32 is meaningless
Optional allocation (deformation in a space other than the outputs' responses):

``n_d``, ``allocate(x, r, p) -> r_d``                    output-space response ``(n_out,)`` -> deformation space ``(n_d,)``
``control_d(x, r_d, p) -> u``                           the control for a deformed ``r_d`` (``control(x, r)`` should
                                                        equal ``control_d(x, allocate(x, r))``)

Optional speed-up (results unchanged):

``shared(x, p) -> terms``                               expensive terms several components of ``x'`` need (e.g.
                                                        ``sin``/``cos`` of an angle); the engine computes them once
                                                        per cycle and calls ``dynamics(x, u, p, shared=terms)`` at the
                                                        cycle start (``ClosedLoop.shared_terms``); ``dynamics`` must
                                                        accept ``shared=None`` (evaluate them itself)

``chaotic_startup``                                     optional: a reason string where short runs are chaotic
                                                        (runs agree only up to exponentially amplified rounding)

Optional per-output response orders and the control cycle:

``orders``                                              ``(n_out,)`` tuple: the response of output ``i`` is
                                                        ``y_i^(rho_i)``, ``rho_i <= order`` (columns ``rho_i..order-1``
                                                        of ``outputs`` are ignored); default all ``order``
``with_cycle(dt) -> plant``                             the plant with the control cycle bound (called once when the
                                                        problem is built), for a controller or response that uses
                                                        backward differences of the exerted input

:class:`MechanicalPlant` derives all of these from ``accelerations(q, q', u, p)`` (exact) and
``inverse_model(q, q', r, p)`` (approximate / reference), with ``x = (q, q')``. A plant module
exposes ``Config`` (a pydantic model, subclass of :class:`PlantConfig`) and
``build(cfg) -> (plant, base_params)``; see ``examples/duffing.py`` for a plant outside the package.
"""

from __future__ import annotations

from typing import ClassVar, Optional

import jax.numpy as jnp
from pydantic import BaseModel, model_validator

from rfpt_jax.constraints import strict


class PlantConfig(BaseModel):
    """Base of every plant's ``plant:`` section: ``name`` (registered) or ``module`` (your own)."""

    model_config = strict()
    name: Optional[str] = None
    module: Optional[str] = None

    def scalars(self) -> dict[str, float]:
        """The sweepable scalar parameters (every float field)."""
        return {k: float(v) for k, v in self.model_dump().items() if isinstance(v, float) and not isinstance(v, bool)}


class MechanicalConfig(PlantConfig):
    """Plant config with an initial state ``q0``, ``qd0`` (lists of ``N_Q`` numbers)."""

    N_Q: ClassVar[int] = 1
    q0: Optional[list[float]] = None
    qd0: Optional[list[float]] = None

    @model_validator(mode="after")
    def _state_dims(self):
        for f in ("q0", "qd0"):
            v = getattr(self, f)
            if v is None:
                setattr(self, f, [0.0] * self.N_Q)
            elif len(v) != self.N_Q:
                raise ValueError(f"{f} has {len(v)} components but the plant has {self.N_Q} coordinates")
        return self


class MechanicalPlant:
    """Mixin for frozen dataclasses with fields ``q0``, ``qd0`` (tuples) and class attributes
    ``n_q``, ``controlled`` (indices of the controlled coordinates), ``param_names``,
    ``coordinate_names``, ``input_names``; subclasses implement ``accelerations`` and
    ``inverse_model`` (and optionally ``valid(q, qd, p)``)."""

    order: ClassVar[int] = 2
    n_q: ClassVar[int]
    controlled: ClassVar[tuple[int, ...]]
    coordinate_names: ClassVar[tuple[str, ...]]
    input_names: ClassVar[tuple[str, ...]]

    @property
    def n_x(self) -> int:
        return 2 * self.n_q

    @property
    def n_out(self) -> int:
        return len(self.controlled)

    @property
    def n_u(self) -> int:
        return len(self.input_names)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(self.coordinate_names[i] for i in self.controlled)

    def split(self, x):
        return x[: self.n_q], x[self.n_q :]

    def initial_state(self, p, dtype):
        return jnp.asarray(tuple(self.q0) + tuple(self.qd0), dtype)

    def dynamics(self, x, u, p, shared=None):
        """``x' = (q', q'')``; ``shared``: the plant's ``shared(x, p)`` if it defines one (passed on
        to ``accelerations``), computed beforehand by the engine."""
        q, qd = self.split(x)
        acc = self.accelerations(q, qd, u, p) if shared is None else self.accelerations(q, qd, u, p, shared=shared)
        return jnp.concatenate([qd, acc])

    def outputs(self, x, p):
        q, qd = self.split(x)
        return jnp.stack(
            [jnp.stack([q[i] for i in self.controlled]), jnp.stack([qd[i] for i in self.controlled])], axis=-1
        )

    def response(self, x, xdot, p):
        return jnp.stack([xdot[self.n_q + i] for i in self.controlled])

    def control(self, x, r, p):
        q, qd = self.split(x)
        return self.inverse_model(q, qd, r, p)

    def is_valid(self, x, p):
        q, qd = self.split(x)
        return self.valid(q, qd, p)

    def valid(self, q, qd, p):
        return jnp.asarray(True)

    def energy(self, x, p):
        """Kinetic energy ``q'^T M(q) q' / 2`` where a plant defines ``mass_matrix(q, p)``."""
        q, qd = self.split(x)
        return 0.5 * qd @ self.mass_matrix(q, p) @ qd


def build_mechanical(cls, cfg: MechanicalConfig):
    """``build`` of a :class:`MechanicalPlant`: static initial state, scalar params as base values."""
    plant = cls(q0=tuple(cfg.q0), qd0=tuple(cfg.qd0))
    base = cfg.scalars()
    missing = [n for n in cls.param_names if n not in base]
    if missing:
        raise ValueError(f"{cls.__name__}: param_names {missing} are not float fields of its Config")
    return plant, {k: base[k] for k in cls.param_names}
