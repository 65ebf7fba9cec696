"""Closed-loop RFPT control of a plant, swept like the open-loop maps.

:class:`ClosedLoop` is a *problem* for the sweep driver (:mod:`rfpt_jax.sweep.driver`): a frozen,
hashable description of the structure, with ``point(params) -> dict`` (one grid point's
diagnostics, vmapped over the grid) and ``trace(params) -> dict`` (full time series of one
parameter set, for the ``traces/`` group of the result file and for notebooks).

**One control cycle** (catalog section 0; thesis 1 ms) is the pure function :meth:`ClosedLoop.cycle`:

1. at ``t_n = n dt`` read the state ``x_n`` and the error integral; the kinematic block
   (:mod:`rfpt_jax.controllers.kinematics`) gives the desired response ``r_Des_n``;
2. if adaptivity is on (``t_n >= adapt_on`` and not the baseline run) deform it with the RFPT map
   ``r_n = G(r_{n-1}, f_{n-1}, r_Des_n)`` (index convention (3.25): previous input and response,
   new desired value; ``A_c`` from the tuning state); otherwise ``r_n = r_Des_n``. At the switch
   ``r_{n-1}`` is the last applied ``r`` (= ``r_Des``) and ``f_{n-1}`` the last observed response;
3. ``u_n = control(x_n, r_n)``: the plant's approximate inverse model (MRAC: reference model);
4. hold ``u_n`` over the cycle while the *exact* plant is integrated with ``substeps`` explicit
   Euler steps (``x_{k+1} = x_k + h x'_k``, all from the old values, [EXT] ordering) or RK4;
5. observe the realized response ``f_n``: ``observe: start`` (default, [EXT]) takes the exact
   ``y^(rho)`` at ``(x_n, u_n)``, i.e. the Euler-step acceleration; ``observe: mean`` takes
   ``(y^(rho-1)(t_{n+1}) - y^(rho-1)(t_n)) / dt`` (what a sampled sensor sees); ``observe:
   sensor`` feeds the map the plant's measurement model's estimate of ``y^(rho)`` read at the
   start of the next cycle (see :meth:`ClosedLoop.measure`: a plant may replace the exact
   outputs seen by the kinematic block and the state used by ``control`` by estimates, e.g.
   the polynomial differentiator of :mod:`rfpt_jax.controllers.differentiator`);
6. update the tuning rule (:mod:`rfpt_jax.controllers.tuning`) and the error integral
   ``Int e += dt (y_N - y)`` (old values).

**Optional plant hooks** (generic; a plant defines them only where needed):
``measured(x, p)``: the outputs the controller sees (e.g. an observer's estimate; the errors of
the kinematic block use them, the tracking diagnostics the true ``outputs``);
``observe_noise(f, x, key, p)``: the observed response (noise keyed by
``fold_in(fold_in(key(run.seed), _index), cycle)``, so independent of chunking);
``project(x, p)``: applied after every integrator substep (e.g. non-negative concentrations);
``hold(x, u, p)``: stores the held input in the plant state at the start of a cycle (a plant
whose output derivatives depend on the input, e.g. dilution by inflows). Input limits (e.g.
non-negative inflows) belong to the plant's ``control``.

**Voting** (``tuning.rule: voting``): the deformation is the weighted vote of the proposals of
an ``A_c`` grid (:func:`rfpt_jax.controllers.tuning.vote`); ``A_c`` is then the weighted mean of the grid
(also used for ``deformation_slope``) and the traces add ``weights``.

**Deformation space** (``space``; the thesis does not say, catalog 1.7/U15): ``response`` deforms
the desired response (``r`` is an acceleration, ``f`` the realized one); ``force`` deforms the
control itself: ``r_Des -> Q_Des = control(x, r_Des)``, ``f -> Q_Rec = control(x, f)`` (the
"recalculated" force) and the exerted force is the deformed value.

**Forces** (Figs 4.7, 5.29, the "MRAC illusion"): desired ``Q_Des = control(x, r_Des)``, exerted
``Q = control(x, r)``, recalculated ``Q_Rec = control(x, f)``. Non-adaptive: exerted = desired.

**Per-point results** (over the evaluation window ``t >= transient`` unless said otherwise):
``regime``, ``lyapunov`` (largest exponent of the whole closed-loop map, plant state, error
integral, controller memory and tuning state, via ``jax.jvp`` with renormalisation, per second),
``deformation_slope`` (signed dominant multiplier of the deformation map ``r -> G(r, f(x, r),
r_Des)`` at the frozen current state, by power iteration: the closed-loop counterpart of
``G'(r*)``), ``tracking_rms`` / ``tracking_max`` per controlled output (``|y_N - y|``),
``tracking_rms_baseline`` and ``response_error_rms_baseline`` (the non-adaptive run of the same
point), ``response_error_rms`` (``|f_n - r_Des_n|``), ``control_rms`` (``|u|``),
``fluctuation_rms`` (``|u_n - 2 u_{n-1} + u_{n-2}|``, the size of the cycle-to-cycle fluctuation),
``chatter_index`` (fraction of cycles with ``F_n < 0`` for the exerted control, ``F_n`` the
observer of (4.5), differences below the rounding floor ignored), ``A_c_final``, ``A_c_min``,
``A_c_max`` (whole run), ``diverged_at`` (cycle, -1 if none).

**Regimes** (codes of :mod:`rfpt_jax.analysis.classify`), in this order:

* 4 ``divergent``: a state or control became non-finite, exceeded ``bound``, or left the plant's
  valid region; the point is frozen at that cycle (``diverged_at``);
* 3 ``chaotic``: bounded with largest exponent ``> lyap_tol / dt`` (``lyap_tol`` per cycle, as
  for maps): persistent chattering;
* 2 ``periodic``: stable, but the control alternates persistently (``chatter_index > chatter_hi``)
  or the deformation map is expanding (``|deformation_slope| >= 1``): bounded, non-chaotic chattering;
* 5 ``spurious``: stable, not alternating, but the response error is ``spurious_ratio`` times
  *worse* than without adaptation: the deformation locked on a wrong fixed point;
* 1 ``precursor``: the deformation converges alternating (``deformation_slope < 0``) or the control
  alternates intermittently (``chatter_index > chatter_lo``): precursor oscillations;
* 0 ``monotone``: the deformation converges smoothly every cycle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Optional

import jax
import jax.numpy as jnp
import numpy as np

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.controllers import tuning
from rfpt_jax.controllers.kinematics import (
    Nominal,
    desired_response,
    fractional_coefficients,
)
from rfpt_jax.controllers.maps import RFPTParams, get_map
from rfpt_jax.controllers.sigmoids import get_sigmoid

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
    sensor: jax.Array  # measurement-model memory (plant ``sensor_init``/``measure``; empty without one)
    e_hist: Any = ()  # past measured errors (n_out, terms - 1) of the fractional D term, else ()


class Acc(NamedTuple):
    """Diagnostic accumulators (not part of the dynamics)."""

    frozen: jax.Array
    diverged_at: jax.Array
    n_eval: jax.Array
    sq_track: jax.Array  # (n_out,)
    max_track: jax.Array  # (n_out,)
    sq_resp: jax.Array
    sq_u: jax.Array
    sq_fluct: jax.Array
    n_chatter: jax.Array
    A_min: jax.Array
    A_max: jax.Array


def _identity(x):
    return x


def plant_orders(plant) -> tuple[int, ...]:
    """Response order ``rho_i`` of each controlled output (plant ``orders``, default all ``plant.order``)."""
    return tuple(getattr(plant, "orders", None) or (plant.order,) * plant.n_out)


def euler(f, x, h, n, project=_identity, f_start=None):
    """``n`` explicit Euler steps of size ``h`` (each followed by ``project``, e.g. a plant's
    non-negativity); returns the end state and ``f(x)`` at the start (evaluated by ``f_start``
    if given: the same function with terms cached from the state, see :meth:`ClosedLoop.advance`)."""
    k0 = (f_start or f)(x)
    x = project(x + h * k0)
    if n > 4:  # many substeps (chemical plants: 10-80 per cycle): a loop, not an unrolled graph
        return jax.lax.fori_loop(0, n - 1, lambda i, y: project(y + h * f(y)), x), k0
    for _ in range(n - 1):
        x = project(x + h * f(x))
    return x, k0


def rk4(f, x, h, n, project=_identity, f_start=None):
    """``n`` classical Runge-Kutta steps of size ``h`` (each followed by ``project``); returns the
    end state and ``f(x)`` at the start (by ``f_start`` if given, as for :func:`euler`)."""
    k0 = None
    for i in range(n):
        k1 = (f_start or f)(x) if i == 0 else f(x)
        k0 = k1 if i == 0 else k0
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = project(x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    return x, k0


INTEGRATORS = {"euler": euler, "rk4": rk4}


@dataclass(frozen=True)
class ClosedLoop:
    """Static structure of a closed-loop sweep; parameter values come as ``params``.

    ``params`` holds the controller parameters ``K_c, B_c, A_c, K_s, eps, Lam``, the plant's
    ``param_names``, the tuning parameters (:data:`rfpt_jax.controllers.tuning.TUNING_PARAMS`) and
    ``adapt_on`` [s].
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
    feedforward: bool = True
    frac_alpha: float = 0.8  # order of the fractional D term (kinematics.form: fractional)
    frac_terms: int = 0  # its number of terms; 0: the integer-order prescription  # kinematics.feedforward: include y^(rho)_N in r_Des
    vote_grid: tuple = ()  # relative A_c grid of the voting rule (tuning.A_grid / its geometric centre)
    seed: int = 0  # run.seed: observation-noise stream of plants with observe_noise

    @property
    def steps(self) -> int:
        """Cycles per point (the runner's summary reports it as steps)."""
        return self.cycles

    field_dims = {k: ("output",) for k in ("tracking_rms", "tracking_max", "tracking_rms_baseline")}

    # -----------------------------------------------------------------------------------------
    # one cycle

    def _rhos(self) -> tuple[int, ...]:
        return plant_orders(self.plant)

    def _ns(self) -> tuple[int, ...]:
        """Prescription order ``n_i`` of each output."""
        return (self.order,) * self.plant.n_out if isinstance(self.order, int) else tuple(self.order)

    def _uses_integral(self) -> tuple[bool, ...]:
        """Per output: the error integral enters the prescription (PID-type or an integral gain)."""
        if self.gains is not None:
            return (self.gains[0] != 0,) * self.plant.n_out
        if self.frac_terms:
            return (True,) * self.plant.n_out
        return tuple(n == rho + 1 for n, rho in zip(self._ns(), self._rhos()))

    @staticmethod
    def _per_output(M, cols):
        """``M[i, cols[i]]`` for each row ``i`` (static columns)."""
        if len(set(cols)) == 1:
            return M[:, cols[0]]
        return jnp.stack([M[i, c] for i, c in enumerate(cols)])

    def _n_d(self):
        if self.space == "force":
            return self.plant.n_u
        return self.plant.n_d if hasattr(self.plant, "allocate") else self.plant.n_out

    def _to_d(self, xc, r, p):
        """A response of the output space (``n_out``) -> the deformation space: the force
        (``space: force``), the plant's allocation (optional ``allocate(x, r, p)``, e.g. the
        least-squares wheel accelerations of an underactuated cart) or ``r`` itself."""
        if self.space == "force":
            return self.plant.control(xc, r, p)
        if hasattr(self.plant, "allocate"):
            return self.plant.allocate(xc, r, p)
        return r

    def _exert(self, xc, r, p):
        """The control exerted for a deformed ``r`` of the deformation space (a plant with
        ``allocate`` maps it with ``control_d(x, r_d, p)``)."""
        if self.space == "force":
            return r
        if hasattr(self.plant, "allocate"):
            return self.plant.control_d(xc, r, p)
        return self.plant.control(xc, r, p)

    def initial(self, p, dtype) -> LoopState:
        pl = self.plant
        z = lambda n: jnp.zeros(n, dtype)  # noqa: E731
        obs_dim = pl.n_u if tuning.OBSERVED[self.tuning] == "control" else self._n_d()
        x0 = pl.initial_state(p, dtype)
        sensor = pl.sensor_init(x0, p, dtype) if hasattr(pl, "measure") else z(0)
        return LoopState(
            x0,
            z(pl.n_out),
            z(self._n_d()),
            z(self._n_d()),
            z(pl.n_u),
            z(pl.n_u),
            tuning.init(p, obs_dim, dtype, len(self.vote_grid), self._n_d()),
            sensor,
            jnp.zeros((pl.n_out, self.frac_terms - 1), dtype) if self.frac_terms else (),
        )

    def _rfpt(self, p, A_c) -> RFPTParams:
        return RFPTParams(p["K_c"], p["B_c"], A_c, p["K_s"], p["eps"])

    def measure(self, s: LoopState, p):
        """Measurement model (generic; plant methods ``sensor_init(x0, p, dtype) -> memory`` and
        ``measure(memory, x, p, dt, r_prev, u_prev) -> (memory, Y_hat, x_hat)`` (``r_prev``,
        ``u_prev``: the last applied deformed input and exerted control, for observers and
        controller-side signal histories), ``Y_hat`` ``(n_out, rho)`` or
        ``(n_out, rho + 1)`` with an estimated response in the last column, ``x_hat`` the state
        estimate the controller's model uses): the kinematic block sees ``Y_hat`` instead of the
        exact outputs and ``control`` gets ``x_hat``. Without a ``measure`` method: the plant's
        ``measured(x, p)`` where it defines one (e.g. an observer's estimate carried in the plant
        state), else the exact outputs."""
        pl = self.plant
        if hasattr(pl, "measure"):
            return pl.measure(s.sensor, s.x, p, self.dt, s.r_prev, s.u_prev)
        Y = pl.measured(s.x, p) if hasattr(pl, "measured") else pl.outputs(s.x, p)
        return s.sensor, Y, s.x

    def desired(self, x, e_int, t, p, Y=None, e_hist=()):
        """Measured outputs ``(n_out, rho)``, nominal derivatives ``(n_out, rho + 1)`` and the
        desired response ``r_Des`` at ``(x, t)``, from the measured outputs ``Y`` if given (see
        :meth:`measure`), else the plant's ``measured`` outputs or the exact ones."""
        pl = self.plant
        if Y is None:  # the outputs the controller sees without a sensor model (see measure)
            Y = pl.measured(x, p) if hasattr(pl, "measured") else pl.outputs(x, p)
        Y = Y[:, : pl.order]
        YN = self.nominal.derivatives(t, pl.order)
        errors = jnp.concatenate([e_int[:, None], YN[:, : pl.order] - Y], axis=1)
        rhos = self._rhos()
        top = self._per_output(YN, rhos)  # y^(rho_i)_N
        top = top if self.feedforward else jnp.zeros_like(top)
        if self.gains is not None:  # explicit gains of [Int e, e, e', ...] (kinematics.gains)
            return Y, YN, top + errors @ jnp.asarray(self.gains, errors.dtype)
        if self.frac_terms:  # (3.26): 3 Lam^(2-alpha) D^alpha e in place of 3 Lam e'
            c = jnp.asarray(fractional_coefficients(self.frac_alpha, self.frac_terms), x.dtype)
            e = errors[:, 1]
            D = (c[0] * e + e_hist @ c[1:]) / self.dt**self.frac_alpha
            Lam = p["Lam"]
            return Y, YN, top + Lam**3 * e_int + 3 * Lam**2 * e + 3 * Lam ** (2 - self.frac_alpha) * D
        return Y, YN, desired_response(errors, top, p["Lam"], self._ns(), rhos)

    def cycle(self, s: LoopState, n, p, adaptive: bool, shared=None):
        """One control cycle ``n``; returns the next state and this cycle's observables (a dict).
        ``shared``: the plant's :meth:`shared_terms` of ``s.x`` computed beforehand (or None)."""
        pl = self.plant
        t = n.astype(s.x.dtype) * self.dt
        sensor, Y_meas, xc = self.measure(s, p)
        Y_true = pl.outputs(s.x, p)
        Y, YN, r_des = self.desired(s.x, s.e_int, t, p, Y_meas, s.e_hist)
        target = self._to_d(xc, r_des, p)
        on = jnp.asarray(adaptive) & (t >= p["adapt_on"])
        f_prev = s.f_prev
        if self.observe == "sensor":  # the sensor's estimate of the last realized response
            f_hat = self._per_output(Y_meas, self._rhos())
            f_prev = self._to_d(xc, f_hat, p)
        tune0 = s.tune
        if adaptive:
            G, sig = get_map(self.variant), get_sigmoid(self.sigmoid)
            if self.vote_grid:  # voting rule: weighted proposals of the A_c grid (tuning.vote)
                A_i = p["A_c"] * jnp.asarray(self.vote_grid, s.x.dtype)
                props = G(s.r_prev, f_prev, target, self._rfpt(p, A_i[:, None]), sig)
                r_ad, vote, gamma = tuning.vote(s.tune.vote, props, s.r_prev, f_prev, target, p)
                tune0 = s.tune._replace(A_c=jnp.sum(vote.w * A_i), F_hat=gamma, vote=vote)
            else:
                r_ad = G(s.r_prev, f_prev, target, self._rfpt(p, s.tune.A_c), sig)
            r = jnp.where(on, r_ad, target)
        else:
            r = target
        u = self._exert(xc, r, p)
        x_new, f = self.advance(s.x, u, p, shared)
        if hasattr(pl, "observe_noise"):  # noisy observation of the response, keyed (seed, point, cycle)
            idx = jnp.asarray(p.get("_index", 0)).astype(jnp.uint32)
            key = jax.random.fold_in(jax.random.fold_in(jax.random.key(self.seed), idx), n)
            f = pl.observe_noise(f, s.x, key, p)
        f_d = self._to_d(xc, f, p)
        z = u if tuning.OBSERVED[self.tuning] == "control" else r
        if adaptive:
            tune, F_tune = tuning.update(self.tuning, tune0, z, p, self.dt, on)
        else:
            tune, F_tune = s.tune, jnp.zeros((), r.dtype)
        F_u, du = tuning.observe(u, s.u_prev, s.du_prev)
        # the integral is used (PID-type / integral gain); else keep it 0 (no neutral mode)
        used = self._uses_integral()
        if all(used):
            e_int = s.e_int + self.dt * (YN[:, 0] - Y[:, 0])
        elif any(used):
            e_int = jnp.where(jnp.asarray(used), s.e_int + self.dt * (YN[:, 0] - Y[:, 0]), 0.0)
        else:
            e_int = jnp.zeros_like(s.e_int)
        e_hist = s.e_hist
        if self.frac_terms:
            e_hist = jnp.concatenate([(YN[:, 0] - Y[:, 0])[:, None], s.e_hist[:, :-1]], axis=1)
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
        pl = self.plant
        h = self.dt / self.substeps
        x = pl.hold(x, u, p) if hasattr(pl, "hold") else x  # zero-order-hold memory in the plant state
        project = (lambda x_: pl.project(x_, p)) if hasattr(pl, "project") else _identity
        f_start = None if shared is None else (lambda x_: self._xdot(x_, u, p, shared))
        x_new, xdot0 = INTEGRATORS[self.integrator](
            lambda x_: pl.dynamics(x_, u, p), x, h, self.substeps, project, f_start
        )
        if self.observe in ("start", "sensor"):  # "sensor": f is recorded exact, G sees the estimate
            f = pl.response(x, xdot0, p)
        else:  # the change of y^(rho_i - 1) over the cycle
            cols = tuple(r - 1 for r in self._rhos())
            f = (self._per_output(pl.outputs(x_new, p), cols) - self._per_output(pl.outputs(x, p), cols)) / self.dt
        return x_new, f

    def shared_terms(self, x, p):
        """The plant's ``shared(x, p)`` (optional: expensive terms that several components of its
        dynamics need, e.g. ``sin``/``cos`` of an angle), or None.

        Why: XLA on CPU fuses the components of ``x'`` into one concatenation whose elements are
        computed independently, so such a term is recomputed for every component that uses it
        (an optimisation barrier does not help: XLA removes barriers before fusion). TORA
        evaluated ``sin q1`` and ``cos q1`` three times per point and cycle: 40% of the cycle.
        The rollout without a tangent computes them from the new state at the end of each cycle,
        where they are their own fusion, and carries them, so the next cycle reads them from
        memory (1.45x faster TORA cycles). In the Lyapunov phase their tangent along the state's
        tangent is carried with them (``jax.jvp`` of ``shared``: the chain rule, so the tangent
        is unchanged up to rounding; full TORA points 1.3x faster). Results unchanged (tested). Not
        with a ``hold`` (it may change the state they depend on); later substeps and RK4 stages
        evaluate them inline."""
        pl = self.plant
        if hasattr(pl, "shared") and not hasattr(pl, "hold"):
            return pl.shared(x, p)
        return None

    def _xdot(self, x, u, p, shared=None):
        """The exact ``x'``, with the :meth:`shared_terms` of ``x`` if given (a plant without
        ``shared`` keeps its three-argument ``dynamics``)."""
        if shared is None:
            return self.plant.dynamics(x, u, p)
        return self.plant.dynamics(x, u, p, shared=shared)

    def deformation_map(self, x, r_des, p, A_c, xc=None, shared=None):
        """``r -> G(r, f(x, control(x, r)), r_Des)`` with the plant state frozen (response space)
        or ``Q -> G(Q, Q_Rec(x, Q), Q_Des)`` (force space); ``xc``: the controller's state
        estimate (default ``x``); ``shared``: :meth:`shared_terms` of ``x`` (or None)."""
        pl = self.plant
        xc = x if xc is None else xc
        G, sig = get_map(self.variant), get_sigmoid(self.sigmoid)
        target = self._to_d(xc, r_des, p)

        def g(r):
            u = self._exert(xc, r, p)
            xh = pl.hold(x, u, p) if hasattr(pl, "hold") else x
            f_d = self._to_d(xc, pl.response(xh, self._xdot(xh, u, p, shared), p), p)
            return G(r, f_d, target, self._rfpt(p, A_c), sig)

        return g

    # -----------------------------------------------------------------------------------------
    # rollouts

    def _bad(self, s: LoopState, p):
        x_ok = jnp.all(jnp.isfinite(s.x)) & (jnp.max(jnp.abs(s.x)) <= self.bound)
        u_ok = jnp.all(jnp.isfinite(s.u_prev)) & (jnp.max(jnp.abs(s.u_prev)) <= self.bound)
        r_ok = jnp.all(jnp.isfinite(s.r_prev)) & jnp.isfinite(s.tune.A_c)
        return ~(x_ok & u_ok & r_ok & self.plant.is_valid(s.x, p))

    def _accumulate(self, acc: Acc, obs, n, bad, dtype) -> Acc:
        frozen = acc.frozen | bad
        diverged_at = jnp.where(bad & ~acc.frozen, n, acc.diverged_at)
        ev = (n >= self.transient) & ~frozen
        w = ev.astype(dtype)
        err = jnp.abs(obs["y_nominal"] - obs["y"])
        resp = obs["f"] - obs["r_des"]
        u = obs["u"]
        floor = (jnp.sqrt(jnp.finfo(dtype).eps) * (1.0 + jnp.max(jnp.abs(u)))) ** 2
        chat = (obs["F_u"] < -floor) & ev
        A = obs["A_c"]
        return Acc(
            frozen=frozen,
            diverged_at=diverged_at,
            n_eval=acc.n_eval + ev.astype(jnp.int32),
            sq_track=acc.sq_track + w * err * err,
            max_track=jnp.where(ev, jnp.maximum(acc.max_track, err), acc.max_track),
            sq_resp=acc.sq_resp + w * jnp.dot(resp, resp),
            sq_u=acc.sq_u + w * jnp.dot(u, u),
            sq_fluct=acc.sq_fluct + w * jnp.sum((obs["du"] - obs["du_prev"]) ** 2),
            n_chatter=acc.n_chatter + chat.astype(jnp.int32),
            A_min=jnp.where(frozen, acc.A_min, jnp.minimum(acc.A_min, A)),
            A_max=jnp.where(frozen, acc.A_max, jnp.maximum(acc.A_max, A)),
        )

    def _init_acc(self, dtype, A0) -> Acc:
        z = jnp.zeros((), dtype)
        n_out = self.plant.n_out
        return Acc(
            jnp.asarray(False),
            jnp.asarray(-1, jnp.int32),
            jnp.asarray(0, jnp.int32),
            jnp.zeros(n_out, dtype),
            jnp.zeros(n_out, dtype),
            z,
            z,
            z,
            jnp.asarray(0, jnp.int32),
            A0,
            A0,
        )

    def _rollout(self, p, dtype, adaptive: bool, tangent: bool):
        """Roll all cycles; over the evaluation window (if ``tangent``) also propagate a tangent of
        the whole closed-loop state (a :class:`LoopState` pytree, never flattened: flattening
        the carry into one vector costs strided copies under ``vmap``) and a tangent of the
        frozen-state deformation map."""
        tm = jax.tree_util.tree_map
        s0 = self.initial(p, dtype)
        tiny = jnp.finfo(dtype).tiny

        def tree_norm(t):
            return jnp.sqrt(sum(jnp.sum(leaf * leaf) for leaf in jax.tree_util.tree_leaves(t)))

        def body(carry, n, with_tangent):
            s, acc, v, lg, w, wlg, walt, cache = carry
            if with_tangent:  # cache: the shared terms of s.x and their tangent along v.x (or None)
                shared, shared_dot = cache if cache is not None else (None, None)
                s_new, v_new, obs = jax.jvp(
                    lambda s_, sh: self.cycle(s_, n, p, adaptive, sh), (s, shared), (v, shared_dot), has_aux=True
                )
            else:  # cache: the shared terms of s.x (or None)
                shared = cache
                s_new, obs = self.cycle(s, n, p, adaptive, shared)
            bad = self._bad(s_new, p)
            acc = self._accumulate(acc, obs, n, bad, dtype)
            frozen = acc.frozen
            s_next = tm(lambda a, b: jnp.where(frozen, a, b), s, s_new)
            if with_tangent:
                ok = ~frozen
                norm = tree_norm(v_new)
                good = ok & (norm > 0) & jnp.isfinite(norm)
                lg = jnp.where(good, lg + jnp.log(jnp.maximum(norm, tiny)), lg)
                inv = 1.0 / jnp.where(good, norm, 1.0)
                v = tm(lambda a, b: jnp.where(good, b * inv, a), v, v_new)
                # power iteration on the frozen-state deformation map (signed dominant multiplier)
                g = self.deformation_map(s.x, obs["r_des"], p, obs["A_c"], obs["x_ctrl"], shared)
                _, jw = jax.jvp(g, (obs["r"],), (w,))
                wn = jnp.linalg.norm(jw)
                wgood = ok & (wn > 0) & jnp.isfinite(wn)
                wlg = jnp.where(wgood, wlg + jnp.log(jnp.maximum(wn, tiny)), wlg)
                walt = jnp.where(wgood, 0.9 * walt + 0.1 * jnp.sign(jnp.dot(jw, w)), walt)
                w = jnp.where(wgood, jw / jnp.where(wgood, wn, 1.0), w)
            # computed once here, read by the next cycle (see shared_terms)
            cache = tangent_cache(s_next, v) if with_tangent else self.shared_terms(s_next.x, p)
            return (s_next, acc, v, lg, w, wlg, walt, cache), None

        def tangent_cache(s_, v_):
            if not has_shared:
                return None
            return jax.jvp(lambda x_: self.shared_terms(x_, p), (s_.x,), (v_.x,))

        nd = self._n_d()
        n_leaves = sum(leaf.size for leaf in jax.tree_util.tree_leaves(s0))
        v0 = tm(lambda a: jnp.full(a.shape, 1.0 / np.sqrt(n_leaves), dtype), s0)
        z = jnp.zeros((), dtype)
        shared0 = self.shared_terms(s0.x, p)
        has_shared = shared0 is not None
        carry = (s0, self._init_acc(dtype, s0.tune.A_c), v0, z, jnp.full(nd, 1.0 / np.sqrt(nd), dtype), z, z, shared0)
        split = self.transient if tangent else self.cycles
        ns = jnp.arange(self.cycles, dtype=jnp.int32)
        carry, _ = jax.lax.scan(lambda c, n: body(c, n, False), carry, ns[:split])
        if tangent and split < self.cycles:
            carry = (*carry[:-1], tangent_cache(carry[0], carry[2]))
            carry, _ = jax.lax.scan(lambda c, n: body(c, n, True), carry, ns[split:])
        s, acc, v, lg, w, wlg, walt, _ = carry
        return s, acc, lg, wlg, walt

    def point(self, params) -> dict[str, jax.Array]:
        """Simulate one grid point (adaptive and non-adaptive) and return its diagnostics."""
        dtype = jnp.asarray(params["A_c"]).dtype
        p = {k: jnp.asarray(v, dtype) for k, v in params.items()}
        s, acc, lg, wlg, walt = self._rollout(p, dtype, adaptive=True, tangent=True)
        _, base, _, _, _ = self._rollout(p, dtype, adaptive=False, tangent=False)
        n_ev = jnp.maximum(acc.n_eval, 1).astype(dtype)
        n_ev_b = jnp.maximum(base.n_eval, 1).astype(dtype)
        n_tan = max(self.cycles - self.transient, 1)
        frozen = acc.frozen
        nan = jnp.asarray(jnp.nan, dtype)
        lyap_cycle = jnp.where(frozen, nan, lg / n_tan)
        slope = jnp.where(frozen, nan, jnp.sign(walt) * jnp.exp(wlg / n_tan))
        chatter = acc.n_chatter / n_ev
        resp = jnp.sqrt(acc.sq_resp / n_ev)
        resp_b = jnp.where(base.frozen, nan, jnp.sqrt(base.sq_resp / n_ev_b))
        stable = lyap_cycle <= self.lyap_tol
        worse = resp > self.spurious_ratio * jnp.where(base.frozen, jnp.inf, resp_b)
        spurious = worse & (chatter <= self.chatter_lo)
        code = jnp.where(
            frozen,
            Regime.DIVERGENT,
            jnp.where(
                ~stable,
                Regime.CHAOTIC,
                jnp.where(
                    (chatter > self.chatter_hi) | (jnp.abs(slope) >= 1.0),
                    Regime.PERIODIC,
                    jnp.where(
                        spurious,
                        Regime.SPURIOUS,
                        jnp.where((slope < 0) | (chatter > self.chatter_lo), Regime.PRECURSOR, Regime.MONOTONE),
                    ),
                ),
            ),
        )
        # averages over the evaluated cycles (those before a divergence); NaN without any (the
        # run diverged before the transient ended), never a misleading 0
        none = acc.n_eval == 0
        blank = lambda a: jnp.where(none, nan, a)  # noqa: E731
        return {
            "regime": code.astype(jnp.int8),
            "lyapunov": lyap_cycle / self.dt,
            "deformation_slope": slope,
            "tracking_rms": blank(jnp.sqrt(acc.sq_track / n_ev)),
            "tracking_max": blank(acc.max_track),
            "tracking_rms_baseline": jnp.where(base.frozen, nan, jnp.sqrt(base.sq_track / n_ev_b)),
            "response_error_rms": blank(resp),
            "response_error_rms_baseline": resp_b,
            "control_rms": blank(jnp.sqrt(acc.sq_u / n_ev)),
            "fluctuation_rms": blank(jnp.sqrt(acc.sq_fluct / n_ev)),
            "chatter_index": blank(chatter),
            "A_c_final": s.tune.A_c,
            "A_c_min": acc.A_min,
            "A_c_max": acc.A_max,
            "diverged_at": acc.diverged_at,
        }

    # -----------------------------------------------------------------------------------------
    # traces

    def trace(self, params, adaptive: bool = True) -> dict[str, jax.Array]:
        """Full time series of one parameter set (every cycle): ``t``, ``y_nominal``, ``y``
        (controlled outputs), ``state`` (whole plant state), ``r_des`` / ``r`` / ``f`` (desired,
        required = deformed, realized response), ``u_desired`` / ``u_exerted`` /
        ``u_recalculated`` (forces of Figs 4.7/5.29), ``A_c``, ``F_hat`` (forgetting integral or
        ``B_n``), ``F`` (the tuning observer), ``frozen``. With ``adaptive=False`` the baseline."""
        dtype = jnp.asarray(params["A_c"]).dtype
        p = {k: jnp.asarray(v, dtype) for k, v in params.items()}
        pl = self.plant

        def body(carry, n):
            s, frozen = carry
            s_new, obs = self.cycle(s, n, p, adaptive)
            frozen = frozen | self._bad(s_new, p)
            s_new = jax.tree_util.tree_map(lambda a, b: jnp.where(frozen, a, b), s, s_new)
            x = s.x
            out = dict(
                t=obs["t"],
                y_nominal=obs["y_nominal"],
                y=obs["y"],
                state=x,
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
