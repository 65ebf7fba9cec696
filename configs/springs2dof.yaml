# Thesis 3.1.1: 2-DoF vertically coupled nonlinear springs, exact (3.2) with cubic springs,
# rough model (3.3) with 5th powers (df/dr = diag(2, 4/3)). MIMO RFPT (2.3), B = -1, K = 1e6, the
# three A_c values 10^-7.5, 10^-6.5, 10^-5.5 combined by the voting rule (tuning.rule: voting,
# our design: rfpt_jax.controllers.tuning). controller.A_c is the geometric centre of the grid; a grid
# axis A_c shifts the whole grid rigidly. 10^4 cycles as the strange-attractor plots.
# Choices for what the thesis leaves open: dt = 1 ms Euler; PID kinematics with Lam = 6/s; nominal
# = sines about the static equilibrium (q1 = 2.0, q2 = 3.94 m) of the exact plant; start at rest there;
# adaptivity from 10 cycles (our choice); beta_v = 0.5.
plant: {name: springs2dof, q0: [2.0, 3.94]}
controller: {variant: mimo, sigmoid: rational, K_c: 1.0e6, B_c: -1.0, A_c: 3.1622776601683794e-07, K_s: 15.0, eps: 1.0, Lam: 6.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0}
kinematics:
  form: pid
  nominal:
    - {constant: 2.0, sines: [{amplitude: 0.3, omega: 1.0}, {amplitude: 0.1, omega: 2.3, phase: 0.5}]}   # q1 [m]
    - {constant: 3.94, sines: [{amplitude: 0.4, omega: 0.8, phase: 1.0}]}                               # q2 [m]
tuning: {rule: voting, A_grid: [3.1622776601683794e-08, 3.1622776601683794e-07, 3.1622776601683794e-06], beta_v: 0.5}
grid:
  A_c: {logspace: [-8, -5, 13]}
traces:
  - {A_c: 3.1622776601683794e-07}
output: sweeps/springs2dof.h5
