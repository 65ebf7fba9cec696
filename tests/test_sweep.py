"""Sweep engine: vmap equals a loop, NumPy reference, float32 agreement, no recompilation."""

import jax
import numpy as np

from rfpt_jax.analysis.classify import Regime
from rfpt_jax.config.schema import parse_config
from rfpt_jax.sweep.driver import Grid, compiled_programs, sweep_to_arrays
from tests.helpers import THESIS_41, deep_update, sweep

GRID = {"A_c": {"logspace": [-2, 0.5, 23]}, "K_c": [-12.0, -8.0, -6.0]}


def test_vmap_equals_python_loop():
    raw = deep_update(THESIS_41, {"grid": GRID, "run": {"chunk": 16}})
    resolved, res = sweep(raw)
    problem = resolved.problem
    point = jax.jit(problem.point)
    A = np.logspace(-2, 0.5, 23)
    for i in range(0, 23, 3):
        for j, K in enumerate([-12.0, -8.0, -6.0]):
            p = dict(resolved.base, A_c=A[i], K_c=K)
            one = point(p)
            assert int(one["regime"]) == res["regime"][i, j]
            if res["regime"][i, j] != Regime.CHAOTIC:  # chaotic orbits separate at the last bit
                np.testing.assert_allclose(float(one["r_final"]), res["r_final"][i, j], rtol=1e-12)
                np.testing.assert_allclose(float(one["lyapunov"]), res["lyapunov"][i, j], rtol=1e-9)


def numpy_siso_reference(A, K, steps, r0=-10.0, a=1.0, b=1.0, r_nom=5.0, Lam=0.9, B=1.0):
    r = np.full(np.shape(A), r0, float)
    out = []
    for _ in range(steps):
        f = a * r + b
        h = f - (r_nom + Lam * (r_nom - f))
        x = A * h
        r = (r + K) * (1 + B * x / (1 + np.abs(x))) - K
        out.append(r.copy())
    return np.array(out)


def test_agrees_with_plain_numpy_iteration():
    """The stored tail equals a plain NumPy implementation of (2.1) on converging and periodic points."""
    A = np.array([0.05, 0.2, 0.4, 0.6])
    raw = deep_update(THESIS_41, {"run": {"steps": 300, "tail": 300, "store_tail": True}, "grid": {"A_c": A.tolist()}})
    _, res = sweep(raw)
    ref = numpy_siso_reference(A, -6.0, 300)
    np.testing.assert_allclose(res["tail"][..., 0], ref.T.astype(np.float32), rtol=1e-6, atol=1e-6)


def test_float32_agrees_with_float64_on_convergent_points():
    raw = deep_update(THESIS_41, {"grid": GRID})
    _, r64 = sweep(raw)
    _, r32 = sweep(deep_update(raw, {"run": {"dtype": "float32"}}), dtype=np.float32)
    A, K = np.meshgrid(np.logspace(-2, 0.5, 23), [-12.0, -8.0, -6.0], indexing="ij")
    g = 1 + (4 + K) * A * 1.9  # G'(r*): stay away from the deadbeat point g = 0
    conv = np.isin(r64["regime"], [Regime.MONOTONE, Regime.PRECURSOR]) & (np.abs(g) > 0.05)
    assert conv.sum() > 20
    np.testing.assert_array_equal(r32["regime"][conv], r64["regime"][conv])
    np.testing.assert_allclose(r32["r_final"][conv], r64["r_final"][conv], rtol=1e-5)
    assert r32["r_final"].dtype == np.float32


def test_new_parameter_values_do_not_recompile():
    resolved = parse_config(deep_update(THESIS_41, {"grid": GRID, "run": {"chunk": 32}}))
    problem = resolved.problem
    fn = compiled_programs(problem, len(jax.devices())).finish
    before = fn._cache_size()
    sweep_to_arrays(problem, Grid(resolved.axes, resolved.base), chunk=32)
    after_first = fn._cache_size()
    other = Grid({"A_c": np.linspace(0.1, 0.3, 40), "Lam": [0.5, 0.9]}, dict(resolved.base, K_c=-9.0))
    sweep_to_arrays(problem, other, chunk=32)
    assert fn._cache_size() == after_first <= before + 1


