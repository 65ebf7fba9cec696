# Thesis 3.2.3: Brusselator with decoupled dosing (3.8), exact k = 1, model
# k~ = (0.8, 0.9, 0.7, 0.6); 2nd-order control of (X, Y) through the dosing rates u_A, u_B >= 0 (truncated);
# PID kinematics (3.4 form) with Lam = 6/s; controller cycle 10 ms, Euler 1 ms (substeps 10); bounded RFPT
# (3.25) with K_c = 600, K_s = 5, B_c = -1 and the six A_c values (1/K_c) 10^{-2..0.5}, voted
# (tuning.rule: voting, our design, rfpt_jax.controllers.tuning); adaptivity from t = 5 s.
# Choices for what the thesis leaves open: nominal X_N = 1 + H sin(3t), Y_N = 1 + H cos(3t) with
# H = 0.05 mole/L (grid axis H: 0.5 is the "large amplitude" case); start at the equilibrium A = B = X = Y = 1
# (u = (1, 1)); 15 s; evaluation from 6 s.
plant: {name: brusselator}
controller: {variant: bounded, sigmoid: rational, K_c: 600.0, B_c: -1.0, A_c: 2.9637e-4, K_s: 5.0, Lam: 6.0}
simulation: {dt: 0.01, substeps: 10, duration: 15.0, adapt_on: 5.0, transient: 6.0}
kinematics:
  form: pid
  nominal:
    - {constant: 1.0, sines: [{amplitude: 0.05, omega: 3.0}]}                   # X [mole/L]
    - {constant: 1.0, sines: [{amplitude: 0.05, omega: 3.0, phase: 1.5707963267948966}]}   # Y [mole/L]
tuning: {rule: voting, A_grid: [1.6667e-5, 5.2705e-5, 1.6667e-4, 5.2705e-4, 1.6667e-3, 5.2705e-3]}
grid:
  A_c: {logspace: [-5, -2, 13]}
traces:
  - {A_c: 2.9637e-4}
output: sweeps/brusselator.h5
