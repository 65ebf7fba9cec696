# Thesis section 4.1 (configs/affine.yaml on a coarser A_c axis) with its bifurcation curves.
# Fixed point r* = 4 for every A_c and K_c; G'(r*) = 1 + 1.9 A_c (4 + K_c), so G'(r*) = 0 at
# A_c = 1/(1.9 |4 + K_c|) (the end of monotone convergence, not a bifurcation) and the flip
# G'(r*) = -1 at A_c = 2/(1.9 |4 + K_c|): 0.263 and 0.526 at K_c = -6 (docs: "Bifurcations of the RFPT map").
plant: {name: affine, a: 1.0, b: 1.0, r_nom: 5.0, r0: -10.0}
controller: {variant: siso, sigmoid: rational, K_c: -6.0, B_c: 1.0, A_c: 0.2, Lam: 0.9}
run: {steps: 4000, tail: 1000}
grid:
  A_c: {logspace: [-2, 1, 121]}
  K_c: {linspace: [-20, -2, 19]}
curves:
  # the branch of r* along A_c at K_c = -6: its flip at A_c = 2/3.8 (a non-smooth point: the
  # rational sigmoid x/(1+|x|) is not C^2 at r*)
  - {type: fixed_points, along: A_c, bounds: {A_c: [0.01, 10.0]}}
  # the trivial fixed point -K_c = 6, repulsive for every A_c > 0 (thesis 4.1)
  - {type: fixed_points, along: A_c, from: {x: [6.0]}, bounds: {A_c: [0.01, 10.0]}}
  # the period-doubling cascade from r* to the onset of chaos
  - {type: cascade, along: A_c, depth: 7, bounds: {A_c: [0.01, 10.0]}}
  # the flip curve G'(r*) = -1 in (A_c, K_c): the hyperbola A_c (4 + K_c) = -2/1.9
  - {type: PD, along: [A_c, K_c], bounds: {A_c: [0.01, 10.0], K_c: [-20.0, -4.2]}}
  # the period-3 window inside the chaos: born in a fold (LP), ended by a flip cascade
  - {type: fixed_points, period: 3, along: A_c, from: {A_c: 1.7}, bounds: {A_c: [1.4, 2.2]}}
output: sweeps/affine_curves.h5
