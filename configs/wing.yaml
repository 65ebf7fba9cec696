# Thesis 6.1.1: aeroelastic wing section (plunge h, pitch alpha, flap beta),
# exact (6.1) with the corrected parameters (k_a = 25.55 - 103.19 alpha + 543.24 alpha^2,
# I_b = 1e-5, c_bs = 4.182e-4: the printed values give a servo with a 3e-4 rad/s eigenfrequency),
# U = 14.1 m/s (the linearised open loop flutters there). Only beta, beta', beta'' are used: the
# controller model is the flap row of (6.2).
# This config: RFPT-based MRAC with the reference model I_ref = 2 I_b, c_ref = 1.1 c_bs, k_ref = k_bs,
# PID kinematic block (d/dt + Lam)^3 Int e = 0 with Lam = 15/s ("tau = 15 [1/s]"), B = 1, K = 1e3,
# A = 2.5e-4 (printed 2.5e4: A K ~ 1e7 saturates the sigmoid at once). With df/dr = 2
# (reference inertia twice the true one) B = 1, K = +1e3 is repulsive (2.2): we flip K_c to -1e3
# (G'(r*) ~ 1 - 2.5e-4 1e3 2 = 0.5). configs/wing_pi.yaml: the plain RFPT and the PI blocks.
# Choices for what the thesis leaves open: map (2.1) (siso), 1 ms Euler, adaptivity from 10 ms, the
# nominal (two sines, 0.1 and 0.05 rad, smooth start), rest at 0 with a small pitch disturbance
# alpha(0) = 0.02 rad (it excites the coupled degrees of freedom), 10 s.
plant: {name: wing, U: 14.1, I_b_ratio: 2.0, c_ratio: 1.1, k_ratio: 1.0, q0: [0.0, 0.02, 0.0]}
controller: {variant: siso, sigmoid: rational, K_c: -1.0e3, B_c: 1.0, A_c: 2.5e-4, Lam: 15.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 0.1, omega: 3.0}, {amplitude: 0.05, omega: 7.0, phase: 1.0}], tau: 0.3}   # beta [rad]
grid:
  A_c: [1.0e-5, 2.5e-5, 5.0e-5, 1.0e-4, 2.5e-4, 5.0e-4, 1.0e-3, 2.0e-3]
  U: [10.0, 14.1]
traces:
  - {A_c: 2.5e-4, U: 14.1}
output: sweeps/wing.h5
