# Flight-test formation of seed section 2.5.2, eq. (2.60): leader -> follower 1 -> follower 2,
# offsets (0, -3, 0) and (0, -6, 0); the leader flies the circle (Figs 13, 15).
name: formation-2uav-circle
description: Leader + 2 followers (2.60), circle (Figs 13, 15)
seed_figure: Figs 13, 15
kind: formation
leader:
  kind: circle
  z: 1.0
  radius: 1.0
  omega: 0.5
  ramp_start: 10.0
  track_start: 15.0
graph:
  adjacency: [[0, 0], [1, 0]]
  pinning: [1, 0]
offsets: [0, -3, 0, 0, -6, 0]
initial:
  leader_position: [0.0, 0.0, 1.0]
sim:
  t_final: 40.0
