# Thesis 3.2.4-3.2.6: Brusselator with input coupling (dilution) in a CSTR (3.16),
# constant volume (egress W = W_A + W_B); exact k = 1, model k~ = (0.8, 0.9, 0.7, 0.6); inverse model
# derived again (quadratic in W_A, + root) in place of the garbled (3.17)-(3.23); inflows cut below 0.
# PID kinematics with Lam = 1/s (the D term as (3.4)); controller cycle 25 ms, Euler 1 ms;
# bounded RFPT (3.25), K_c = 225, K_s = 10, B_c = -1, the six A_c (1/225) 10^{-2..0.5}, voted
# (tuning.rule: voting, our design); adaptivity from t = 2.5 s; A(0) = B(0) = 0, X(0) = 0.5, Y(0) = 0.2.
# Choices for what the thesis leaves open: V = 1 L, rho_A = rho_B = 10 mole/L; "slowly varying"
# nominal X_N = 0.5 + 0.1 sin(0.5 t), Y_N = 0.2 + 0.05 sin(0.4 t); 30 s; evaluation from 5 s.
plant: {name: brusselator_cstr, V: 1.0, rho_A: 10.0, rho_B: 10.0}
controller: {variant: bounded, sigmoid: rational, K_c: 225.0, B_c: -1.0, A_c: 7.9032e-4, K_s: 10.0, Lam: 1.0}
simulation: {dt: 0.025, substeps: 25, duration: 30.0, adapt_on: 2.5, transient: 5.0}
kinematics:
  form: pid
  nominal:
    - {constant: 0.5, sines: [{amplitude: 0.1, omega: 0.5}]}    # X [mole/L]
    - {constant: 0.2, sines: [{amplitude: 0.05, omega: 0.4}]}   # Y [mole/L]
tuning: {rule: voting, A_grid: [4.44444e-5, 1.40546e-4, 4.44444e-4, 1.40546e-3, 4.44444e-3, 1.40546e-2]}
grid:
  A_c: {logspace: [-5, -2, 13]}
  rho_A: [5.0, 10.0, 20.0]
traces:
  - {A_c: 7.9032e-4, rho_A: 10.0}
output: sweeps/brusselator_cstr.h5
