# Your own map: the logistic map x' = r x (1 - x) (logistic.py); its orbit diagram over r.
map: {module: ./logistic.py, r: 3.5, x0: 0.2}
run: {steps: 3000, tail: 500, store_tail: true}
grid:
  r: {linspace: [2.5, 4.0, 301]}
output: sweeps/logistic.h5
