# Thesis section 4.1: affine response f(r) = a r + b, unbounded SISO RFPT (2.1),
# P-type desired response r_des = r_nom + Lam (r_nom - f_n).
# Fixed point r* = 4, trivial fixed point -K_c = 6; analytic slope G'(r*) = 1 - 3.8 A_c at K_c = -6.
# r0 = -10 < -K_c is on the safe side (thesis 4.1); the sigmoid is not named in 4.1: we use x/(1+|x|).
plant: {name: affine, a: 1.0, b: 1.0, r_nom: 5.0, r0: -10.0}
controller: {variant: siso, sigmoid: rational, K_c: -6.0, B_c: 1.0, A_c: 0.2, Lam: 0.9}
run: {steps: 4000, tail: 1000}
grid:
  A_c: {logspace: [-2, 1, 301]}
  K_c: {linspace: [-20, -2, 19]}
output: sweeps/affine.h5
