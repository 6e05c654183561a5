# Multi-leader / multi-follower output containment game of seed chapter 5 (section 5.4): 4 followers,
# 3 static leaders, the graph (5.56), Q_i, R_i, gamma = 3 and c_i of (5.57), the worst-case
# disturbance w_1 = -N_1 xi_1 on the well-informed follower 1.  The seed prints no positions: the
# leaders and the followers' starts below are our choice.
name: mlf-quadrotor
description: "output containment game, 4 followers / 3 leaders on nonlinear quadrotors (Figs 27-33)"
seed_figure: "Figs 28-33"
kind: containment
plant:
  mass: 0.467
graph:
  follower_adjacency: [[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 1, 0]]
  leader_pinning: [[1, 1, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0]]
gains:
  Q: [0.1, 0.1, 0.1, 5.0, 5.0, 5.0]
  R: [10.0, 10.0, 10.0, 10.0]
  gamma: 3.0
  c: [0.333, 1.5, 3.0, 3.0]
leaders:
  positions: [[0.0, 0.0, 1.0], [2.0, 0.0, 1.5], [1.0, 2.0, 2.0]]
followers:
  initial_positions: [[-1.0, -1.0, 0.5], [3.0, -1.0, 1.0], [3.0, 3.0, 1.5], [-1.0, 3.0, 2.0]]
disturbance:
  worst_case: true
sim:
  dynamics: nonlinear
  t_final: 60.0
  dt: 0.002
  control_dt: 0.002
  sample_dt: 0.02
