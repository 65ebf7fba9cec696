# Bring-your-own plant: a Duffing oscillator (examples/duffing.py) with a wrong linear model.
# df/dr = m_hat/m = 0.3 > 0, so B_c K_c < 0; PID kinematic block, unbounded SISO RFPT (2.1).
plant: {module: ./duffing.py, m: 2.0, c: 0.5, k: 1.0, k3: 5.0, m_hat: 0.6, c_hat: 0.0, k_hat: 4.0}
controller: {variant: siso, sigmoid: tanh, K_c: -1000.0, B_c: 1.0, A_c: 1.0e-3, Lam: 8.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0}
kinematics:
  form: pid
  nominal:
    - {sines: [{amplitude: 1.0, omega: 1.5}], tau: 0.3}
grid:
  A_c: {logspace: [-4, -2, 9]}
  k3: [1.0, 5.0, 20.0]
traces:
  - {A_c: 1.0e-3, k3: 5.0}
output: sweeps/duffing.h5
