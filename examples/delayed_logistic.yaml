# Your own map: the delayed logistic map (delayed_logistic.py) through its Neimark-Sacker point r = 2.
map: {module: ./delayed_logistic.py, r: 2.1, x0: [0.3, 0.3]}
run: {steps: 4000, tail: 2000}
grid:
  r: {linspace: [1.5, 2.3, 161]}
output: sweeps/delayed_logistic.h5
