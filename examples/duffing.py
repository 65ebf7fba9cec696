"""A plant outside the package: a hardening Duffing oscillator controlled through a deliberately
wrong (linear, too light, too stiff) model.

Exact:        m q'' + c q' + k q + k3 q^3 = F
Approximate:  m_hat q'' + c_hat q' + k_hat q = F   (no cubic term)

Run it with ``rfpt-sweep examples/duffing.yaml``: the config names this file with
``plant: {module: ./duffing.py, ...}`` (resolved against the config's directory). Every float
field of ``Config`` is a parameter (a grid axis); ``build_mechanical`` passes their names to the plant.
From Python::

    import rfpt_jax as rj

    plan = rj.load_config("examples/duffing.yaml")
    result = rj.sweep_in_memory(plan)
"""

from dataclasses import dataclass

from pydantic import Field

import rfpt_jax as rj


class Config(rj.MechanicalConfig):
    N_Q = 1
    m: float = Field(2.0, gt=0)
    c: float = Field(0.5, ge=0)
    k: float = 1.0
    k3: float = 5.0
    m_hat: float = Field(0.6, gt=0)
    c_hat: float = 0.0
    k_hat: float = 4.0


@dataclass(frozen=True)
class Duffing(rj.MechanicalPlant):
    q0: tuple = (0.0,)
    qd0: tuple = (0.0,)

    n_q = 1
    controlled = (0,)
    coordinate_names = ("q",)
    input_names = ("F",)

    def accelerations(self, q, qd, u, p):
        return (u - p["c"] * qd - p["k"] * q - p["k3"] * q**3) / p["m"]

    def inverse_model(self, q, qd, r, p):
        return p["m_hat"] * r + p["c_hat"] * qd + p["k_hat"] * q


def build(cfg: Config):
    return rj.build_mechanical(Duffing, cfg)
