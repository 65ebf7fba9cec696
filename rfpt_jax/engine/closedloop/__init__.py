"""Closed-loop RFPT control of a plant, swept like the open-loop maps.

:class:`ClosedLoop` is a *problem* for the sweep driver (:mod:`rfpt_jax.sweep.driver`): a frozen,
hashable description of the structure, with ``point(params) -> dict`` (one grid point's
diagnostics, vmapped over the grid) and ``trace(params) -> dict`` (full time series of one
parameter set, for the ``traces/`` group of the result file and for notebooks). The plant's
interface and optional hooks are documented once, in :mod:`rfpt_jax.plants.base`.

Parts: :mod:`.integrators` (Euler, RK4), :mod:`.kinematic` (the kinematic block),
:mod:`.adaptation` (the deformation, tuning and voting), :mod:`.accumulators` (diagnostics and
the per-point results; the regime rule is
:func:`rfpt_jax.analysis.classify.classify_closed_loop`), :mod:`.loop` (the cycle and the
rollouts). Tangent renormalisation and divergence freezing: :mod:`rfpt_jax.engine.tangent`.

**One control cycle** (thesis: 1 ms) is the pure function :meth:`ClosedLoop.cycle`:

1. at ``t_n = n dt`` read the state ``x_n`` and the error integral; the kinematic block
   (:mod:`rfpt_jax.controllers.kinematics`) gives the desired response ``r_Des_n``;
2. if adaptivity is on (``t_n >= adapt_on`` and not the baseline run) deform it with the RFPT map
   ``r_n = G(r_{n-1}, f_{n-1}, r_Des_n)`` (index convention (3.25): previous input and response,
   new desired value; ``A_c`` from the tuning state); otherwise ``r_n = r_Des_n``. At the switch
   ``r_{n-1}`` is the last applied ``r`` (= ``r_Des``) and ``f_{n-1}`` the last observed response;
3. ``u_n = control(x_n, r_n)``: the plant's approximate inverse model (MRAC: reference model);
4. hold ``u_n`` over the cycle while the *exact* plant is integrated with ``substeps`` explicit
   Euler steps (``x_{k+1} = x_k + h x'_k``, all from the old values) or RK4;
5. observe the realized response ``f_n``: ``observe: start`` (default) takes the exact
   ``y^(rho)`` at ``(x_n, u_n)``, i.e. the Euler-step acceleration; ``observe: mean`` takes
   ``(y^(rho-1)(t_{n+1}) - y^(rho-1)(t_n)) / dt`` (what a sampled sensor sees); ``observe:
   sensor`` feeds the map the plant's measurement model's estimate of ``y^(rho)`` read at the
   start of the next cycle;
6. update the tuning rule (:mod:`rfpt_jax.controllers.tuning`) and the error integral
   ``Int e += dt (y_N - y)`` (old values).

**Voting** (``tuning.rule: voting``): the deformation is the weighted vote of the proposals of
an ``A_c`` grid (:func:`rfpt_jax.controllers.tuning.vote`); ``A_c`` is then the weighted mean of the grid
(also used for ``deformation_slope``) and the traces add ``weights``.

**Deformation space** (``space``; the thesis does not say which): ``response`` deforms the
desired response (``r`` is an acceleration, ``f`` the realized one); ``force`` deforms the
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

**Regimes** (:func:`rfpt_jax.analysis.classify.classify_closed_loop`, in this order): 4
``divergent`` (non-finite, beyond ``bound`` or invalid; frozen at ``diverged_at``), 3 ``chaotic``
(largest exponent ``> lyap_tol / dt``), 2 ``periodic`` (``chatter_index > chatter_hi`` or
``|deformation_slope| >= 1``), 5 ``spurious`` (not alternating, response error ``spurious_ratio``
times worse than without adaptation), 1 ``precursor`` (``deformation_slope < 0`` or
``chatter_index > chatter_lo``), 0 ``monotone``.
"""

from rfpt_jax.engine.closedloop.integrators import INTEGRATORS, euler, rk4
from rfpt_jax.engine.closedloop.loop import LOOP_PARAMS, ClosedLoop, LoopState, resolve
from rfpt_jax.plants.base import plant_orders

__all__ = ["INTEGRATORS", "LOOP_PARAMS", "ClosedLoop", "LoopState", "euler", "plant_orders", "resolve", "rk4"]
