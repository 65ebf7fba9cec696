# Your own response function f(r) = a r + b + c r^3 (cubic_response.py) under the SISO RFPT map
# of thesis 4.1 (rational sigmoid): the (A_c, c) plane; c = 0 is the affine plant.
plant: {module: ./cubic_response.py, a: 1.0, b: 1.0, c: 0.01, r_nom: 5.0, r0: -10.0}
controller: {variant: siso, sigmoid: rational, K_c: -6.0, B_c: 1.0, A_c: 0.2, Lam: 0.9}
run: {steps: 4000, tail: 1000}
grid:
  A_c: {logspace: [-2, 1, 61]}
  c: {linspace: [0.0, 0.04, 9]}
output: sweeps/cubic_response.h5