def test_summary_rates_only_a_measurable_computation():
    from pathlib import Path

    from rfpt_jax.sweep.runner import SweepSummary

    summary = SweepSummary(Path("x.h5"), 564, (141, 4), ("A_c", "K_c"), 4.56, 4000, 2, compile_seconds=4.60)
    assert "(compiling 4.56 s; computing under 0.01 s)" in summary.text()
    summary.compile_seconds = 2.56  # 2 s of computation: 282 points/s
    assert "(compiling 2.56 s; computing 282 points/s, 1.13e+06 steps/s)" in summary.text()


def test_chunking_does_not_change_results():
    raw = deep_update(THESIS_41, {"grid": GRID})
    _, a = sweep(deep_update(raw, {"run": {"chunk": 7}}))
    _, b = sweep(deep_update(raw, {"run": {"chunk": 4096}}))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_early_exit_is_bit_identical_and_exits():
    """Early exit skips settled transients without changing any result."""
    raw = deep_update(
        THESIS_41,
        {"grid": {"A_c": {"logspace": [-2, 1, 40]}, "K_c": [-12.0, -6.0], "r0": [-10.0, 7.0]}, "run": {"chunk": 16}},
    )
    _, on = sweep(raw)
    _, off = sweep(deep_update(raw, {"run": {"early_exit": False}}))
    for k in on:
        np.testing.assert_array_equal(on[k], off[k], err_msg=k)


def test_early_exit_stops_settled_orbits():
    import jax.numpy as jnp

    from rfpt_jax.engine.orbit import rollout

    converging = rollout(lambda x: 0.5 * x + 1.0, jnp.array([0.0]), steps=4000, tail=100)
    assert int(converging.final.n) < 500  # settled after a few blocks, not 4000 steps
    chaotic = rollout(lambda x: 4.0 * x * (1 - x), jnp.array([0.3]), steps=4000, tail=100)
    assert int(chaotic.final.n) == 4000


def _chunk_with_segments(problem, grid, monkeypatch, first: int, seconds: float) -> dict:
    """One chunk of ``grid`` through the driver with the given segment sizing."""
    from rfpt_jax.sweep import driver

    monkeypatch.setattr(driver, "FIRST_SEGMENT", first)
    out = {}
    driver.run_chunks(
        problem,
        grid,
        chunk=grid.size,
        dtype=np.float64,
        n_devices=len(jax.devices()),
        on_chunk=lambda i, a, b, r: out.update(r),
        segment_seconds=seconds,
    )
    return out


def test_skipping_diverged_points_and_shared_baselines_change_no_bit(monkeypatch):
    """A closed loop skips micro-batches whose points have all diverged (a frozen point's state
    no longer changes), after the driver moves the diverged points together (at each phase start
    and between segments), and runs the non-adaptive baseline once per set of points that read
    the same parameters (here one per Lam: the baseline reads no controller or tuning
    parameter): TORA over a grid where half the points diverge (the wrong-sign corners) gives
    bit-identical results to its per-point phases, which skip, move and share nothing; the moves
    did leave whole micro-batches to skip."""
    import dataclasses

    from rfpt_jax.engine.stages import Stages
    from rfpt_jax.sweep import driver
    from tests.cl_helpers import resolved

    plan = resolved("configs/tora.yaml", "simulation.duration=1.5", "simulation.transient=0.5")
    grid = Grid(dict(plan.axes, Lam=[10.0, 20.0]), plan.base)  # 528 points
    problem = dataclasses.replace(plan.problem, micro_batch=128)  # 3 micro-batches per device
    stages = problem.stages
    per_point_phases = Stages(
        stages.begin, tuple(dataclasses.replace(ph, batch_advance=None) for ph in stages.phases), stages.finish
    )

    class PerPoint:
        stages, micro_batch = per_point_phases, problem.micro_batch

    skippable = []  # after each move decision: calls whose points are all done
    gather = driver._Layout.gather

    def spy(self, states, params, done, order):
        out = gather(self, states, params, done, order)
        skippable.append(self.calls - len(out[2]))
        return out

    monkeypatch.setattr(driver._Layout, "gather", spy)
    shared = []
    runs = driver._shared_runs
    monkeypatch.setattr(driver, "_shared_runs", lambda phase, params: shared.append(runs(phase, params)) or shared[-1])
    skipped = _chunk_with_segments(problem, grid, monkeypatch, 2**16, 1e9)
    reference = _chunk_with_segments(PerPoint(), grid, monkeypatch, 2**16, 1e9)
    assert 0.5 <= np.mean(skipped["diverged_at"] >= 0) < 0.9
    for k, v in skipped.items():
        assert v.tobytes() == reference[k].tobytes(), k
    assert max(skippable) >= 1
    assert len(shared) == 1 and len(np.unique(shared[0])) == 2


