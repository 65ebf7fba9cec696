"""The closed-loop plant interface: what every plant has, its optional hooks, and the adapter.

A closed-loop plant is a frozen (hashable) object; parameter *values* arrive as the dict ``p``
(traced, sweepable), structure (dimensions, initial state, which outputs are controlled) is
static. A plant module exposes ``Config`` (a pydantic model, subclass of :class:`PlantConfig`)
and ``build(cfg) -> (plant, base_params)``; see ``examples/duffing.py`` for a plant outside the
package. Its parameters are the float fields of its ``Config``, declared once:
:func:`plant_parameters` gives their base values, and ``build`` passes their names to the plant
(``param_names``, a field of :class:`Plant`).

**Required** (:class:`ClosedLoopPlant`)::

    param_names                    scalar parameters (grid axes): the float fields of Config
    n_x, n_out, n_u, order         state, controlled-output and input dimensions; order = rho,
                                   the derivative of the outputs that is the controlled response
    output_names, input_names
    initial_state(p, dtype) -> x   (n_x,)
    dynamics(x, u, p) -> x'        the *exact* plant
    outputs(x, p) -> Y             (n_out, rho): [y, y', ..., y^(rho-1)]
    response(x, xdot, p) -> f      (n_out,): y^(rho) along x' = xdot
    control(x, r, p) -> u          (n_u,): the controller's approximate inverse model (or the
                                   MRAC reference model) at response r
    is_valid(x, p) -> bool         False = physically meaningless state (counts as divergence)

**Optional hooks**, each resolved once per problem by :func:`adapt` into a :class:`LoopPlant`
(the engine asks the adapter, never the plant, whether a hook exists):

``orders``
    ``(n_out,)`` tuple: output ``i`` has the response ``y_i^(rho_i)``, ``rho_i <= order`` (columns
    ``rho_i .. order - 1`` of ``outputs`` are ignored). Default: all ``order``.
``with_cycle(dt) -> plant``
    the plant with the control cycle bound (a controller or response that uses backward
    differences of the exerted input); applied once by :func:`adapt`.
Measurement (a :class:`Measurement`, default :class:`Exact`):
    ``measured(x, p) -> Y_hat`` (:class:`Observer`): the outputs the controller sees, e.g. an
    observer's estimate carried in the plant state; ``sensor_init(x0, p, dtype) -> m`` with
    ``measure(m, x, p, dt, r_prev, u_prev) -> (m, Y_hat, x_hat)`` (:class:`Sensor`): a
    measurement model with memory ``m`` (e.g. the polynomial differentiator of
    :mod:`rfpt_jax.controllers.differentiator`); ``Y_hat`` is ``(n_out, rho)`` or ``(n_out, rho +
    1)`` with an estimated response in the last column (``simulation.observe: sensor``),
    ``x_hat`` the state estimate passed to ``control`` (it may carry extra controller signals),
    ``r_prev``, ``u_prev`` the last deformed input and exerted control. **A plant defines at most
    one of the two** (:func:`adapt` refuses both). The kinematic block's errors use ``Y_hat``;
    the tracking diagnostics always use the true ``outputs``.
    ``observe_noise(f, x, key, p) -> f`` (:class:`Noisy`, around either): the observed response,
    keyed by ``fold_in(fold_in(key(run.seed), point index), cycle)``, so independent of chunking.
Allocation (an :class:`Allocation`, chosen with ``simulation.space``):
    ``n_d``, ``allocate(x, r, p) -> r_d`` and ``control_d(x, r_d, p) -> u`` (:class:`Allocated`):
    the deformation runs in a space of ``n_d`` components (e.g. the least-squares wheel
    accelerations of an underactuated cart); ``control(x, r)`` must equal ``control_d(x,
    allocate(x, r))``. Default :class:`OutputSpace` (``r`` itself); ``space: force``
    (:class:`ForceSpace`) deforms the control and takes precedence over ``allocate``.
``hold(x, u, p) -> x``
    stores the held input in the plant state at the start of a cycle (a plant whose output
    derivatives depend on the input, e.g. dilution by inflows). Default: the state unchanged.
``project(x, p) -> x``
    applied after every integrator substep (e.g. non-negative concentrations). Default: none.
``shared(x, p) -> terms``
    a speed-up, results unchanged: expensive terms several components of ``x'`` need (e.g.
    ``sin``/``cos`` of an angle), computed once per cycle; ``dynamics(x, u, p, shared=terms)``
    then receives them at the cycle start and must accept ``shared=None``. **Ignored when the
    plant has a** ``hold`` (the held state may change what they depend on).

Input limits (e.g. non-negative inflows) belong to the plant's ``control``.

:class:`MechanicalPlant` derives the required members from ``accelerations(q, q', u, p)``
(exact) and ``inverse_model(q, q', r, p)`` (approximate / reference), with ``x = (q, q')``.
Class-level metadata of a plant (names, dimensions, units) are class attributes of its class;
``units`` maps ``t`` and the coordinate, output and input names to CF unit strings (``"1"``:
dimensionless), written into result files and onto figure axes (default ``{"t": "s"}``).
:func:`adapt` reads them once: the :class:`LoopPlant` carries the ``units`` table and the names
of the state components (``coordinate_names`` and their rates, else ``x0, x1, ...``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Mapping, Optional, Protocol

from pydantic import BaseModel, model_validator

from rfpt_jax.constraints import strict
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")

# --------------------------------------------------------------------------------------------
# configs and parameters


class PlantConfig(BaseModel):
    """Base of every plant's ``plant:`` section: ``name`` (registered) or ``module`` (your own)."""

    model_config = strict()
    name: Optional[str] = None
    module: Optional[str] = None

    def scalars(self) -> dict[str, float]:
        """The sweepable scalar parameters (every float field, in field order)."""
        return {k: float(v) for k, v in self.model_dump().items() if isinstance(v, float) and not isinstance(v, bool)}


