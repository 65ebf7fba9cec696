# Thesis 6.3.1: 4th-order SISO system driven through a spring, exact (6.14)
# (Omega = 1, m = 1), approximate inverse (6.15) (Omega_mod = 2, m~ = 3: df/dr = 3), kinematic block
# (6.17) (Lam + d/dt)^5 Int e = 0 with Lam = 10/s, bounded RFPT B_c = 1, K_c = -1e9, K_s = 3e4,
# A_c = 1e-10 (G'(r*) ~ 0.7), cycle 1 ms. Only q is measured: the polynomial differentiator of 6.3.1.3
# (order 4, 9 points) estimates q .. q'''' for the kinematic block, the inverse model and the map.
# Choices for what the thesis leaves open: the bounded form is the literal (3.5) (variant
# bounded, the literal 1-D reading); the estimate is taken at the latest point of the window (set
# plant.at=center for the delayed centre estimate); the kinematic block and the inverse model use the
# estimates, the map sees the realized q'''' (observe: start, the "simulated" q'''' of Fig 6.41).
# With simulation.observe=sensor the map sees the differentiator's q'''' instead: that estimate is a
# lagging window average of the per-cycle response, and the map chatters (bounded by K_s).
# The nominal (two sines with a smooth start), the duration (10 s), rest at 0 and adaptivity from
# t = 0.01 s are ours.
plant: {name: spring4, m: 1.0, Omega: 1.0, m_hat: 3.0, Omega_mod: 2.0, sensor: polynomial, half_width: 4, at: latest}
controller: {variant: bounded, sigmoid: rational, K_c: -1.0e9, B_c: 1.0, A_c: 1.0e-10, K_s: 3.0e4, Lam: 10.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0, observe: start}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 1.0, omega: 3.0}, {amplitude: 0.5, omega: 5.0, phase: 1.0}], tau: 0.5}   # q [m]
grid:
  A_c: {logspace: [-11, -9, 9]}
  Lam: [5.0, 10.0]
traces:
  - {A_c: 1.0e-10, Lam: 10.0}
output: sweeps/spring4.h5
