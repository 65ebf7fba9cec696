# Thesis 3.1.3-3.1.4: 3-DoF cart + beam + hamper (3.6), fully actuated, RFPT-based MRAC:
# the reference model (M^ = 60, m^ = 20, L^ = 2.5, Th^ = 50, g^ = 8) is the inverse model; bounded RFPT (3.5)
# with K_s = 600, K_c = 7000, B_c = -1; the response q'' is observed with zero-mean Gaussian noise.
# Choices for what the thesis leaves open: fixed A_c = 3e-5 (linear convergence needs
# A_c < 2/(7000 * 3.23) = 8.8e-5; "tuned in case of necessity" is not specified); noise std 0.1 rad/s^2 or
# m/s^2 per component and cycle, seeded by run.seed; Lam = 6/s PID; dt = 1 ms Euler; sines as nominal;
# start at rest at 0; adaptivity from 10 cycles; deformation in acceleration space; 10 s.
plant: {name: cartbeam3dof, noise: 0.1}
controller: {variant: bounded, sigmoid: rational, K_c: 7000.0, B_c: -1.0, A_c: 3.0e-5, K_s: 600.0, Lam: 6.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 0.5, omega: 1.0}, {amplitude: 0.2, omega: 2.1, phase: 0.3}], tau: 0.3}   # q1 [rad]
    - {sines: [{amplitude: 0.8, omega: 0.7, phase: 0.5}], tau: 0.3}                                # q2 [rad]
    - {sines: [{amplitude: 0.6, omega: 1.3, phase: 1.0}], tau: 0.3}                                # q3 [m]
run: {seed: 0}
grid:
  A_c: {logspace: [-6, -4, 9]}
  noise: [0.0, 0.1, 0.3, 1.0]
traces:
  - {A_c: 3.0e-5, noise: 0.1}
output: sweeps/cartbeam3dof.h5
