# Thesis 6.1.1: aeroelastic wing, plain RFPT (adaptive case) with the model
# I~ = 0.8 I_b, c~ = 0.8 c_bs, k~ = k_bs and the PI kinematic block beta''_Des = beta''_N + P e + I Int e
# + D e' with P = 1000/s^2, I = 200/s^3, D = 0 (kinematics.gains = [I, P, D]; the gain form is our
# reading). B = 1, K = 1e6, A = 1.25e-6 (printed 1.25e6); df/dr = 0.8 makes B K > 0
# repulsive: K_c = -1e6 (G'(r*) = 1 - 1.25e-6 1e6 0.8 = 0: deadbeat). Grid: the PI and the P-type
# (I = 0) blocks are two configs; here P only through an override (kinematics.gains=[0,1000,0]).
# Note: s^3 + P s + I has no s^2 term, so the PI prescription alone is not asymptotically stable
# (roots -0.2, 0.1 +/- 31.6i): an exactly realized PI block swings with a slowly growing amplitude;
# the plant's own flap damping that the non-adaptive loop keeps (f = 0.8 r - 0.2 c/I beta') damps it.
# MRAC PI (I_ref = 2 I_b, c_ref = 1.1 c_bs, A = 5e-7 for printed 5e7): plant.I_b_ratio=2.0
# plant.c_ratio=1.1 controller.A_c=5e-7. Other choices as in configs/wing.yaml.
plant: {name: wing, U: 14.1, I_b_ratio: 0.8, c_ratio: 0.8, k_ratio: 1.0, q0: [0.0, 0.02, 0.0]}
controller: {variant: siso, sigmoid: rational, K_c: -1.0e6, B_c: 1.0, A_c: 1.25e-6, Lam: 15.0}
simulation: {dt: 0.001, duration: 10.0, adapt_on: 0.01, transient: 1.0}
kinematics:
  form: pid
  gains: [200.0, 1000.0, 0.0]
  nominal:
    - {sines: [{amplitude: 0.1, omega: 3.0}, {amplitude: 0.05, omega: 7.0, phase: 1.0}], tau: 0.3}   # beta [rad]
grid:
  A_c: {logspace: [-7, -5.5, 7]}
  U: [10.0, 14.1]
traces:
  - {A_c: 1.25e-6, U: 14.1}
output: sweeps/wing_pi.h5
