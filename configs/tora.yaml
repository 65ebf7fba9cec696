# Thesis 4.1.1 / 5.1.3: TORA-like 2-DoF underactuated plant, RFPT-based MRAC with the
# reference model (4.4) as the inverse model, MIMO RFPT (2.3), PID kinematic block with Lam = 10/s,
# dt = 1 ms, A_c tuned by the precursor rule (4.5) with the thesis constants.
# Choices for what the thesis leaves open:
# * g = 9.81; the exact plant is the full (4.1) with Q3 = 0; Euler, one step per 1 ms cycle.
# * deformation in acceleration space (simulation.space: response); adaptivity on at t = 0.2 s (5.1.3).
# * nominal: "converging from zero to a third order spline": clamped cubic splines through the knots
#   below (q2 [rad], q3 [m]; |q3| < 0.4 keeps |sin q1| = 1.25 |q3| < 0.5), times a smooth start, tau = 0.5 s.
# * (4.5): A_c' is a rate (A_c += dt A_c' per cycle); the increase branch is bounded by A_c_max.
#   The printed A_c_max = 10 A_c_ini = 1e-6 leaves the deformation far too slow (A_c |K_c| df/dr ~ 0.01
#   per cycle): the loop then diverges within ~3 s. We raise the cap (A_c_max_ratio = 1e4) so that (4.5)
#   itself finds the edge of precursor oscillations (A_c ~ 1.4e-4), which is the behaviour the thesis
#   describes (precursor episodes with negative forgetting integral, fast decrease of A_c).
# Grid: A_c (the initial value for the tuned runs), v_plus = 0 (fixed A_c) or the thesis 1e-4 (tuned),
# Lam, and both sign settings; the K_c B_c > 0 corners are the wrong-sign controllers (they diverge).
plant: {name: tora, m: 20.0, M: 30.0, L: 2.0, Theta: 20.0, g: 9.81, m_ref: 15.0, M_ref: 25.0, Theta_ref: 16.0}
controller: {variant: mimo, sigmoid: rational, K_c: -1.0e4, B_c: 1.0, A_c: 1.0e-7, Lam: 10.0}
simulation: {dt: 0.001, duration: 15.0, substeps: 1, integrator: euler, adapt_on: 0.2, transient: 1.0}
kinematics:
  form: pid
  nominal:
    - {spline: {t: [0, 2, 4, 6, 8, 10, 12, 14], y: [0.0, 1.0, -0.5, 0.8, 0.2, 0.5, -0.3, 0.0]}, tau: 0.5}   # q2 [rad]
    - {spline: {t: [0, 2, 4, 6, 8, 10, 12, 14], y: [0.0, 0.3, -0.2, 0.25, -0.1, 0.1, -0.2, 0.0]}, tau: 0.5}  # q3 [m]
tuning: {rule: precursor, v_plus: 1.0e-4, c_v: 3.0, F_thr: 1.0e-4, beta: 0.1, A_c_max_ratio: 1.0e4, A_c_min_ratio: 0.1}
grid:
  A_c: {logspace: [-7, -3, 33]}
  v_plus: [0.0, 1.0e-4]
  Lam: [5.0, 10.0, 15.0, 20.0]
  K_c: [-1.0e4, 1.0e4]
  B_c: [1.0, -1.0]
traces:
  - {A_c: 1.0e-7, v_plus: 1.0e-4, Lam: 10.0, K_c: -1.0e4, B_c: 1.0}   # thesis 4.1.1.2
  - {A_c: 1.0e-7, v_plus: 1.0e-4, Lam: 10.0, K_c: 1.0e4, B_c: -1.0}   # thesis 4.1.1.3 / 5.1.3
  - {A_c: 3.0e-4, v_plus: 0.0, Lam: 10.0, K_c: -1.0e4, B_c: 1.0}      # fixed, too large A_c
output: sweeps/tora.h5