def plant_parameters(cfg: PlantConfig) -> dict[str, float]:
    """Base values of a plant's parameters: every float field of its ``Config``."""
    return cfg.scalars()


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


# --------------------------------------------------------------------------------------------
# the interface


class ClosedLoopPlant(Protocol):
    """What every closed-loop plant has (see the module docstring for the optional hooks)."""

    param_names: tuple[str, ...]
    n_x: int
    n_out: int
    n_u: int
    order: int
    output_names: tuple[str, ...]
    input_names: tuple[str, ...]

    def initial_state(self, p, dtype): ...
    def dynamics(self, x, u, p): ...
    def outputs(self, x, p): ...
    def response(self, x, xdot, p): ...
    def control(self, x, r, p): ...
    def is_valid(self, x, p): ...


@dataclass(frozen=True)
class Plant:
    """Base of the shipped plants (frozen dataclasses): ``param_names`` is filled by ``build``
    from the plant's ``Config`` (:func:`plant_parameters`)."""

    param_names: tuple[str, ...] = field(default=(), kw_only=True)


def _keep(x, *_):
    return x


# --------------------------------------------------------------------------------------------
# measurement


@dataclass(frozen=True)
class Exact:
    """The controller sees the exact outputs and state."""

    plant: Any
    keyed: ClassVar[bool] = False  # whether ``observe`` uses the noise key

    def init(self, x0, p, dtype):
        return jnp.zeros(0, dtype)

    def seen(self, x, p):
        """The outputs the controller sees at state ``x`` (no memory)."""
        return self.plant.outputs(x, p)

    def read(self, m, x, p, dt, r_prev, u_prev):
        """``(memory, Y_hat, x_hat)`` at the start of a cycle."""
        return m, self.seen(x, p), x

    def observe(self, f, x, key, p):
        """The observed response of the cycle."""
        return f


@dataclass(frozen=True)
class Observer(Exact):
    """The plant's ``measured(x, p)``: an estimate carried in the plant state."""

    def seen(self, x, p):
        return self.plant.measured(x, p)


@dataclass(frozen=True)
class Sensor(Exact):
    """The plant's measurement model with memory (``sensor_init``, ``measure``)."""

    def init(self, x0, p, dtype):
        return self.plant.sensor_init(x0, p, dtype)

    def read(self, m, x, p, dt, r_prev, u_prev):
        return self.plant.measure(m, x, p, dt, r_prev, u_prev)


@dataclass(frozen=True)
class Noisy:
    """Another measurement with a noisy observed response (the plant's ``observe_noise``)."""

    inner: Exact
    keyed: ClassVar[bool] = True

    def init(self, x0, p, dtype):
        return self.inner.init(x0, p, dtype)

    def seen(self, x, p):
        return self.inner.seen(x, p)

    def read(self, m, x, p, dt, r_prev, u_prev):
        return self.inner.read(m, x, p, dt, r_prev, u_prev)

    def observe(self, f, x, key, p):
        return self.inner.plant.observe_noise(f, x, key, p)


Measurement = Exact | Noisy

# --------------------------------------------------------------------------------------------
# allocation: the space the RFPT map deforms


@dataclass(frozen=True)
class OutputSpace:
    """The deformation acts on the outputs' responses ``r`` (``n_out`` components)."""

    plant: Any

    @property
    def n_d(self) -> int:
        return self.plant.n_out

    def to_d(self, x, r, p):
        """A response of the output space -> the deformation space."""
        return r

    def exert(self, x, r_d, p):
        """The control exerted for a deformed ``r_d``."""
        return self.plant.control(x, r_d, p)


@dataclass(frozen=True)
class Allocated(OutputSpace):
    """The plant's allocation (``n_d``, ``allocate``, ``control_d``)."""

    @property
    def n_d(self) -> int:
        return self.plant.n_d

    def to_d(self, x, r, p):
        return self.plant.allocate(x, r, p)

    def exert(self, x, r_d, p):
        return self.plant.control_d(x, r_d, p)


@dataclass(frozen=True)
class ForceSpace(OutputSpace):
    """``simulation.space: force``: the control itself is deformed (``r -> control(x, r)``)."""

    @property
    def n_d(self) -> int:
        return self.plant.n_u

    def to_d(self, x, r, p):
        return self.plant.control(x, r, p)

    def exert(self, x, r_d, p):
        return r_d


