# Example plant file for `uavgames hinf design` (keys: docs/chapter4.md).
# A 4-state, 2-input, 1-disturbance, 2-output plant, open-loop unstable
# (eigenvalues 0.279, 0.037 +/- 0.456j, -0.263); GARE gamma* = 6.48.
name: example-4state
description: open-loop unstable 4-state plant with a stabilizing F0 (LQR gain, rounded)
A:
- [0.0, 0.15, -0.14, -0.45]
- [-0.23, -0.5, 0.03, 0.67]
- [-0.25, -0.31, 0.24, 0.18]
- [0.05, -0.47, -0.01, 0.35]
B:
- [-1.34, -0.46]
- [-1.9, -1.29]
- [-1.84, -0.24]
- [-1.27, 0.27]
C:
- [1.0, 0.0, 0.0, 0.0]
- [0.0, 0.0, 1.0, 0.0]
D:
- [0.08]
- [-0.09]
- [-1.26]
- [-0.27]
Q:
- [1.0, 0.0, 0.0, 0.0]
- [0.0, 1.0, 0.0, 0.0]
- [0.0, 0.0, 1.0, 0.0]
- [0.0, 0.0, 0.0, 1.0]
R:
- [1.0, 0.0]
- [0.0, 1.0]
gamma: 10.0
F0:
- [1.165, 0.063, -2.88, 0.301]
- [-2.258, -1.131, 2.379, 0.505]
learning:
  T: 0.1
  n_groups: null      # null: twice n(n+1)/2 + np + nm
  steps: 100
  noise: 1.0
  disturbance_noise: 1.0
  seed: 0
