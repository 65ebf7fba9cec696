"""One interface suite over every registered closed-loop plant (and the Duffing example).

A plant is tested through its shipped config (``configs/<name>.yaml``; the example through
``examples/duffing.yaml``) on a short run: shapes, finiteness, vmap equals a loop, jit equals
eager, float32 close to float64.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.plants.registry import PLANTS, is_closed_loop
from rfpt_jax.sweep.driver import Grid, sweep_to_arrays
from tests.cl_helpers import REPO, resolved

CONFIGS = [f"configs/{n}.yaml" for n, m in PLANTS.items() if is_closed_loop(m.build(m.Config())[0])]
CONFIGS.append("examples/duffing.yaml")
SLOW_CONFIGS = ["configs/aeroplane_lat.yaml"]  # the second subsystem of a registered plant
SHORT = ("simulation.duration=0.4", "simulation.transient=0.1", "simulation.adapt_on=0.01", "traces=[]")


def test_every_closed_loop_plant_has_a_config():
    assert {"configs/tora.yaml", "configs/vanderpol.yaml"} <= set(CONFIGS)
    for c in CONFIGS + SLOW_CONFIGS:
        assert (REPO / c).exists()


@pytest.fixture(scope="module", params=CONFIGS + [pytest.param(c, marks=pytest.mark.slow) for c in SLOW_CONFIGS])
def res(request):
    return resolved(request.param, *SHORT, "grid={}")


def test_interface_shapes_and_finiteness(res):
    pl, p = res.plant, {k: jnp.asarray(v) for k, v in res.base.items()}
    x = pl.initial_state(p, jnp.float64)
    assert x.shape == (pl.n_x,)
    Y = pl.outputs(x, p)
    assert Y.shape == (pl.n_out, pl.order)
    u = pl.control(x, jnp.ones(pl.n_out), p)
    assert u.shape == (pl.n_u,) and len(pl.input_names) == pl.n_u and len(pl.output_names) == pl.n_out
    xd = pl.dynamics(x, u, p)
    assert xd.shape == (pl.n_x,) and np.all(np.isfinite(xd))
    assert pl.response(x, xd, p).shape == (pl.n_out,)
    assert bool(pl.is_valid(x, p))
    tr = res.problem.trace(res.base)
    assert all(np.all(np.isfinite(np.asarray(v))) for v in tr.values())
    assert tr["u_exerted"].shape == (res.problem.cycles, pl.n_u)


def test_vmap_equals_loop_and_jit_equals_eager(res):
    prob = res.problem
    A = res.base["A_c"] * np.array([0.5, 1.0, 2.0])
    grid = Grid({"A_c": A}, res.base)
    swept = sweep_to_arrays(prob, grid, chunk=4)
    jitted = jax.jit(prob.point)
    compared = 0
    for i, a in enumerate(A):
        one = jitted(dict(res.base, A_c=a, _index=i))  # the flat index keys a plant's noise stream
        chaotic = int(one["regime"]) == 3 and int(swept["regime"][i]) == 3
        if chaotic and getattr(res.plant, "chaotic_startup", None):
            continue  # e.g. twomass's start-up: rounding differences grow like exp(lyapunov t)
        compared += 1
        # a strongly chaotic point (exponent > 10/s; the 2-DoF springs reach 8000/s at switch-on)
        # amplifies the rounding differences of vmap vs a single call like exp(lambda t): loosely
        strong = float(one["lyapunov"]) > 10.0
        rtol = 1e-3 if strong else 1e-9
        for k in ("tracking_rms", "control_rms") + (() if strong else ("A_c_final",)):  # voted A_c: chaotic
            np.testing.assert_allclose(np.asarray(one[k]), swept[k][i], rtol=rtol, atol=1e-12)
    assert compared >= 1 or getattr(res.plant, "chaotic_startup", None)
    with jax.disable_jit():
        short = type(prob)(**{**prob.__dict__, "cycles": 8, "transient": 4})
        eager = short.point(res.base)
    jit_short = jax.jit(short.point)(res.base)
    for k in ("tracking_rms", "control_rms", "lyapunov"):
        np.testing.assert_allclose(np.asarray(eager[k]), np.asarray(jit_short[k]), rtol=1e-9, atol=1e-12)


SHARED = [n for n, m in PLANTS.items() if hasattr(m.build(m.Config())[0], "shared")]


@pytest.mark.parametrize("name", SHARED)
def test_shared_terms_are_what_dynamics_computes_itself(name):
    """A plant's optional ``shared(x, p)`` terms (evaluated once per cycle by the engine) give
    the same ``x'`` as the dynamics evaluating them itself, on random states and inputs."""
    m = PLANTS[name]
    pl, base = m.build(m.Config())
    p = {k: jnp.asarray(v) for k, v in base.items()}
    rng = np.random.default_rng(0)
    x0 = pl.initial_state(p, jnp.float64)
    for _ in range(5):
        x = x0 + 0.3 * jnp.asarray(rng.standard_normal(pl.n_x))
        u = jnp.asarray(rng.standard_normal(pl.n_u)) * 10.0
        np.testing.assert_allclose(
            pl.dynamics(x, u, p, shared=pl.shared(x, p)), pl.dynamics(x, u, p), rtol=1e-14, atol=1e-14
        )


def test_float32_close_to_float64(res):
    prob = res.problem
    why = getattr(res.plant, "float64_only", None) or getattr(res.plant, "chaotic_startup", None)
    if why:  # e.g. 4th derivatives from 1 ms samples (eps32 / dt^4), or chaotic short runs
        pytest.skip(why)
    p64 = {k: np.float64(v) for k, v in res.base.items()}
    p32 = {k: np.float32(v) for k, v in res.base.items()}
    o64, o32 = jax.jit(prob.point)(p64), jax.jit(prob.point)(p32)
    assert o32["tracking_rms"].dtype == jnp.float32
    for k in ("tracking_rms", "control_rms"):
        np.testing.assert_allclose(np.asarray(o32[k]), np.asarray(o64[k]), rtol=2e-2, atol=1e-6)