def test_segments_never_change_a_result(monkeypatch):
    """A chunk rolled in many short host-driven segments (down to one block, with the early stop
    of settled chunks) or in one gives bit-identical results: open loop with noise and early
    exit, and a closed loop with its three phases (adaptive transient, tangent window, baseline)."""
    from tests.cl_helpers import resolved

    raw = deep_update(
        THESIS_41,
        {
            "plant": {"noise": 0.0},
            "grid": {"A_c": {"logspace": [-2, 1, 40]}, "K_c": [-12.0, -6.0], "noise": [0.0, 1e-6]},
        },
    )
    affine = parse_config(raw)
    vdp = resolved("configs/vanderpol.yaml", "simulation.duration=0.3", "simulation.transient=0.1")
    for plan in (affine, vdp):
        grid = Grid(plan.axes, plan.base)
        one = _chunk_with_segments(plan.problem, grid, monkeypatch, first=2**40, seconds=1e9)
        many = _chunk_with_segments(plan.problem, grid, monkeypatch, first=1, seconds=1e-9)
        assert one.keys() == many.keys()
        for k in one:
            assert one[k].tobytes() == many[k].tobytes(), k
    assert plan.problem.stages.phases[0].blocks > 0 and plan.problem.stages.phases[1].blocks > 0


def test_field_specs_match_the_whole_point():
    """The result fields found from ``begin`` and ``finish`` alone are those of tracing the whole
    point (open loop, and a closed loop with its three phases)."""
    from rfpt_jax.sweep.driver import INDEX, field_specs
    from tests.cl_helpers import resolved

    for plan in (parse_config(deep_update(THESIS_41, {"grid": GRID})), resolved("configs/tora.yaml")):
        params = {k: jax.ShapeDtypeStruct((), np.float64) for k in plan.base if k != INDEX}
        params[INDEX] = jax.ShapeDtypeStruct((), np.int64)
        whole = jax.eval_shape(plan.problem.point, params)
        specs = field_specs(plan.problem, plan.base, np.float64)
        assert {k: (s.dtype, s.trailing) for k, s in specs.items()} == {
            k: (str(v.dtype), tuple(v.shape)) for k, v in whole.items()
        }
        assert plan.problem.stages is not None


def test_batched_phases_equal_the_per_point_phases(monkeypatch):
    """A closed loop's phases run on whole (micro-)batches (the cycle loop over a ``vmap`` of the
    cycle): bit-identical to ``vmap`` of the per-point phases, with and without micro-batches
    (3 micro-batches of 4 points per device); without them also to ``vmap`` of the point."""
    import dataclasses

    from rfpt_jax.engine.stages import Stages
    from tests.cl_helpers import resolved

    plan = resolved("configs/vanderpol.yaml", "simulation.duration=0.3", "simulation.transient=0.1")
    grid = Grid({"A_c": np.logspace(-3, 0, 12), "Lam": [2.0, 4.0]}, plan.base)
    stages = plan.problem.stages
    assert all(ph.batch_advance is not None for ph in stages.phases)
    per_point_phases = Stages(
        stages.begin, tuple(dataclasses.replace(ph, batch_advance=None) for ph in stages.phases), stages.finish
    )
    point = jax.jit(jax.vmap(plan.problem.point))(grid.params(0, grid.size, np.float64))

    class PerPoint:  # the same problem, its phases per point only
        def __init__(self, micro):
            self.stages, self.micro_batch = per_point_phases, micro

    for micro in (None, 4):
        batched = _chunk_with_segments(
            dataclasses.replace(plan.problem, micro_batch=micro), grid, monkeypatch, 2**40, 1e9
        )
        per_point = _chunk_with_segments(PerPoint(micro), grid, monkeypatch, 2**40, 1e9)
        for k, v in batched.items():
            assert v.tobytes() == per_point[k].tobytes(), (micro, k)
            if micro is None:
                assert v.tobytes() == np.asarray(point[k]).tobytes(), k
