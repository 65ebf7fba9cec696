"""Small aeroplane, linearised (thesis 6.1.2): the column-block reading of
A_long, exact inverse = prescribed error dynamics for the mixed orders of (6.3), the adaptive
longitudinal error an order of magnitude smaller, precursor episodes of the lateral A_c tuning."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rfpt_jax.config.schema import ConfigError
from rfpt_jax.plants import aeroplane
from tests.cl_helpers import resolved, trace
from tests.plant_checks import check_perfect_model

LONG, LAT = "configs/aeroplane.yaml", "configs/aeroplane_lat.yaml"
NO_GRID = ("traces=[]", "grid={}")

# the column-block reading of the printed matrix, entered independently of the module's reading
CATALOG_A_LONG = np.array(
    [
        [-0.2197, 0.6002, -1.4882, -9.7967, -0.0001, 0.0108],
        [-0.5820, -4.1204, 22.4024, -0.6461, 0.0009, 0.0000],
        [0.4823, -4.5284, -4.7512, 0.0000, 0.0000, -0.0084],
        [0, 0, 1.0000, 0, 0, 0],
        [0.0658, -0.9978, 0, 22.9997, 0, 0],
        [32.1012, 2.1170, 0, 0, -0.0295, -2.7813],
    ]
)


def _sorted(ev):
    return np.array(sorted(ev, key=lambda z: (round(z.real, 3), z.imag)))


def test_column_block_reading_and_open_loop_modes():
    A = aeroplane.longitudinal_matrix()
    np.testing.assert_allclose(A, CATALOG_A_LONG, atol=0)
    ev = np.linalg.eigvals(A)
    want = [-4.43 - 10.1j, -4.43 + 10.1j, -2.90, -0.055 - 0.57j, -0.055 + 0.57j, 0.0]
    np.testing.assert_allclose(_sorted(ev), _sorted(np.array(want)), atol=0.01)
    assert np.linalg.eigvals(np.reshape(aeroplane.A_LONG_PRINTED, (6, 6))).real.max() > 8.0  # literal: unstable
    # structure: theta' = q, h' = sin u - cos w + Va theta, g ~ 9.82, throttle on Omega' only
    assert A[3].tolist() == [0, 0, 1, 0, 0, 0]
    assert np.hypot(A[4, 0], A[4, 1]) == pytest.approx(1.0, abs=1e-3) and A[4, 3] == pytest.approx(23.0, abs=0.01)
    assert np.hypot(A[0, 3], A[1, 3]) == pytest.approx(9.818, abs=0.01)
    B = np.asarray(aeroplane.B_LONG)
    assert np.flatnonzero(B[:, 1]).tolist() == [5] and A[1, 5] == 0 and A[0, 5] != 0  # w' free of Omega, u' not
    ev_lat = np.linalg.eigvals(np.asarray(aeroplane.A_LAT))
    want_lat = [-19.73, -1.32 - 5.60j, -1.32 + 5.60j, 0.061, 0.0]
    np.testing.assert_allclose(_sorted(ev_lat), _sorted(np.array(want_lat)), atol=0.01)


@pytest.fixture(scope="module")
def long_short():
    return resolved(LONG, "simulation.duration=8.0", "simulation.transient=2.0", *NO_GRID)


def test_model_slopes_and_realized_response(long_short):
    """With ``A^ = 0.8 A``, ``B^ = 0.8 B``: ``df_w/dr_w = 1.25``, ``df_u/dr_u = 1/0.64`` (the throttle
    enters through ``A_16 B_62``); the realized ``u''`` is the change of ``u'`` over the cycle."""
    prob = long_short.problem()
    pl, p = prob.plant, {k: jnp.asarray(v) for k, v in long_short.base.items()}
    x = jnp.asarray([0.3, -0.2, 0.05, 0.02, 1.0, 5.0, 0.01, 0.02, 0.0])

    def realized(r):
        u = pl.control(x, r, p)
        xh = pl.hold(x, u, p)
        return pl.response(xh, pl.dynamics(xh, u, p), p)

    J = np.asarray(jax.jit(jax.jacfwd(realized))(jnp.array([0.1, -0.2])))
    assert J[0, 0] == pytest.approx(1 / 0.64, rel=1e-9) and J[1, 1] == pytest.approx(1.25, rel=1e-9)
    assert J[1, 0] == pytest.approx(0.0, abs=1e-12)
    # linearised map (2.3), A_c = 1e-7, K_c = -1e6: G' = 1 - A |K| df/dr, dominant 1 - 0.1 * 1.25 (monotone)
    slopes = 1 - 1e-7 * 1e6 * np.linalg.eigvals(J)
    assert np.sort(slopes.real) == pytest.approx([0.84375, 0.875])
    # one Euler cycle: (u'(t+dt) - u'(t)) / dt with the new elevator held = the response
    u = pl.control(x, jnp.array([0.1, -0.2]), p)
    xh = pl.hold(x, u, p)
    x1 = xh + prob.dt * pl.dynamics(xh, u, p)
    dudt = (pl.outputs(x1, p)[0, 1] - pl.outputs(x, p)[0, 1]) / prob.dt
    assert float(dudt) == pytest.approx(float(jax.jit(realized)(jnp.array([0.1, -0.2]))[0]), rel=1e-9)


