"""The runner of ``curves:`` requests (:mod:`rfpt_jax.sweep.curves`): what engine calls each
request becomes, with a fake engine and a fake map (the real engine: tests/test_curves_cli.py)."""

import numpy as np
import yaml

from rfpt_jax.bifurcation.types import Cascade, ContinuedCurve, SpecialPoint
from rfpt_jax.config.schema import parse_config
from rfpt_jax.sweep.curves import Engine, compute_curves, settle
from tests.test_cli import TINY


def _curve(along, special=(), period=1):
    n = 3
    return ContinuedCurve(
        type="fixed_points",
        period=period,
        along=tuple(along),
        params={a: np.linspace(0, 1, n) for a in along},
        x=np.zeros((n, 1)),
        multipliers=np.zeros((n, 1), complex),
        stable=np.ones(n, bool),
        ends=("bounds", "max_steps"),
        special=tuple(special),
    )


def _point(label, A_c):
    return SpecialPoint(label, 1, {"A_c": A_c, "K_c": -6.0}, np.zeros(1), np.array([-1.0 + 0j]))


class Calls:
    """A fake engine recording its calls; the branch holds flips at A_c = 0.3 and 0.9."""

    def __init__(self):
        self.calls = []

    def engine(self):
        def branch(F, x0, params, along, bounds, period, settings):
            self.calls.append(("branch", along, dict(bounds), period, tuple(x0)))
            return (_curve([along], [_point("PD", 0.9), _point("LP", 0.5), _point("PD", 0.3)]),)

        def cascade(F, x0, params, along, bounds, period, depth, settings):
            self.calls.append(("cascade", along, depth))
            return Cascade(along, np.array([0.5]), np.array([]), float("nan"), (_curve([along]),))

        def curve(F, x0, params, kind, along, bounds, period, settings):
            self.calls.append(("curve", kind, params["A_c"], along, dict(bounds)))
            return (_curve(along),)

        return Engine(branch, cascade, curve)


CURVES = """\
curves:
  - {type: fixed_points, along: A_c, from: {x: [4.0]}, bounds: {A_c: [0.01, 3.0]}}
  - {type: cascade, along: A_c, depth: 3, from: {x: [4.0]}, bounds: {A_c: [0.01, 3.0]}}
  - {type: PD, along: [A_c, K_c], from: {A_c: 0.8, x: [4.0]}, bounds: {A_c: [0.01, 3.0], K_c: [-20, -2]}}
  - {type: NS, along: [A_c, K_c], from: {x: [4.0]}, bounds: {A_c: [0.01, 3.0], K_c: [-20, -2]}}
"""


def test_each_request_becomes_its_engine_calls():
    plan = parse_config(yaml.safe_load(TINY + CURVES))
    fake = Calls()
    made = compute_curves(plan, skip=[1], engine=fake.engine())
    assert [r.request for r in made] == [0, 2, 3]
    assert all(c.request == r.request for r in made for c in r.curves)
    A = {"A_c": (0.01, 3.0)}
    assert fake.calls == [
        ("branch", "A_c", A, 1, (4.0,)),
        ("curve", "PD", 0.8, ("A_c", "K_c"), {"A_c": (0.01, 3.0), "K_c": (-20.0, -2.0)}),  # from: A_c = 0.8
        ("curve", "NS", 0.2, ("A_c", "K_c"), {"A_c": (0.01, 3.0), "K_c": (-20.0, -2.0)}),  # the config's A_c
    ]
    cascade = compute_curves(plan, skip=[0, 2, 3], engine=fake.engine())[0]
    assert fake.calls[-1] == ("cascade", "A_c", 3) and cascade.cascades[0].request == 1


def test_start_state_is_the_attractor_reached():
    """The affine 4.1 map at A_c = 0.2 converges to r* = 4 (thesis 4.1) from r0 = -10."""
    plan = parse_config(yaml.safe_load(TINY))
    assert abs(settle(plan.problem, plan.base, 400)[0] - 4.0) < 1e-12
