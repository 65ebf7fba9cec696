# Thesis 3.2.7-3.2.8: the input-coupled Brusselator of brusselator_cstr.yaml with
# the fractional-order kinematic block (3.26): 3 lambda^1.2 D^0.8 e in place of 3 Lam e', D^0.8 the
# 6-term truncated series of (1 - z^-1)^0.8 over the errors of the last cycles (kinematics.alpha/terms).
# Controller K = 150, B = -1; six A values A_i = 10^(-2.954 + 0.5 (i - 2.5)) (-2.954 read as the log10
# centre; A_c below is the geometric centre 10^-2.954), voted (tuning.rule: voting, our design).
# Sampling time 0.08 s (this file) or 0.05 s (simulation.dt=0.05, substeps=50), Euler 1 ms.
# Choices for what the thesis leaves open: lambda = 1/s (as 3.2.4); K_s = 10 (as 3.2.4); plant,
# V, rho, initial state and nominal as brusselator_cstr.yaml; dt in (3.26) = the sampling time;
# adaptivity from t = 2.5 s; 30 s.
plant: {name: brusselator_cstr, V: 1.0, rho_A: 10.0, rho_B: 10.0}
controller: {variant: bounded, sigmoid: rational, K_c: 150.0, B_c: -1.0, A_c: 1.1117317e-3, K_s: 10.0, Lam: 1.0}
simulation: {dt: 0.08, substeps: 80, duration: 30.0, adapt_on: 2.5, transient: 5.0}
kinematics:
  form: fractional
  alpha: 0.8
  terms: 6
  nominal:
    - {constant: 0.5, sines: [{amplitude: 0.1, omega: 0.5}]}    # X [mole/L]
    - {constant: 0.2, sines: [{amplitude: 0.05, omega: 0.4}]}   # Y [mole/L]
tuning: {rule: voting, A_grid: [6.25173e-05, 1.97697e-04, 6.25173e-04, 1.97697e-03, 6.25173e-03, 1.97697e-02]}
grid:
  A_c: {logspace: [-5, -1.5, 15]}
  Lam: [0.5, 1.0, 2.0]
traces:
  - {A_c: 1.1117317e-3, Lam: 1.0}
output: sweeps/brusselator_fractional.h5
