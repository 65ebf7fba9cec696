"""Open-loop RFPT iteration ``r_{n+1} = G(r_n, f(r_n), r_des(f(r_n)))`` (thesis 4.1, 4.2).

This is the per-grid-point computation of the response-map sweeps: the RFPT map closed over a
plant's response function and the P-type desired response (thesis 4.1)
``r_des = r_nom + Lam (r_nom - f_n)``, rolled by :mod:`rfpt_jax.engine.orbit` and classified by
:func:`rfpt_jax.analysis.classify.classify`. :class:`OrbitProblem` is what every open-loop problem
shares (the RFPT iteration here, a user's raw map in :mod:`rfpt_jax.engine.rawmap`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Optional

from rfpt_jax.analysis.classify import classify
from rfpt_jax.analysis.diagnostics import ZeroOneTest
from rfpt_jax.controllers.maps import RFPTParams, get_map
from rfpt_jax.controllers.sigmoids import get_sigmoid
from rfpt_jax.engine.orbit import OrbitConfig, advance, begin, finish
from rfpt_jax.engine.stages import Phase, Stages
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

CONTROLLER_PARAMS = ("K_c", "B_c", "A_c", "K_s", "eps", "Lam")


def p_type_desired(f, r_nom, Lam):
    """P-type desired response of thesis 4.1: ``r_des = r_nom + Lam (r_nom - f)``."""
    return r_nom + Lam * (r_nom - f)


def noise_key(seed: int, index) -> jax.Array:
    """Random key of grid point ``index`` (flat C-order index) for run seed ``seed``."""
    return jax.random.fold_in(jax.random.key(seed), jnp.asarray(index).astype(jnp.uint32))


@dataclass(frozen=True, kw_only=True)
class OrbitProblem:
    """An open-loop orbit problem: a map iterated from a start, rolled by
    :mod:`rfpt_jax.engine.orbit` in stages and classified by :func:`rfpt_jax.analysis.classify.classify`.

    The options are the ``run`` and ``classify`` sections; a concrete problem
    (:class:`MapIteration`, :class:`rfpt_jax.engine.rawmap.RawMapIteration`) says what the map is
    (:meth:`map_fn`), where it starts (:meth:`start`) and whether a fixed point is the sought one
    (:meth:`at_solution`). Every open-loop problem has the same map interface, used by the
    continuation of fixed points and cycles and by the sweep layer:

    * ``problem.iterate(x, params) -> x_next``: one noise-free step (``x`` a 1-D array,
      ``params`` the dict of every parameter's value as the sweep passes it);
    * ``problem.start(params) -> x0``: the initial state (1-D);
    * ``problem.parameter_names``: every sweepable parameter's name.

    Both are pure JAX functions (``jit``, ``vmap``, ``jacfwd`` apply).
    """

    steps: int = 4000
    tail: int = 1000
    store_tail: bool = False
    bound: float = 1e12
    max_period: int = 64
    tol: float = 1e-9
    lyap_tol: float = 0.01
    early_exit: int = 64
    zero_one: bool = True  # the 0-1 test over the tail (rfpt_jax.analysis.diagnostics); off: NaN
    convergence_rate: bool = True  # the step-size accumulator of the convergence rate; off: NaN
    noisy: bool = False
    seed: int = 0
    micro_batch: Optional[int] = 4096  # CPU: points per pass through the step loop (rfpt_jax.sweep.driver.micro_batch)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Every sweepable parameter's name."""
        raise NotImplementedError

    def param_dtype(self, params):
        """The floating dtype of the point (that of its parameter values)."""
        raise NotImplementedError

    def map_fn(self, params, key=None):
        """The one-step map ``x, n -> x_next`` for fixed parameter values (``key``: noise key)."""
        raise NotImplementedError

    def initial(self, p):
        """The initial state (1-D) for parameter values ``p`` already in the point's dtype."""
        raise NotImplementedError

    def at_solution(self, x, p):
        """Whether the state ``x`` a point converged to is the sought fixed point (a scalar bool)."""
        raise NotImplementedError

    def iterate(self, x, params):
        """One noise-free step ``x -> x_next`` of the map at ``params`` (``x`` 1-D)."""
        return self.map_fn(params)(x)

    def start(self, params):
        """The initial state (1-D) at ``params``, in the parameters' dtype."""
        return self.initial(self._cast(params))

    def _cast(self, params):
        dtype = self.param_dtype(params)
        return {k: jnp.asarray(v, dtype) for k, v in params.items() if k != "_index"}

    def orbit_config(self, dim: int) -> OrbitConfig:
        return OrbitConfig(
            steps=self.steps,
            tail=self.tail,
            max_period=self.max_period,
            tol=self.tol,
            bound=self.bound,
            store_tail=self.store_tail,
            early_exit=self.early_exit,
            spectrum=dim > 1,
            zero_one=ZeroOneTest() if self.zero_one else None,
            rate=self.convergence_rate,
        )

    def _setup(self, params):
        """Parameters in the point's dtype and the map (:meth:`map_fn`) of the point."""
        p = self._cast(params)
        return p, self.map_fn(p, noise_key(self.seed, params.get("_index", 0)) if self.noisy else None)

    @property
    def stages(self) -> Stages:
        """The point in stages (:mod:`rfpt_jax.engine.stages`): the transient in blocks; the
        state is the orbit's carry (the start is recomputed from the parameters)."""
        layout = self.orbit_config(1).transient  # the transient's layout does not depend on the dimension
        return Stages(
            lambda params: self._begin(params, None),
            (Phase(self._advance, layout.blocks, layout.block),),
            lambda c, params: self._results(c, params, None)[0],
        )

    def _begin(self, params, x0):
        p, step = self._setup(params)
        x0 = self.initial(p) if x0 is None else x0
        return begin(step, x0, self.orbit_config(x0.shape[0]))

    def _advance(self, c, params, start, count):
        return advance(self._setup(params)[1], c, jnp.asarray(start, jnp.int32), count, self.orbit_config(c.x.shape[0]))

    def point(self, params) -> dict[str, jax.Array]:
        """Simulate one grid point from the problem's initial state and return its diagnostics."""
        return self.stages.point(params)

    def point_from(self, params, x0=None) -> tuple[dict[str, jax.Array], jax.Array]:
        """Diagnostics of one grid point started from ``x0`` (default: :meth:`start`, e.g. the
        plant's ``r0``), and the final state (used by :mod:`rfpt_jax.sweep.continuation` to continue
        an attractor). Fields: see :mod:`rfpt_jax.analysis.classify` and :mod:`rfpt_jax.analysis.diagnostics`;
        ``convergence_rate`` is NaN unless the orbit converged (``period == 1``)."""
        c = self._begin(params, x0)
        c, _ = self._advance(c, params, 0, self.orbit_config(c.x.shape[0]).transient.blocks)
        return self._results(c, params, x0)

    def _results(self, c, params, x0) -> tuple[dict[str, jax.Array], jax.Array]:
        p, step = self._setup(params)
        x0 = self.initial(p) if x0 is None else x0
        dim = x0.shape[0]
        orbit = finish(step, c, x0, self.orbit_config(dim))
        c = orbit.final
        regime = classify(
            c.frozen, orbit.period, self.at_solution(c.x, p), orbit.alternating, orbit.lyapunov, self.lyap_tol
        )
        out = {
            "regime": regime,
            "lyapunov": orbit.lyapunov,
            "lyapunov_spectrum": orbit.spectrum if dim > 1 else orbit.lyapunov[None],
            "zero_one": orbit.zero_one,
            "convergence_rate": jnp.where(orbit.period == 1, orbit.rate, jnp.nan),
            "period": orbit.period,
            "r_final": c.x if dim > 1 else c.x[0],
            "converge_error": orbit.step_error,
            "diverged_at": c.diverged_at,
        }
        if self.store_tail:
            out["tail"] = orbit.recorded.astype(jnp.float32)  # type: ignore[union-attr]
        return out, c.x


@dataclass(frozen=True)
class MapIteration(OrbitProblem):
    """Static description of a sweep of the open-loop RFPT iteration; values come as ``params``.

    ``params`` (a dict of scalars) holds the controller parameters ``K_c, B_c, A_c, K_s, eps,
    Lam``, the plant's ``param_names`` and optionally ``_index``, the point's flat grid index
    (see :meth:`rfpt_jax.sweep.driver.Grid.params`; default 0). Thresholds are those of
    :mod:`rfpt_jax.analysis.classify`; a converged point is at the solution where
    ``|h| <= sol_tol (1 + |r_des|)``.

    ``noisy``: the controller observes the plant's response through the plant's observation
    noise (affine: ``f + noise * N(0, 1)``); the noise of step ``n`` at grid point ``index`` is
    drawn with the key ``fold_in(fold_in(key(seed), index), n)`` (:func:`noise_key`), so it
    depends on ``run.seed`` and the point alone, never on chunking or resuming. The final
    diagnostics (``at_solution``) use the noise-free response.
    """

    plant: Any = None  # the first positional argument: MapIteration(plant, variant, sigmoid)
    variant: str = "siso"
    sigmoid: str = "rational"
    sol_tol: float = 1e-6

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return CONTROLLER_PARAMS + tuple(self.plant.param_names)

    def param_dtype(self, params):
        return jnp.asarray(params["A_c"]).dtype

    def response_error(self, r, params):
        """``h = f(r) - r_des`` and ``r_des`` at input ``r``."""
        f = self.plant.response(r, params)
        r_des = p_type_desired(f, self.plant.nominal(params, r), params["Lam"])
        return f - r_des, r_des

    def at_solution(self, x, p):
        h, r_des = self.response_error(x, p)
        return jnp.max(jnp.abs(h)) <= self.sol_tol * (1.0 + jnp.max(jnp.abs(r_des)))

    def map_fn(self, params, key=None):
        """The one-step map ``r, n -> G(r, f(r), r_des)`` for fixed parameter values.

        ``key``: the point's noise key (:func:`noise_key`); ``None`` observes ``f`` exactly.
        """
        G = get_map(self.variant)
        sig = get_sigmoid(self.sigmoid)
        p = RFPTParams(*(params[k] for k in ("K_c", "B_c", "A_c", "K_s", "eps")))

        def step(r, n=0):
            if key is None:
                f = self.plant.response(r, params)
            else:
                f = self.plant.response(r, params, key=jax.random.fold_in(key, n))
            r_des = p_type_desired(f, self.plant.nominal(params, r), params["Lam"])
            return G(r, f, r_des, p, sig)

        return step

    def initial(self, p):
        return self.plant.initial(p, jnp.zeros((), self.param_dtype(p)))
