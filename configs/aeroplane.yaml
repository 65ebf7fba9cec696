# Thesis 6.1.2: small aeroplane, linearised longitudinal subsystem
# x = (u, w, q, theta, h, Omega), inputs elevator and throttle; A_long read as MATLAB column blocks
# (eigenvalues -4.43 +- 10.1i, -0.055 +- 0.57i, -2.90, ~0). Controlled u (response u'') and
# w (response w'), (6.3): (Lam + d/dt)^3 Int e_u = 0 and (Lam + d/dt)^2 Int e_w = 0 (form pid with the
# plant's per-output orders (2, 1); equivalently kinematics.order: [3, 2]), Lam = 12/s.
# Case 1 (6.1.2.3): model A^ = 0.8 A, B^ = 0.8 B, MIMO RFPT (2.3) with B_c = 1, K_c = -1e6,
# A_c = 1e-7 (fixed), a throttle disturbance. Case 2 (6.1.2.4): plant.A_ratio=0.9 plant.B_ratio=1.0
# controller.Lam=6.0 controller.K_c=-1.0e7 controller.A_c=1.0e-8.
# Our reading of the inverse: elevator from row 2 at w'_Req, its rate as the backward
# difference, throttle from the differentiated row 1 at u''_Req; the realized u'' includes the jump
# of u' at each elevator step spread over the cycle (rfpt_jax/plants/aeroplane.py).
# "The smaller components were multiplied by 50": the map deforms (u'', 50 w') (plant.scale).
# Choices for what the thesis leaves open: 1 ms cycle, Euler; nominals (deviations from trim [m/s])
# and the disturbance shape (Fig 6.13 n.g.; d_gain multiplies it) below; adaptivity from 10 ms; 30 s.
plant:
  name: aeroplane
  subsystem: longitudinal
  A_ratio: 0.8
  B_ratio: 0.8
  scale: [1.0, 50.0]
  d_gain: 1.0
  disturbance: {sines: [{amplitude: 0.3, omega: 0.5}, {amplitude: 0.2, omega: 1.3, phase: 1.0}], tau: 2.0}
controller: {variant: mimo, sigmoid: rational, K_c: -1.0e6, B_c: 1.0, A_c: 1.0e-7, Lam: 12.0}
simulation: {dt: 0.001, duration: 30.0, adapt_on: 0.01, transient: 2.0}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 2.0, omega: 0.2}, {amplitude: 1.0, omega: 0.5, phase: 1.0}], tau: 1.0}   # u [m/s]
    - {sines: [{amplitude: 0.5, omega: 0.3}, {amplitude: 0.2, omega: 0.7, phase: 2.0}], tau: 1.0}   # w [m/s]
grid:
  A_c: {logspace: [-8.5, -5.5, 13]}
  Lam: [6.0, 12.0, 18.0]
traces:
  - {A_c: 1.0e-7, Lam: 12.0}
output: sweeps/aeroplane.h5
