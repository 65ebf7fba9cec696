"""The closed-loop problem: one control cycle, the rollouts and the per-point results."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache, partial
from typing import TYPE_CHECKING, Any, Callable, NamedTuple, Optional

import numpy as np

from rfpt_jax.controllers import tuning
from rfpt_jax.controllers.kinematics import Nominal
from rfpt_jax.controllers.maps import get_map
from rfpt_jax.controllers.sigmoids import get_sigmoid
from rfpt_jax.engine.closedloop.accumulators import Acc, accumulate, init_acc, point_results
from rfpt_jax.engine.closedloop.adaptation import Deformation
from rfpt_jax.engine.closedloop.integrators import INTEGRATORS
from rfpt_jax.engine.closedloop.kinematic import KinematicBlock, per_output
from rfpt_jax.engine.dependence import depends_on
from rfpt_jax.engine.stages import Duplicates, Phase, Stages, repeat
from rfpt_jax.engine.tangent import freeze, renormalise, tree_norm
from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import LoopPlant, adapt

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

#: closed-loop parameters besides controller, plant and tuning parameters
LOOP_PARAMS = ("adapt_on",)


class LoopState(NamedTuple):
    """Everything that carries over from one cycle to the next (all floats: the tangent space)."""

    x: jax.Array  # plant state (n_x,)
    e_int: jax.Array  # error integral (n_out,)
    r_prev: jax.Array  # last applied input of the deformation space (n_d,)
    f_prev: jax.Array  # last observed response of the deformation space (n_d,)
    u_prev: jax.Array  # last exerted control (n_u,) (chatter observer)
    du_prev: jax.Array  # its last difference (n_u,)
    tune: tuning.TuneState
    sensor: jax.Array  # measurement memory (empty without a measurement model with memory)
    e_hist: Any = ()  # past measured errors (n_out, terms - 1) of the fractional D term, else ()


class StateTangent(NamedTuple):
    """Tangent of the whole closed-loop state and the summed log of its growth."""

    v: LoopState
    log_growth: jax.Array


class SlopeTangent(NamedTuple):
    """Power iteration on the frozen-state deformation map: the tangent, the summed log of its
    growth and the running mean of the sign of ``w_new . w`` (the multiplier's sign)."""

    w: jax.Array
    log_growth: jax.Array
    sign: jax.Array


class Carry(NamedTuple):
    """The carry of a rollout; ``shared``: the plant's shared terms of ``state.x`` (or None),
    with their tangent along ``tangent.v.x`` in the Lyapunov phase."""

    state: LoopState
    acc: Acc
    tangent: StateTangent
    slope: SlopeTangent
    shared: Any


class Parts(NamedTuple):
    """What a :class:`ClosedLoop`'s strings and plant resolve to (once per problem)."""

    model: LoopPlant
    kinematic: KinematicBlock
    deformation: Deformation
    integrate: Callable
    observe_mean: bool  # observe: mean (the change of y^(rho - 1) over the cycle)
    observe_sensor: bool  # observe: sensor (the map sees the sensor's estimated response)
    tune_on_control: bool  # the tuning rule observes the exerted control (else the deformed input)
    tune: Callable  # the tuning rule's update (state, z, p, dt, on) -> (state, F)


@lru_cache(maxsize=None)
def resolve(cl: ClosedLoop) -> Parts:
    """Resolve the structure of ``cl`` into functions and objects (cached per problem)."""
    model = adapt(cl.plant, cl.dt, cl.space)
    pl = model.plant
    ns = (cl.order,) * pl.n_out if isinstance(cl.order, int) else tuple(cl.order)
    return Parts(
        model=model,
        kinematic=KinematicBlock(
            cl.nominal, pl.order, model.orders, ns, cl.gains, cl.feedforward, cl.frac_alpha, cl.frac_terms, cl.dt
        ),
        deformation=Deformation(get_map(cl.variant), get_sigmoid(cl.sigmoid), tuple(cl.vote_grid)),
        integrate=INTEGRATORS[cl.integrator],
        observe_mean=cl.observe == "mean",
        observe_sensor=cl.observe == "sensor",
        tune_on_control=tuning.OBSERVED[cl.tuning] == "control",
        tune=partial(tuning.update, cl.tuning),
    )


@dataclass(frozen=True)
class ClosedLoop:
    """Static structure of a closed-loop sweep; parameter values come as ``params``.

    ``params`` holds the controller parameters ``K_c, B_c, A_c, K_s, eps, Lam``, the plant's
    ``param_names``, the tuning parameters (:data:`rfpt_jax.controllers.tuning.TUNING_PARAMS`) and
    ``adapt_on`` [s]. The strings (``variant``, ``sigmoid``, ``tuning``, ``integrator``,
    ``space``, ``observe``) and the plant's optional hooks are resolved once (:func:`resolve`).
    """

    plant: Any
    nominal: Nominal
    variant: str = "mimo"
    sigmoid: str = "rational"
    order: Any = 3  # n of the kinematic prescription (Lam + d/dt)^n e^(rho-n) = 0 (or a tuple, one n per output)
    gains: Any = None  # or explicit gains (tuple, rho + 1) of [Int e, e, ..., e^(rho-1)] (replaces Lam)
    tuning: str = "fixed"
    dt: float = 1e-3
    cycles: int = 1000
    transient: int = 0  # cycles before the evaluation window
    substeps: int = 1
    integrator: str = "euler"
    space: str = "response"
    observe: str = "start"
    bound: float = 1e8
    lyap_tol: float = 0.01
    chatter_lo: float = 0.01
    chatter_hi: float = 0.25
    spurious_ratio: float = 2.0
    micro_batch: Optional[int] = 1024  # CPU: points per pass through the cycle loop (rfpt_jax.sweep.driver.micro_batch)
    feedforward: bool = True  # kinematics.feedforward: include y^(rho)_N in r_Des
    frac_alpha: float = 0.8  # order of the fractional D term (kinematics.form: fractional)
    frac_terms: int = 0  # its number of terms; 0: the integer-order prescription
    vote_grid: tuple = ()  # relative A_c grid of the voting rule (tuning.A_grid / its geometric centre)
    seed: int = 0  # run.seed: observation-noise stream of plants with observe_noise

    @property
    def steps(self) -> int:
        """Cycles per point (the runner's summary reports it as steps)."""
        return self.cycles

    field_dims = {k: ("output",) for k in ("tracking_rms", "tracking_max", "tracking_rms_baseline")}

    @property
    def parts(self) -> Parts:
        return resolve(self)

    def _rhos(self) -> tuple[int, ...]:
        return self.parts.kinematic.rhos

    def _ns(self) -> tuple[int, ...]:
        """Prescription order ``n_i`` of each output."""
        return self.parts.kinematic.ns

    def _uses_integral(self) -> tuple[bool, ...]:
        return self.parts.kinematic.uses_integral()

    # -----------------------------------------------------------------------------------------
    # one cycle

    def initial(self, p, dtype) -> LoopState:
        parts = self.parts
        pl, nd = parts.model.plant, parts.model.allocation.n_d
        z = lambda n: jnp.zeros(n, dtype)  # noqa: E731
        obs_dim = pl.n_u if parts.tune_on_control else nd
        x0 = pl.initial_state(p, dtype)
        return LoopState(
            x0,
            z(pl.n_out),
            z(nd),
            z(nd),
            z(pl.n_u),
            z(pl.n_u),
            tuning.init(p, obs_dim, dtype, len(self.vote_grid), nd),
            parts.model.measurement.init(x0, p, dtype),
            parts.kinematic.initial_history(pl.n_out, dtype),
        )

    def measure(self, s: LoopState, p):
        """``(memory, Y_hat, x_hat)``: what the controller sees at the start of a cycle (the
        plant's measurement, :mod:`rfpt_jax.plants.base`)."""
        return self.parts.model.measurement.read(s.sensor, s.x, p, self.dt, s.r_prev, s.u_prev)

    def desired(self, x, e_int, t, p, Y=None, e_hist=()):
        """Measured outputs ``(n_out, rho)``, nominal derivatives ``(n_out, rho + 1)`` and the
        desired response ``r_Des`` at ``(x, t)``, from the measured outputs ``Y`` if given, else
        those the plant's measurement sees at ``x``."""
        if Y is None:
            Y = self.parts.model.measurement.seen(x, p)
        return self.parts.kinematic.desired(Y, e_int, t, p, e_hist)

    def cycle(self, s: LoopState, n, p, adaptive, shared=None):
        """One control cycle ``n``; returns the next state and this cycle's observables (a dict).
        ``adaptive``: a bool (static), or a traced boolean scalar selecting the run.
        ``shared``: the plant's :meth:`shared_terms` of ``s.x`` computed beforehand (or None)."""
        parts = self.parts
        model, kin, alloc = parts.model, parts.kinematic, parts.model.allocation
        pl = model.plant
        t = n.astype(s.x.dtype) * self.dt
        sensor, Y_meas, xc = self.measure(s, p)
        Y_true = pl.outputs(s.x, p)
        Y, YN, r_des = kin.desired(Y_meas, s.e_int, t, p, s.e_hist)
        target = alloc.to_d(xc, r_des, p)
        on = jnp.asarray(adaptive) & (t >= p["adapt_on"])
        f_prev = s.f_prev
        if parts.observe_sensor:  # the sensor's estimate of the last realized response
            f_prev = alloc.to_d(xc, per_output(Y_meas, kin.rhos), p)
        tune0 = s.tune
        static = isinstance(adaptive, bool)  # else a traced flag: both runs in one program (traces)
        if adaptive is not False:
            r_ad, tune0 = parts.deformation.step(s.tune, s.r_prev, f_prev, target, p)
            r = jnp.where(on, r_ad, target)
        else:
            r = target
        u = alloc.exert(xc, r, p)
        x_new, f = self.advance(s.x, u, p, shared)
        if model.measurement.keyed:  # noisy observation of the response, keyed (seed, point, cycle)
            idx = jnp.asarray(p.get("_index", 0)).astype(jnp.uint32)
            key = jax.random.fold_in(jax.random.fold_in(jax.random.key(self.seed), idx), n)
            f = model.measurement.observe(f, s.x, key, p)
        f_d = alloc.to_d(xc, f, p)
        z = u if parts.tune_on_control else r
        if adaptive is not False:
            tune, F_tune = parts.tune(tune0, z, p, self.dt, on)
        else:
            tune, F_tune = s.tune, jnp.zeros((), r.dtype)
        if not static:  # the baseline keeps its tuning state
            tune = jax.tree_util.tree_map(partial(jnp.where, adaptive), tune, s.tune)
            F_tune = jnp.where(adaptive, F_tune, 0.0).astype(r.dtype)
        F_u, du = tuning.observe(u, s.u_prev, s.du_prev)
        e_int = kin.next_integral(s.e_int, Y, YN)
        e_hist = kin.next_history(s.e_hist, Y, YN)
        new = LoopState(x_new, e_int, r, f_d, u, du, tune, sensor, e_hist)
        obs = dict(
            t=t,
            y=Y_true[:, 0],
            y_nominal=YN[:, 0],
            r_des=r_des,
            r=r,
            f=f,
            u=u,
            target=target,
            F_u=F_u,
            du=du,
            du_prev=s.du_prev,
            F=F_tune,
            A_c=s.tune.A_c,
            F_hat=tune.F_hat,
            on=on,
            x_ctrl=xc,
        )
        if self.vote_grid:
            obs["weights"] = tune.vote.w
        return new, obs

    def advance(self, x, u, p, shared=None):
        """Integrate the exact plant over one cycle with ``u`` held; returns ``(x_next, f)``.
        ``shared``: :meth:`shared_terms` of ``x``, used for the evaluation at the cycle start."""
        parts = self.parts
        model = parts.model
        pl = model.plant
        h = self.dt / self.substeps
        x = model.hold(x, u, p)  # zero-order-hold memory in the plant state
        f_start = None if shared is None else (lambda x_: model.dynamics(x_, u, p, shared))
        x_new, xdot0 = parts.integrate(
            lambda x_: pl.dynamics(x_, u, p), x, h, self.substeps, lambda x_: model.project(x_, p), f_start
        )
        if not parts.observe_mean:  # start and sensor: f is recorded exact (G sees the estimate)
            f = pl.response(x, xdot0, p)
        else:  # the change of y^(rho_i - 1) over the cycle
            cols = tuple(r - 1 for r in parts.kinematic.rhos)
            f = (per_output(pl.outputs(x_new, p), cols) - per_output(pl.outputs(x, p), cols)) / self.dt
        return x_new, f

    def shared_terms(self, x, p):
        """The plant's ``shared(x, p)`` terms (or None; :mod:`rfpt_jax.plants.base`).

        Why: XLA on CPU fuses the components of ``x'`` into one concatenation whose elements are
        computed independently, so such a term is recomputed for every component that uses it
        (an optimisation barrier does not help: XLA removes barriers before fusion). TORA
        evaluated ``sin q1`` and ``cos q1`` three times per point and cycle: 40% of the cycle.
        The rollout without a tangent computes them from the new state at the end of each cycle,
        where they are their own fusion, and carries them, so the next cycle reads them from
        memory (1.45x faster TORA cycles). In the Lyapunov phase their tangent along the state's
        tangent is carried with them (``jax.jvp`` of ``shared``: the chain rule, so the tangent
        is unchanged up to rounding; full TORA points 1.3x faster). Results unchanged (tested).
        Later substeps and RK4 stages evaluate them inline."""
        return self.parts.model.shared_terms(x, p)

    def deformation_map(self, x, r_des, p, A_c, xc=None, shared=None):
        """``r -> G(r, f(x, control(x, r)), r_Des)`` with the plant state frozen (response space)
        or ``Q -> G(Q, Q_Rec(x, Q), Q_Des)`` (force space); ``xc``: the controller's state
        estimate (default ``x``); ``shared``: :meth:`shared_terms` of ``x`` (or None)."""
        model = self.parts.model
        alloc, pl = model.allocation, model.plant
        xc = x if xc is None else xc
        target = alloc.to_d(xc, r_des, p)

        def g(r):
            u = alloc.exert(xc, r, p)
            xh = model.hold(x, u, p)
            f_d = alloc.to_d(xc, pl.response(xh, model.dynamics(xh, u, p, shared), p), p)
            return self.parts.deformation(r, f_d, target, p, A_c)

        return g

    # -----------------------------------------------------------------------------------------
    # rollouts

    def _bad(self, s: LoopState, p, adaptive=True):
        """Whether ``s`` has diverged (non-finite, out of bound, invalid for the plant). The tuned
        ``A_c`` counts for the adaptive run only (``adaptive``: a bool or a traced flag): the
        baseline never reads its tuning state, so its results do not depend on ``A_c``."""
        x_ok = jnp.all(jnp.isfinite(s.x)) & (jnp.max(jnp.abs(s.x)) <= self.bound)
        u_ok = jnp.all(jnp.isfinite(s.u_prev)) & (jnp.max(jnp.abs(s.u_prev)) <= self.bound)
        r_ok = jnp.all(jnp.isfinite(s.r_prev))
        if adaptive is True:
            r_ok = r_ok & jnp.isfinite(s.tune.A_c)
        elif adaptive is not False:
            r_ok = r_ok & (jnp.isfinite(s.tune.A_c) | ~adaptive)
        return ~(x_ok & u_ok & r_ok & self.parts.model.plant.is_valid(s.x, p))

    def _body(self, c: Carry, n, p, adaptive: bool, with_tangent: bool) -> Carry:
        """Cycle ``n`` (the same for every point of a batch: the nominal motion is computed once
        for the batch): the closed loop, divergence freezing, the accumulators and, over the
        evaluation window (``with_tangent``), a tangent of the whole closed-loop state (a
        :class:`LoopState` pytree, never flattened: flattening the carry into one vector costs
        strided copies under ``vmap``) and a tangent of the frozen-state deformation map."""
        s, dtype = c.state, c.state.x.dtype
        shared, shared_dot = c.shared if c.shared is not None else (None, None)
        if with_tangent:
            s_new, v_new, obs = jax.jvp(
                lambda s_, sh: self.cycle(s_, n, p, adaptive, sh),
                (s, shared),
                (c.tangent.v, shared_dot),
                has_aux=True,
            )
        else:
            s_new, obs = self.cycle(s, n, p, adaptive, shared)
        bad = self._bad(s_new, p, adaptive)
        frozen, diverged_at, s_next = freeze(c.acc.frozen, bad, n, c.acc.diverged_at, s, s_new)
        acc = accumulate(c.acc, obs, n, frozen, diverged_at, self.transient, dtype)
        tan, slope = c.tangent, c.slope
        if with_tangent:
            ok = ~frozen
            v, log_growth, _ = renormalise(v_new, tree_norm(v_new), tan.v, tan.log_growth, ok, reciprocal=True)
            tan = StateTangent(v, log_growth)
            # power iteration on the frozen-state deformation map (signed dominant multiplier)
            g = self.deformation_map(s.x, obs["r_des"], p, obs["A_c"], obs["x_ctrl"], shared)
            _, jw = jax.jvp(g, (obs["r"],), (slope.w,))
            w, w_log, wgood = renormalise(jw, jnp.linalg.norm(jw), slope.w, slope.log_growth, ok)
            sign = jnp.where(wgood, 0.9 * slope.sign + 0.1 * jnp.sign(jnp.dot(jw, slope.w)), slope.sign)
            slope = SlopeTangent(w, w_log, sign)
        # computed once here, read by the next cycle (see shared_terms)
        return Carry(s_next, acc, tan, slope, self._cache(s_next, tan.v, p, with_tangent))

    def _cache(self, s: LoopState, v: LoopState, p, with_tangent: bool):
        """The shared terms of ``s.x`` and their tangent along ``v.x`` (zeros without the tangent;
        None without shared terms)."""
        terms = self.shared_terms(s.x, p)
        if terms is None:
            return None
        if not with_tangent:
            return terms, jax.tree_util.tree_map(jnp.zeros_like, terms)
        return jax.jvp(lambda x_: self.shared_terms(x_, p), (s.x,), (v.x,))

    def _start(self, p, dtype) -> Carry:
        s0 = self.initial(p, dtype)
        nd = self.parts.model.allocation.n_d
        n_leaves = sum(leaf.size for leaf in jax.tree_util.tree_leaves(s0))
        v0 = jax.tree_util.tree_map(lambda a: jnp.full(a.shape, 1.0 / np.sqrt(n_leaves), dtype), s0)
        z = jnp.zeros((), dtype)
        return Carry(
            s0,
            init_acc(self.parts.model.plant.n_out, dtype, s0.tune.A_c),
            StateTangent(v0, z),
            SlopeTangent(jnp.full(nd, 1.0 / np.sqrt(nd), dtype), z, z),
            self._cache(s0, s0, p, with_tangent=False),
        )

    @staticmethod
    def _params(params):
        dtype = jnp.asarray(params["A_c"]).dtype
        return {k: jnp.asarray(v, dtype) for k, v in params.items()}, dtype

    def _phase(self, rollout: int, first: int, adaptive: bool, with_tangent: bool, batched: bool = False):
        """``advance(state, params, start, count)`` of one rollout (0: adaptive, 1: baseline) of
        the state ``(run, baseline)``: ``count`` cycles from cycle ``first + start``. The tangent
        phase starts with the tangent of the shared terms along the state's tangent.
        ``batched``: the same on a batch of points (a leading axis): the cycle loop runs over
        the ``vmap`` of a cycle, not ``vmap`` over the loop (which JAX batches by tracing the
        loop body again until its batched carry settles: half the time of tracing the phases).
        A point is done once frozen (no later cycle changes its rollout); a batch of frozen
        points runs no cycle."""
        each = jax.vmap if batched else (lambda f, in_axes=0: f)

        def advance(state, params, start, count):
            p, _ = self._params(params)
            c = state[rollout]
            if batched:  # a cycle leaves a frozen point as it is: a batch of them needs none
                count = jnp.where(jnp.all(c.acc.frozen), 0, count)
            if with_tangent:
                entering = each(lambda c_, p_: self._cache(c_.state, c_.tangent.v, p_, with_tangent=True))(c, p)
                c = c._replace(shared=jax.tree_util.tree_map(partial(jnp.where, start == 0), entering, c.shared))
            n0 = first + start
            body = each(lambda c_, p_, n: self._body(c_, n, p_, adaptive, with_tangent), in_axes=(0, 0, None))
            c = repeat(lambda i, c: body(c, p, n0 + i), c, count)[0]
            return ((c, state[1]) if rollout == 0 else (state[0], c)), c.acc.frozen

        return advance

    def _stage(self, rollout: int, first: int, cycles: int, adaptive: bool, with_tangent: bool) -> Phase:
        """The :class:`Phase` of ``cycles`` cycles of a rollout (each counts half a step); the
        baseline's points share their runs where they read the same parameters (a grid over the
        adaptation's parameters runs one baseline per value of the others)."""
        per_point, batched = (self._phase(rollout, first, adaptive, with_tangent, b) for b in (False, True))
        duplicates = None
        if rollout == 1:

            def skip(state, mask):
                acc = state[1].acc
                return state[0], state[1]._replace(acc=acc._replace(frozen=acc.frozen | mask))

            def copy(state, source):
                return state[0], jax.tree_util.tree_map(lambda a: a[source], state[1])

            duplicates = Duplicates(partial(_baseline_reads, self), skip, copy)
        return Phase(per_point, cycles, weight=0.5, batch_advance=batched, skips_done=True, duplicates=duplicates)

    @property
    def stages(self) -> Stages:
        """The point in stages (:mod:`rfpt_jax.engine.stages`), state ``(run, baseline)``: the
        adaptive run's transient cycles, its evaluation window with the tangents, and the
        non-adaptive baseline's cycles (each counts half a step of the progress)."""
        split = min(self.transient, self.cycles)
        return Stages(
            lambda params: (lambda c: (c, c))(self._start(*self._params(params))),
            (
                self._stage(0, 0, split, adaptive=True, with_tangent=False),
                self._stage(0, split, self.cycles - split, adaptive=True, with_tangent=True),
                self._stage(1, 0, self.cycles, adaptive=False, with_tangent=False),
            ),
            self._finish,
        )

    def _finish(self, state, params) -> dict[str, jax.Array]:
        """The per-point results (:func:`rfpt_jax.engine.closedloop.accumulators.point_results`)."""
        run, base = state
        _, dtype = self._params(params)
        return point_results(
            run.acc,
            base.acc,
            run.state.tune.A_c,
            run.tangent.log_growth,
            run.slope.log_growth,
            run.slope.sign,
            max(self.cycles - self.transient, 1),
            self,
            dtype,
        )

    def point(self, params) -> dict[str, jax.Array]:
        """Simulate one grid point (adaptive and non-adaptive) and return its diagnostics."""
        return self.stages.point(params)

    # -----------------------------------------------------------------------------------------
    # traces

    def trace(self, params, adaptive=True) -> dict[str, jax.Array]:
        """Full time series of one parameter set (every cycle): ``t``, ``y_nominal``, ``y``
        (controlled outputs), ``state`` (whole plant state), ``r_des`` / ``r`` / ``f`` (desired,
        required = deformed, realized response), ``u_desired`` / ``u_exerted`` /
        ``u_recalculated`` (forces of Figs 4.7/5.29), ``A_c``, ``F_hat`` (forgetting integral or
        ``B_n``), ``F`` (the tuning observer), ``frozen``. With ``adaptive=False`` the baseline;
        ``adaptive`` may be a traced flag (one program for both runs)."""
        dtype = jnp.asarray(params["A_c"]).dtype
        p = {k: jnp.asarray(v, dtype) for k, v in params.items()}
        pl = self.parts.model.plant

        def body(carry, n):
            s, frozen = carry
            s_new, obs = self.cycle(s, n, p, adaptive)
            frozen, _, s_new = freeze(frozen, self._bad(s_new, p, adaptive), n, n, s, s_new)
            out = dict(
                t=obs["t"],
                y_nominal=obs["y_nominal"],
                y=obs["y"],
                state=s.x,
                r_des=obs["r_des"],
                r=obs["r"],
                f=obs["f"],
                u_exerted=obs["u"],
                u_desired=pl.control(obs["x_ctrl"], obs["r_des"], p),
                u_recalculated=pl.control(obs["x_ctrl"], obs["f"], p),
                A_c=obs["A_c"],
                F_hat=obs["F_hat"],
                F=obs["F"],
                frozen=frozen,
            )
            if "weights" in obs:
                out["weights"] = obs["weights"]
            return (s_new, frozen), out

        ns = jnp.arange(self.cycles, dtype=jnp.int32)
        _, out = jax.lax.scan(body, (self.initial(p, dtype), jnp.asarray(False)), ns)
        return out


def _baseline_reads(problem: ClosedLoop, params: dict) -> frozenset:
    """The parameters the baseline's results depend on: those ``finish`` reads of the baseline
    rollout, followed back through its cycles to ``begin``
    (:func:`rfpt_jax.engine.dependence.depends_on`). Cached per problem and parameter set."""
    return _reads_cached(problem, tuple(sorted((k, str(v.dtype)) for k, v in params.items())))


@lru_cache(maxsize=32)
def _reads_cached(problem: ClosedLoop, names_dtypes: tuple) -> frozenset:
    params = {k: jax.ShapeDtypeStruct((), np.dtype(dtype)) for k, dtype in names_dtypes}
    stages, advance = problem.stages, problem._phase(1, 0, adaptive=False, with_tangent=False)
    state = jax.eval_shape(stages.begin, params)
    n_run, n_base = (len(jax.tree_util.tree_leaves(rollout)) for rollout in state)
    used = set().union(*depends_on(stages.finish, state, params))
    read = [i - n_run for i in sorted(used) if n_run <= i < n_run + n_base]

    def baseline(p, count):
        s, _ = advance(stages.begin(p), p, jnp.zeros((), jnp.int32), count)
        leaves = jax.tree_util.tree_leaves(s[1])
        return [leaves[i] for i in read]

    names = sorted(params)  # the order of a dict's leaves
    deps = set().union(*depends_on(baseline, params, jax.ShapeDtypeStruct((), np.int32)))
    return frozenset(names[i] for i in deps if i < len(names))
