"""Print the ``kinematics.nominal`` entries of ``configs/caster_cart.yaml``: a circle of radius
``rho`` through the origin, run counter-clockwise with the angular speed growing linearly from rest,
``phi(t) = alpha t^2 / 2`` (speed ``rho alpha t``), heading tangent (6.31): ``qv = phi + pi/2``,
``R = rho (sin phi, 1 - cos phi)``; clamped cubic splines through samples every ``step`` s.

    python scripts/circle_nominal.py [rho alpha t_end step]
"""

import sys

import numpy as np


def main(rho=2.0, alpha=0.02, t_end=32.0, step=0.5):
    t = np.arange(0.0, t_end + 1e-9, step)
    phi = 0.5 * alpha * t * t
    series = {"qv [rad]": phi + np.pi / 2, "R1 [m]": rho * np.sin(phi), "R2 [m]": rho * (1 - np.cos(phi))}
    knots = ", ".join(f"{v:g}" for v in t)
    for name, y in series.items():
        vals = ", ".join(f"{v:.6f}" for v in y)
        print(f"    - {{spline: {{t: [{knots}], y: [{vals}]}}}}   # {name}")


if __name__ == "__main__":
    main(*map(float, sys.argv[1:]))
