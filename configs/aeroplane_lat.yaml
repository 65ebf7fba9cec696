# Thesis 6.1.2: small aeroplane, linearised lateral subsystem
# x = (v, p, r, phi, psi), inputs aileron and rudder (A_lat as printed: eigenvalues -19.7,
# -1.32 +- 5.60i, +0.061, 0). Controlled v, r (responses v', r'), (6.3): (Lam + d/dt)^2 Int e = 0,
# Lam = 12/s. Case 1 (6.1.2.3): model 0.8 A, 0.8 B, MIMO RFPT (2.3) with B_c = 1, K_c = -5e4 and A_c
# tuned; "the smaller components multiplied by 50": the map deforms (v', 50 r') (plant.scale).
# Tuning: the precursor rule (4.5) on the exerted (aileron, rudder); the thesis gives neither the rule
# nor its constants here. Ours: A_c_ini = 1e-5, v_plus = 1e-6 /s, c_v = 10 (fast decrease),
# F_thr = 0 (increase while the control does not alternate), beta = 0.995 (a 0.2 s memory),
# A_c in [0.1, 10] A_c_ini. With df/dr = 1.25 the deformation alternates beyond
# A_c = 1/(1.25 |K_c|) = 1.6e-5 and diverges beyond 3.2e-5: A_c climbs, precursor oscillations
# appear near 3.2e-5 and A_c drops fast (Fig 6.21). No disturbance acts on this subsystem (thesis).
# Choices for what the thesis leaves open: 1 ms Euler; nominals below; adaptivity from 10 ms; 100 s.
plant: {name: aeroplane, subsystem: lateral, A_ratio: 0.8, B_ratio: 0.8, scale: [1.0, 50.0]}
controller: {variant: mimo, sigmoid: rational, K_c: -5.0e4, B_c: 1.0, A_c: 1.0e-5, Lam: 12.0}
simulation: {dt: 0.001, duration: 100.0, adapt_on: 0.01, transient: 2.0}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 0.5, omega: 0.3}, {amplitude: 0.2, omega: 0.8, phase: 1.0}], tau: 1.0}   # v [m/s]
    - {sines: [{amplitude: 0.05, omega: 0.4, phase: 0.5}, {amplitude: 0.02, omega: 1.1}], tau: 1.0}  # r [rad/s]
tuning: {rule: precursor, v_plus: 1.0e-6, c_v: 10.0, F_thr: 0.0, beta: 0.995, A_c_max_ratio: 10.0, A_c_min_ratio: 0.1}
grid:
  A_c: [3.0e-6, 1.0e-5, 2.0e-5]
  v_plus: [0.0, 5.0e-7, 1.0e-6]
traces:
  - {A_c: 1.0e-5, v_plus: 1.0e-6}
output: sweeps/aeroplane_lat.h5