@pytest.mark.parametrize(
    "config,x0",
    [(LONG, "[0.3,-0.2,0.0,0.0,0.0,0.0]"), pytest.param(LAT, "[0.2,0.0,-0.02,0.0,0.0]", marks=pytest.mark.slow)],
)
def test_perfect_model_realizes_the_mixed_order_prescription(config, x0):
    """Exact model, no disturbance: ``f = r`` and the errors follow (6.3) per output, ``u``:
    ``(Lam + d/dt)^3 Int e = 0``, ``w`` (``v``, ``r``): ``(Lam + d/dt)^2 Int e = 0``."""
    r = resolved(
        config,
        "plant.A_ratio=1.0",
        "plant.B_ratio=1.0",
        "plant.d_gain=0.0",
        f"plant.x0={x0}",
        "tuning={rule: fixed}",
        "simulation.duration=1.0",
        "simulation.transient=0.5",
        *NO_GRID,
    )
    prob = r.problem()
    assert prob._ns() == ((3, 2) if config == LONG else (2, 2))
    # A_c |K_c| = 1: the deadbeat deformation (r_n = r_Des_n), so the adaptive run follows (6.3) too
    check_perfect_model(prob, dict(r.base, A_c=1.0 / abs(r.base["K_c"])), t_end=1.0, rel=0.02)


def test_adaptive_longitudinal_error_an_order_of_magnitude_smaller(long_short):
    """6.1.2.3: "the longitudinal tracking error decreased more than an order of magnitude"; Fig
    6.19: desired ~ realized ``u''``, the deformed value differs considerably."""
    tr = trace(long_short)
    assert not tr["frozen"].any()
    late = tr["t"] > 2.0
    rms = lambda y: np.sqrt(np.mean((tr["y_nominal"] - y)[late] ** 2, axis=0))  # noqa: E731
    ratio = rms(tr["y_baseline"]) / rms(tr["y"])
    assert np.all(ratio > 10), ratio  # measured (8 s): u 66x, w 130x
    gap_fr = np.abs(tr["f"][late, 0] - tr["r_des"][late, 0]).mean()
    gap_rd = np.abs(tr["r"][late, 0] - tr["r_des"][late, 0]).mean()
    assert gap_fr * 10 < gap_rd, (gap_fr, gap_rd)


def test_lateral_precursor_oscillations_coincide_with_fast_decreases_of_A_c():
    """Fig 6.21: with (4.5) A_c climbs to the edge of alternating deformation (1/(1.25 |K_c|) =
    1.6e-5 .. 3.2e-5), the control alternates there and A_c drops at c_v times the climbing rate."""
    r = resolved(LAT, "simulation.duration=42.0", *NO_GRID)
    tr = trace(r)
    A, u = tr["A_c"], tr["u_exerted"]
    du = np.diff(u, axis=0)
    F = np.sum(du[1:] * du[:-1], axis=1)  # (4.5) observer on the exerted control, cycle n + 2
    dA = np.diff(A)[1:]
    alternating, falling = F < 0, dA < 0
    n = np.arange(len(falling))
    after_start = n > 100  # the switch-on transient of the first cycles
    assert alternating[after_start].sum() > 100
    # every alternation is followed within 0.3 s (the lag of the forgetting integral) by a fall of A_c
    c = np.concatenate([[0], np.cumsum(falling)])
    assert np.all((c[np.minimum(n + 300, len(n))] - c[n] > 0)[alternating & after_start])
    # the falls are separate episodes, each starting at the divergence edge right after the
    # alternation set in, short (the memory of beta = 0.995), at c_v = 10 times the climbing rate
    edges = np.diff(np.concatenate([[0], falling.astype(int), [0]]))
    episodes = [(s, e) for s, e in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)) if s > 100]
    assert len(episodes) >= 2, episodes  # measured: at 22.5 s and 39.3 s
    for s, e in episodes:
        assert alternating[max(s - 300, 0) : s + 1].any() and e - s < 2500
        assert A[s + 1] > 3.0e-5 and A[e] < 0.7 * A[s + 1]  # from ~3.2e-5 (G' ~ -1) down by > 30 %
    assert -dA.min() == pytest.approx(10 * dA.max(), rel=1e-6)
    late = tr["t"] > 2.0
    rms = lambda y: np.sqrt(np.mean((tr["y_nominal"] - y)[late] ** 2, axis=0))  # noqa: E731
    assert np.all(rms(tr["y"]) * 10 < rms(tr["y_baseline"]))  # measured ~1000x


def test_per_output_order_validation_names_the_field():
    with pytest.raises(ConfigError, match=r"kinematics\.order: .*1\.\.2"):
        resolved(LONG, "kinematics.order=[3, 3]", *NO_GRID)
    r = resolved(LONG, "kinematics.order=[3, 2]", *NO_GRID)
    assert r.problem()._ns() == (3, 2)
    with pytest.raises(ConfigError, match=r"kinematics\.gains"):
        resolved(LONG, "kinematics.gains=[1.0, 2.0, 3.0]", *NO_GRID)
