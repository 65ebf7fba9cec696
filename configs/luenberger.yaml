# Thesis 5.2: nonlinear oscillator (5.3) q'' = -k q - b q' - c q'^2 + u, k = 100,
# b = 10; only q measured; Luenberger observer (5.10) with L = 24 inside the plant state; linear state
# feedback (5.6)/(5.7) with lambda_1 = -12 (K1 = 44, K2 = 14) = PD kinematics with Lam = 12 on the estimate
# without nominal feed-forward; MIMO RFPT K_c = 1e6, B_c = -1, A_c = 1e-6 fixed (df/dr = 1: deadbeat).
# Choices for what the thesis leaves open: the observer is driven by the applied u; dt = 1 ms Euler;
# nominal: clamped cubic spline (the "third order spline") times a smooth start, tau = 0.3 s; 10 s; start
# at rest at 0 with a zero estimate; adaptivity from 10 cycles. Grid: (c, A_c); the baseline fields are
# the non-adaptive controller.
plant: {name: luenberger, k: 100.0, b: 10.0, c: 3.0, L_obs: 24.0}
controller: {variant: mimo, sigmoid: rational, K_c: 1.0e6, B_c: -1.0, A_c: 1.0e-6, Lam: 12.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0}
kinematics:
  form: pd
  feedforward: false
  nominal:
    - {spline: {t: [0, 1.5, 3, 4.5, 6, 7.5, 9, 10], y: [0.0, 1.0, -0.8, 1.2, -1.0, 0.8, -0.5, 0.0]}, tau: 0.3}
grid:
  c: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0]
  A_c: [3.0e-7, 1.0e-6, 1.5e-6]
traces:
  - {c: 3.0, A_c: 1.0e-6}
  - {c: 6.0, A_c: 1.0e-6}
output: sweeps/luenberger.h5
