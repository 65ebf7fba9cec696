# Your own map: the Henon map (henon.py) over the (a, b) plane.
map: {module: ./henon.py, a: 1.4, b: 0.3, x0: [0.1, 0.1]}
run: {steps: 3000, tail: 1000}
grid:
  a: {linspace: [0.0, 1.4, 57]}
  b: {linspace: [0.05, 0.3, 11]}
output: sweeps/henon.h5
