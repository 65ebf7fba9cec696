# Thesis section 4.2: affine response, bounded RFPT with K_s = 10, K_c = +/-1000,
# B_c = +/-1. The signed SISO reading reproduces the "dangerous"
# settings (B_c K_c > 0 with big A_c) of Figs 4.13/4.14; set controller.variant=bounded for the
# literal 1-D reading of (3.5). r0 = 0 (not given in the thesis).
plant: {name: affine, a: 1.0, b: 1.0, r_nom: 5.0, r0: 0.0}
controller: {variant: bounded_signed, sigmoid: rational, K_s: 10.0, Lam: 0.9}
run: {steps: 4000, tail: 1000}
grid:
  A_c: {logspace: [-5, -1.5, 141]}
  K_c: [-1000.0, 1000.0]
  B_c: [-1.0, 1.0]
output: sweeps/affine_bounded.h5
