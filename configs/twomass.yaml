# Thesis 6.3.2: two point masses coupled by a directional spring (6.18)/(6.19),
# exact m_x = 3, m_y = 1, b = 0.1, k = 100, L0 = 1, g = 9.81; model 2, 1.5, 0.1, 120, 1.2, 10.
# PID (6.20) for x with Lam = 6/s, (6.21)-(6.23) for y_N (alpha > 0 branch), y_N', y_N'' from the
# 4th-order polynomial differentiator (9 points, latest point; settings n.g.), PID (6.24) for y with
# Lam_y = 12/s, F from (6.18) with the model (H neglected). MIMO RFPT (6.25) = (2.3) with
# K = -1e5, B = 1, A = 1e-6, no tuning; the response is the realized x''(t_n); Euler, 1 ms.
# Choices for what the thesis leaves open: the "tilted ellipsoid" nominal is an ellipse (semi-axes
# 0.5 and 0.3 m, 1 rad/s) in a plane tilted about x2 by atan(0.4) ~ 22 deg, started smoothly (tau 0.5 s)
# from rest in the exact static equilibrium; adaptivity from 10 ms; 20 s.
plant: {name: twomass, m_x: 3.0, m_y: 1.0, b: 0.1, k: 100.0, L0: 1.0, g: 9.81,
        m_x_hat: 2.0, m_y_hat: 1.5, b_hat: 0.1, k_hat: 120.0, L0_hat: 1.2, g_hat: 10.0, Lam_y: 12.0}
controller: {variant: mimo, sigmoid: rational, K_c: -1.0e5, B_c: 1.0, A_c: 1.0e-6, Lam: 6.0}
simulation: {dt: 0.001, duration: 20.0, adapt_on: 0.01, transient: 2.0}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 0.5, omega: 1.0, phase: 1.5707963267948966}], constant: -0.5, tau: 0.5}   # x1
    - {sines: [{amplitude: 0.3, omega: 1.0}], tau: 0.5}                                            # x2
    - {sines: [{amplitude: 0.2, omega: 1.0, phase: 1.5707963267948966}], constant: -0.2, tau: 0.5}   # x3
grid:
  A_c: {logspace: [-7, -5, 9]}
  Lam_y: [12.0, 20.0]
traces:
  - {A_c: 1.0e-6, Lam_y: 12.0}
output: sweeps/twomass.h5
