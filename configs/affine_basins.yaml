# Basins of the thesis 4.1 iteration: which initial inputs r0 reach the solution
# r* = 4, lock onto a wrong fixed point, or go to infinity. Thesis 4.1 asks for "r_ini << -K_c":
# for r0 > -K_c = 6 the factor (r + K_c) is positive and grows (divergent); for r0 < 6 it stays
# negative and the orbit is bounded. The truncated sigmoid (5.1) adds the wrong fixed point: a
# start with A_c |h(r0)| > eps saturates, and G = (r + K_c)(1 - 1) - K_c = -K_c exactly (spurious).
# Use --set controller.sigmoid=rational for x/(1+|x|) (no saturation: the spurious band vanishes).
plant: {name: affine, a: 1.0, b: 1.0, r_nom: 5.0}
controller: {variant: siso, sigmoid: truncated, eps: 1.0, K_c: -6.0, B_c: 1.0, Lam: 0.9}
run: {steps: 2000, tail: 500}
grid:
  r0: {linspace: [-30, 15, 181]}
  A_c: {logspace: [-2, 0.5, 126]}
output: sweeps/affine_basins.h5
