# Your own map with curves: the logistic map x' = r x (1 - x) (logistic.py), sampled over r and
# continued: the fixed point 1 - 1/r flips at r = 3; the cascade 3, 1 + sqrt 6 = 3.4495,
# 3.5441, 3.5644, ... accumulates at r = 3.5699 (Feigenbaum ratio 4.669); the period-3 window
# opens in a fold at r = 1 + sqrt 8 = 3.8284 and its 3-cycle flips at r = 3.8415.
map: {module: ./logistic.py, r: 2.8, x0: 0.2}
run: {steps: 3000, tail: 500, store_tail: true}
grid:
  r: {linspace: [2.5, 4.0, 301]}
curves:
  - {type: fixed_points, along: r, bounds: {r: [2.5, 4.0]}}
  - {type: cascade, along: r, depth: 10, bounds: {r: [2.5, 3.6]}}
  - {type: fixed_points, period: 3, along: r, from: {r: 3.84}, bounds: {r: [3.8, 3.9]}}
output: sweeps/logistic_curves.h5