Allocation = OutputSpace

# --------------------------------------------------------------------------------------------
# the adapter


@dataclass(frozen=True)
class LoopPlant:
    """A plant with every optional hook resolved (built once per problem by :func:`adapt`)."""

    plant: Any
    orders: tuple[int, ...]
    measurement: Measurement
    allocation: Allocation
    hold: Callable = field(default=_keep, repr=False)  # (x, u, p) -> x
    project: Callable = field(default=_keep, repr=False)  # (x, p) -> x
    shared: Optional[Callable] = field(default=None, repr=False)  # (x, p) -> terms, or None
    units: Mapping[str, str] = field(default_factory=dict)  # the plant class's ``units`` (CF strings)
    state_names: tuple[str, ...] = ()  # names of the state's n_x components

    def shared_terms(self, x, p):
        """The plant's ``shared`` terms of ``x``, or None without them."""
        return None if self.shared is None else self.shared(x, p)

    def dynamics(self, x, u, p, shared=None):
        """The exact ``x'``, with the :meth:`shared_terms` of ``x`` if given."""
        if shared is None:
            return self.plant.dynamics(x, u, p)
        return self.plant.dynamics(x, u, p, shared=shared)


def adapt(plant, dt: float, space: str = "response") -> LoopPlant:
    """Resolve the optional hooks of ``plant`` (module docstring) for a loop with cycle ``dt``
    and deformation ``space`` (``response`` or ``force``); raises ``ValueError``."""
    has = lambda name: hasattr(plant, name)  # noqa: E731  (the one place that asks)
    if has("with_cycle"):
        plant = plant.with_cycle(dt)
    if has("measure") and has("measured"):
        raise ValueError(f"plant {type(plant).__name__}: defines both measure and measured; keep one")
    exact = Sensor(plant) if has("measure") else Observer(plant) if has("measured") else Exact(plant)
    measurement: Measurement = Noisy(exact) if has("observe_noise") else exact
    allocation: Allocation
    if space == "force":
        allocation = ForceSpace(plant)
    else:
        allocation = Allocated(plant) if has("allocate") else OutputSpace(plant)
    return LoopPlant(
        plant=plant,
        orders=plant_orders(plant),
        measurement=measurement,
        allocation=allocation,
        hold=plant.hold if has("hold") else _keep,
        project=plant.project if has("project") else _keep,
        shared=plant.shared if has("shared") and not has("hold") else None,
        units=dict(plant.units) if has("units") else {},
        state_names=state_names(plant, tuple(plant.coordinate_names) if has("coordinate_names") else ()),
    )


def state_names(plant, coordinates: tuple[str, ...]) -> tuple[str, ...]:
    """Names of the state's components: ``coordinates`` and their rates for a mechanical plant
    (``2 len(coordinates) == n_x``), ``x0, x1, ...`` otherwise."""
    if coordinates and 2 * len(coordinates) == plant.n_x:
        return (*coordinates, *(f"{c}_dot" for c in coordinates))
    return tuple(f"x{i}" for i in range(plant.n_x))


def plant_orders(plant) -> tuple[int, ...]:
    """Response order ``rho_i`` of each controlled output (plant ``orders``, default all ``order``)."""
    return tuple(getattr(plant, "orders", None) or (plant.order,) * plant.n_out)


def has_sensor(plant) -> bool:
    """Whether ``plant`` has a measurement model with memory (``observe: sensor`` needs one)."""
    return hasattr(plant, "measure")


# --------------------------------------------------------------------------------------------
# mechanical plants


@dataclass(frozen=True)
class MechanicalPlant(Plant):
    """Base of mechanical plants: frozen dataclasses with fields ``q0``, ``qd0`` (tuples) and
    class attributes ``n_q``, ``controlled`` (indices of the controlled coordinates),
    ``coordinate_names``, ``input_names``; subclasses implement ``accelerations`` and
    ``inverse_model`` (and optionally ``valid(q, qd, p)``)."""

    order: ClassVar[int] = 2
    units: ClassVar[dict[str, str]] = {"t": "s"}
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


def build_plant(cls, cfg: PlantConfig, **fields):
    """``build`` of a :class:`Plant`: ``cls(**fields)`` with the parameters of ``cfg``; returns
    ``(plant, base_params)``."""
    base = plant_parameters(cfg)
    return cls(**fields, param_names=tuple(base)), base


def build_mechanical(cls, cfg: MechanicalConfig, **fields):
    """``build`` of a :class:`MechanicalPlant`: static initial state, the float fields of ``cfg``
    as parameters."""
    return build_plant(cls, cfg, q0=tuple(cfg.q0 or ()), qd0=tuple(cfg.qd0 or ()), **fields)


__all__ = [
    "Allocated",
    "ClosedLoopPlant",
    "Exact",
    "ForceSpace",
    "LoopPlant",
    "MechanicalConfig",
    "MechanicalPlant",
    "Noisy",
    "Observer",
    "OutputSpace",
    "Plant",
    "PlantConfig",
    "Sensor",
    "adapt",
    "build_mechanical",
    "build_plant",
    "plant_orders",
    "plant_parameters",
]
