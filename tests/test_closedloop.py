"""Closed-loop engine: TORA physics, perfect-model closed forms, thesis claims,
Lyapunov signs, tuning against chattering."""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.controllers.kinematics import Nominal, NominalSpec
from rfpt_jax.controllers.tuning import TUNING_DEFAULTS
from rfpt_jax.engine.closedloop import ClosedLoop, euler, rk4
from rfpt_jax.plants import tora, vanderpol
from rfpt_jax.sweep.traces import trace_run
from tests.cl_helpers import REPO, point, resolved, trace

TORA_P = dict(tora.Config().scalars())


def test_tora_mass_matrix_spd_and_solve_matches_4_1():
    plant, p = tora.build(tora.Config())
    for q1 in np.linspace(-1.55, 1.55, 13):
        q = jnp.array([q1, 0.3, -0.2])
        M = np.asarray(plant.mass_matrix(q, p))
        np.testing.assert_allclose(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        qd, u = jnp.array([0.7, -0.4, 0.2]), jnp.array([12.0, -3.0])
        bias = np.array([-p["m"] * p["L"] * p["g"] * np.sin(q1), 0.0, -p["m"] * p["L"] * np.sin(q1) * 0.7**2])
        ref = np.linalg.solve(M, np.array([12.0, -3.0, 0.0]) - bias)  # (4.1) with Q3 = 0
        np.testing.assert_allclose(plant.accelerations(q, qd, u, p), ref, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method,order,hs", [("euler", 1, (2e-3, 1e-3)), ("rk4", 4, (2e-2, 1e-2))])
def test_tora_energy_drift_has_integrator_order(method, order, hs):
    """Free TORA (Q = 0, g = 0) conserves q'^T M q' / 2: drift ~ h for Euler, ~ h^4 for RK4."""
    plant, p = tora.build(tora.Config(g=0.0))
    x0 = jnp.array([0.2, 0.0, 0.0, 1.0, -0.5, 0.3])
    u = jnp.zeros(2)
    E0 = plant.energy(x0, p)
    integ = {"euler": euler, "rk4": rk4}[method]
    drift = []
    for h in hs:
        n = int(round(2.0 / h))
        one = lambda i, x: integ(lambda y: plant.dynamics(y, u, p), x, h, 1)[0]  # noqa: E731
        x = jax.jit(lambda x: jax.lax.fori_loop(0, n, one, x))(x0)
        drift.append(abs(float(plant.energy(x, p) - E0)))
    ratio = drift[0] / drift[1]
    assert 2**order * 0.75 < ratio < 2**order * 1.35, (drift, ratio)


@dataclass(frozen=True)
class PerfectVdP(vanderpol.VanDerPol):
    """Van der Pol whose controller model is exact (approximate = exact)."""

    def inverse_model(self, q, qd, r, p):
        return p["m"] * r + p["k"] * jnp.tanh(q / p["w"]) + p["b"] * (q * q - p["d"]) * qd


def closed_form_error(form, Lam, e0, e1, t):
    """Tracking error of (Lam + d/dt)^2 e = 0 (PD) or (Lam + d/dt)^3 Int e = 0 (PID), Int e(0) = 0."""
    if form == "pd":
        return (e0 + (e1 + Lam * e0) * t) * np.exp(-Lam * t)
    c1, c2 = e0, (e1 + 2 * Lam * e0) / 2  # Int e = (c1 t + c2 t^2) exp(-Lam t)
    return (c1 + 2 * c2 * t - Lam * (c1 * t + c2 * t * t)) * np.exp(-Lam * t)


@pytest.mark.parametrize("form,order", [("pd", 2), ("pid", 3)])
def test_perfect_model_keeps_desired_response_and_linear_error_dynamics(form, order):
    plant = PerfectVdP(q0=(0.3,), qd0=(-0.2,))
    p = dict(
        vanderpol.Config().scalars(),
        K_c=-2000.0,
        B_c=1.0,
        A_c=5e-4,
        K_s=1.0,
        eps=1.0,
        Lam=6.0,
        adapt_on=0.0,
        **TUNING_DEFAULTS,
    )  # A_c |K_c| df/dr = 1: the deadbeat setting
    cl = ClosedLoop(plant, Nominal((NominalSpec.make(constant=0.0),)), variant="siso", order=order, cycles=2000)
    t = np.arange(2000) * 1e-3
    ref = closed_form_error(form, 6.0, -0.3, 0.2, t)
    for adaptive in (False, True):
        tr = {k: np.asarray(v) for k, v in jax.jit(lambda q: cl.trace(q, adaptive))(p).items()}
        e = tr["y_nominal"][:, 0] - tr["y"][:, 0]
        np.testing.assert_allclose(tr["f"][1:], tr["r"][1:], rtol=1e-9, atol=1e-9)  # f(r) = r
        # Euler at 1 ms: agreement to O(dt)
        assert np.max(np.abs(e - ref)) < 0.02 * np.max(np.abs(ref)), np.max(np.abs(e - ref))
        dev = np.max(np.abs(tr["r"][1:] - tr["r_des"][1:])) / np.max(np.abs(tr["r_des"]))
        assert dev < (1e-12 if not adaptive else 1e-2), dev  # the RFPT leaves r_Des (nearly) untouched


@pytest.fixture(scope="module")
def tora_thesis():
    """tora.yaml on the thesis settings (A_c_ini = 1e-7 tuned by (4.5)), 4 s."""
    res = resolved("configs/tora.yaml", "simulation.duration=4.0", "grid={}", "traces=[]")
    return res


@pytest.mark.parametrize("K_c,B_c", [(-1e4, 1.0), (1e4, -1.0)])
def test_tora_adaptive_beats_non_adaptive_on_thesis_settings(tora_thesis, K_c, B_c):
    out = point(tora_thesis, K_c=K_c, B_c=B_c)
    ad, base = np.linalg.norm(out["tracking_rms"]), np.linalg.norm(out["tracking_rms_baseline"])
    assert int(out["regime"]) in (0, 1) and out["diverged_at"] == -1
    assert ad < base / 5, (ad, base)  # measured: about 9x on the 15 s run of tora.yaml
    assert out["A_c_final"] > 1e-5  # (4.5) raised A_c from 1e-7 to the precursor edge


def test_tora_mrac_illusion(tora_thesis):
    tr = trace(tora_thesis)
    on = tr["t"] >= 1.0
    rec = np.abs(tr["u_recalculated"] - tr["u_desired"])[on].mean(axis=0)
    exe = np.abs(tr["u_exerted"] - tr["u_desired"])[on].mean(axis=0)
    assert np.all(rec < exe), (rec, exe)  # recalculated closer to desired than exerted (Fig 4.7)
    assert rec[0] < 0.2 * exe[0]  # Q1: measured 3.8 vs 67 N m
    # non-adaptive: desired = exerted exactly (5.1.3, Fig 5.24), and without the deformation the
    # reference model's recalculated force is far from the desired one (no MRAC illusion)
    base = trace_run(tora_thesis.problem, tora_thesis.base, adaptive=False)
    np.testing.assert_array_equal(base["u_exerted"], base["u_desired"])
    np.testing.assert_array_equal(base["y"], tr["y_baseline"])
    rec_base = np.abs(base["u_recalculated"] - base["u_desired"])[on].mean(axis=0)
    assert rec_base[0] > 5 * rec[0], (rec_base, rec)  # Q1: measured 52 vs 4.5 N m on the 15 s run


def test_tora_precursor_rule_stops_chattering_of_too_large_A_c(tora_thesis):
    big = 1.78e-4  # fixed: persistent bounded chattering
    fixed = point(tora_thesis, A_c=big, v_plus=0.0)
    tuned = point(tora_thesis, A_c=big)
    assert fixed["chatter_index"] > 0.9
    assert tuned["A_c_final"] < big and tuned["chatter_index"] < 0.5 * fixed["chatter_index"]
    tr = trace(tora_thesis, A_c=big)
    dA = np.diff(tr["A_c"])
    neg = (tr["F_hat"][:-1] < 0) & (tr["t"][:-1] >= 0.2)
    assert neg.sum() > 10 and np.all(dA[neg][dA[neg] != 0] < 0)  # A_c is driven down while F-hat < 0
    assert np.mean(tr["F_hat"][tr["t"] > 0.2] < 0) > 0.05  # and F-hat did go negative


@dataclass(frozen=True)
class NoSharedTerms(ClosedLoop):
    """The same loop evaluating every term inline (no carried ``shared`` terms)."""

    def shared_terms(self, x, p):
        return None


@pytest.mark.parametrize("integrator,substeps", [("euler", 1), ("rk4", 2)])
def test_carried_shared_terms_change_no_result(integrator, substeps):
    """TORA's ``sin q1, cos q1`` are computed once per cycle and carried to the next one, with
    their tangent in the Lyapunov phase (``ClosedLoop.shared_terms``, a speed-up only): every
    result equals the inline evaluation, on converging, tuned, chattering and diverging (wrong
    sign) points, and the cache is really passed to the dynamics at the cycle start."""
    res = resolved(
        "configs/tora.yaml",
        "simulation.duration=2.5",
        "simulation.transient=2.0",
        "grid={}",
        "traces=[]",
        f"simulation.integrator={integrator}",
        f"simulation.substeps={substeps}",
    )
    prob = res.problem
    seen = []

    @dataclass(frozen=True)
    class Spy(tora.Tora):
        def accelerations(self, q, qd, u, p, shared=None):
            seen.append(shared is not None)
            return super().accelerations(q, qd, u, p, shared)

    spy = Spy(q0=prob.plant.q0, qd0=prob.plant.qd0, param_names=prob.plant.param_names)
    cached = ClosedLoop(**dict(prob.__dict__, plant=spy))
    inline = NoSharedTerms(**prob.__dict__)
    pts = dict(
        A_c=np.array([1e-6, 1e-5, 1e-5, 1.78e-4, 1e-5]),
        v_plus=np.array([0.0, 0.0, 1e-4, 0.0, 0.0]),
        K_c=np.array([-1e4, -1e4, -1e4, -1e4, 1e4]),
    )
    params = {k: np.broadcast_to(np.asarray(res.base.get(k, 0.0)), (5,)).copy() for k in res.base}
    params.update(pts)
    a = jax.jit(jax.vmap(cached.point))(params)
    b = jax.jit(jax.vmap(inline.point))(params)
    # every evaluation at a cycle start uses the cache (Euler with one substep: all of them), later
    # substeps and RK4 stages evaluate inline
    assert all(seen) if substeps == 1 else any(seen) and not all(seen)
    assert int(a["diverged_at"][4]) >= 0 and np.all(np.asarray(a["diverged_at"][:4]) == -1)
    for k in a:  # the exponent of the tuned point moves by 1e-8 (rounding of the tangent; XLA's
        # fast-math reassociation moves it by 1.4e-2; dropping the cached terms' tangent by 6e-4)
        tol = 1e-6 if k == "lyapunov" else 1e-12
        np.testing.assert_allclose(np.asarray(a[k]), np.asarray(b[k]), rtol=tol, atol=0, err_msg=k)


@pytest.fixture(scope="module")
def vdp():
    return resolved("configs/vanderpol.yaml", "simulation.duration=10.0", "grid={}", "traces=[]")


def test_vanderpol_fig_4_24_ordering(vdp):
    no_ks = point(vdp, K_s=1e9, dA_c=0.0)
    ks = point(vdp, K_s=100.0, dA_c=0.0)
    ks_tuned = point(vdp, K_s=100.0, dA_c=1e-6)
    f = [float(c["fluctuation_rms"]) for c in (no_ks, ks, ks_tuned)]
    assert f[0] > 3 * f[1] > 3 * f[2], f  # largest without K_s, reduced by K_s, much reduced by tuning
    assert no_ks["chatter_index"] > ks_tuned["chatter_index"]
    base = float(np.linalg.norm(ks["tracking_rms_baseline"]))
    assert all(float(np.linalg.norm(c["tracking_rms"])) < 0.01 * base for c in (no_ks, ks, ks_tuned))
    assert ks_tuned["A_c_final"] < 5e-3


def test_closed_loop_lyapunov_sign(vdp):
    smooth = point(vdp, A_c=1e-3, dA_c=0.0)
    assert int(smooth["regime"]) == 0 and float(smooth["lyapunov"]) < -1.0
    res = resolved(
        "configs/vanderpol.yaml",
        "simulation.duration=3.0",
        "simulation.transient=1.0",
        "grid={}",
        "traces=[]",
        "controller.variant=siso",
    )
    chat = point(res, A_c=0.05, dA_c=0.0, K_s=1e9)
    assert float(chat["lyapunov"]) > 10.0 and int(chat["regime"]) == 3 and chat["chatter_index"] > 0.1


def test_run_diverging_before_the_transient_has_nan_averages():
    """A run that diverges before the evaluation window starts has no evaluated cycle: its
    averages are NaN (never a perfect-looking 0); a run evaluated until it diverges keeps them."""
    from rfpt_jax.config.schema import load_config
    from rfpt_jax.sweep.driver import Grid, sweep_to_arrays

    res = load_config(
        REPO / "configs" / "tora.yaml",
        [
            "simulation.duration=1.5",
            "simulation.transient=1.0",
            "traces=[]",
            "grid={A_c: [1.0e-5], K_c: [-1.0e4, 1.0e4]}",
        ],
    )  # the right sign, and the wrong one (diverges)
    out = sweep_to_arrays(res.problem, Grid(res.axes, res.base))
    good, bad = 0, 1
    assert out["diverged_at"][0, bad] < 1000 and out["diverged_at"][0, good] == -1
    for k in ("tracking_rms", "tracking_max", "response_error_rms", "control_rms", "fluctuation_rms", "chatter_index"):
        assert np.all(np.isnan(out[k][0, bad])), k
        assert np.all(np.isfinite(out[k][0, good])), k


def test_a_frozen_point_keeps_its_sums_whatever_it_observes():
    """After a divergence a point is frozen and its later cycles change none of its sums, even
    where their observables overflow (0 * inf would be NaN): what lets the driver skip whole
    micro-batches of frozen points without changing a bit; an evaluated cycle adds its squares."""
    from rfpt_jax.engine.closedloop.accumulators import accumulate, init_acc

    acc = init_acc(2, jnp.float64, jnp.asarray(1e-5))._replace(sq_track=jnp.array([0.25, 4.0]), n_eval=jnp.int32(3))
    obs = {
        "y_nominal": jnp.array([jnp.inf, 1.0]),
        "y": jnp.array([0.0, jnp.nan]),
        "f": jnp.array([jnp.inf, 0.0]),
        "r_des": jnp.array([-jnp.inf, 0.0]),
        "u": jnp.array([1e300, -1e300]),
        "du": jnp.array([jnp.inf, 0.0]),
        "du_prev": jnp.array([0.0, 0.0]),
        "F_u": jnp.asarray(jnp.nan),
        "A_c": jnp.asarray(jnp.inf),
    }
    frozen = accumulate(acc, obs, 5000, jnp.asarray(True), jnp.int32(40), 10, jnp.float64)
    for name, before, after in zip(acc._fields, acc, frozen):
        if name not in ("frozen", "diverged_at"):
            assert np.asarray(before).tobytes() == np.asarray(after).tobytes(), name
    live = dict(obs, y_nominal=jnp.array([3.0, 1.0]), y=jnp.array([1.0, 1.5]))
    evaluated = accumulate(acc, live, 5000, jnp.asarray(False), jnp.int32(-1), 10, jnp.float64)
    np.testing.assert_array_equal(evaluated.sq_track, [0.25 + 4.0, 4.0 + 0.25])
    assert int(evaluated.n_eval) == 4


def test_the_baseline_reads_no_adaptation_parameter():
    """The non-adaptive baseline applies r_Des without the deformation or the tuning rule, so
    its results depend on no controller or tuning parameter (found from the jaxpr), but on Lam
    and the plant's parameters; even a non-finite A_c (fed to the engine directly) leaves it as
    it is, while the adaptive run diverges."""
    from rfpt_jax.config.grid import Grid
    from rfpt_jax.sweep.driver import sweep_to_arrays

    res = resolved("configs/tora.yaml", "simulation.duration=1.0", "simulation.transient=0.5", "traces=[]")
    params = {k: jax.ShapeDtypeStruct((), np.asarray(v).dtype) for k, v in res.grid.params(0, 1, np.float64).items()}
    reads = res.problem.stages.phases[2].duplicates.reads(params)
    assert {"Lam", "m", "M", "L", "Theta", "m_ref"} <= reads
    assert not reads & {"A_c", "K_c", "B_c", "K_s", "eps", "v_plus", "c_v", "F_thr", "beta", "adapt_on", "_index"}
    out = sweep_to_arrays(res.problem, Grid({"A_c": np.array([1e-5, np.nan, 3e-4])}, res.base))
    assert out["diverged_at"][1] >= 0 and out["diverged_at"][0] == -1
    for k in ("tracking_rms_baseline", "response_error_rms_baseline"):
        assert np.isfinite(out[k][0]).all() and out[k][1].tobytes() == out[k][0].tobytes() == out[k][2].tobytes(), k


def test_adapter_resolves_the_optional_hooks_once():
    """The plant adapter: defaults for a plant without hooks, the documented interactions
    (``shared`` ignored with a ``hold``, ``space: force`` before ``allocate``, ``measure`` and
    ``measured`` exclusive) and the control cycle bound by ``with_cycle``."""
    from rfpt_jax.plants import aeroplane, brusselator_cstr, luenberger, spring4
    from rfpt_jax.plants.base import Allocated, Exact, ForceSpace, Observer, OutputSpace, Sensor, adapt

    bare = adapt(tora.build(tora.Config())[0], 1e-3)
    assert type(bare.measurement) is Exact and type(bare.allocation) is OutputSpace
    assert bare.shared is not None and bare.orders == (2, 2)
    x = jnp.arange(6.0)
    assert bare.hold(x, None, {}) is x and bare.project(x, {}) is x
    assert type(adapt(luenberger.build(luenberger.Config())[0], 1e-3).measurement) is Observer
    assert type(adapt(spring4.build(spring4.Config())[0], 1e-3).measurement) is Sensor
    assert adapt(brusselator_cstr.build(brusselator_cstr.Config())[0], 1e-3).shared is None  # no shared terms
    plane = aeroplane.build(aeroplane.Config())[0]
    assert adapt(plane, 2e-3).plant.dt == 2e-3 and adapt(plane, 2e-3).orders == (2, 1)
    assert type(adapt(plane, 1e-3).allocation) is Allocated
    assert type(adapt(plane, 1e-3, "force").allocation) is ForceSpace

    @dataclass(frozen=True)
    class HeldTora(tora.Tora):
        def hold(self, x, u, p):
            return x

    assert adapt(HeldTora(), 1e-3).shared is None  # the held state may change what shared reads

    @dataclass(frozen=True)
    class Both(luenberger.LuenbergerOscillator):
        def sensor_init(self, x0, p, dtype):
            return x0

        def measure(self, m, x, p, dt, r_prev, u_prev):
            return m, self.outputs(x, p), x

    with pytest.raises(ValueError, match="both measure and measured"):
        adapt(Both(), 1e-3)
