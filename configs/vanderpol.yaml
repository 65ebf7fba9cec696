# Thesis 4.3: van der Pol oscillator with a tanh spring (4.7), approximate model (4.8),
# PD kinematic block with Lam = 6/s, bounded RFPT with K_c = -2000, B_c = 1, K_s = 100, dt = 1 ms,
# A_c = 5e-3 fixed or tuned by (4.6)/(4.9) (dA_c = 1e-6, B_thr = 1e-2, beta~ = 0.5).
# The four cases of Fig 4.24 are points of this grid:
#   non-adaptive                   -> the *_baseline fields of any point
#   fixed A_c, no K_s limitation   -> K_s = 1e9 (the bounded map then equals (2.3)), dA_c = 0
#   K_s = 100 without tuning       -> K_s = 100, dA_c = 0
#   K_s = 100 with tuning          -> K_s = 100, dA_c = 1e-6
# Choices for what the thesis leaves open: the bounded form is the literal (3.5)
# (the literal 1-D reading, variant bounded; set controller.variant=bounded_signed for the signed one); the nominal
# (two sines), the duration (20 s), the initial state (rest at 0) and adaptivity from t = 0.01 s
# (10 cycles) are ours; the tuned A_c starts at the fixed value 5e-3 and is kept within
# [0.1, 1] x 5e-3 (the floor (4.9) needs; the cap keeps it at or below the fixed value).
plant: {name: vanderpol, m: 5.0, k: 1.0, b: 2.0, w: 5.0, d: 2.0, m_hat: 1.0, k_hat: 10.0, b_hat: 20.0}
controller: {variant: bounded, sigmoid: rational, K_c: -2000.0, B_c: 1.0, A_c: 5.0e-3, K_s: 100.0, Lam: 6.0}
simulation: {dt: 0.001, duration: 20.0, adapt_on: 0.01, transient: 2.0}
kinematics:
  form: pd
  nominal:
    - {sines: [{amplitude: 1.5, omega: 1.0}, {amplitude: 0.5, omega: 2.7, phase: 1.0}]}
tuning: {rule: emerging, dA_c: 1.0e-6, B_thr: 1.0e-2, beta_B: 0.5, A_c_max_ratio: 1.0, A_c_min_ratio: 0.1}
grid:
  K_s: [100.0, 1.0e9]
  dA_c: [0.0, 1.0e-6]
  A_c: {logspace: [-4, -2, 21]}
traces:
  - {K_s: 1.0e9, dA_c: 0.0, A_c: 5.0e-3}
  - {K_s: 100.0, dA_c: 0.0, A_c: 5.0e-3}
  - {K_s: 100.0, dA_c: 1.0e-6, A_c: 5.0e-3}
output: sweeps/vanderpol.h5
