# Your own map: x' = a x - x^3 (cubic.py); basins of its two symmetric attractors over (x0, a).
map: {module: ./cubic.py, a: 1.8, x0: 0.5}
run: {steps: 2000, tail: 500}
grid:
  x0: {linspace: [-2.0, 2.0, 81]}
  a: {linspace: [1.2, 2.4, 25]}
output: sweeps/cubic.h5
