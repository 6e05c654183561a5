# Leader + 3 followers, directed chain leader -> 1 -> 2 -> 3 (seed 2.4.3.2, eq. 2.59, Fig. 7).
name: formation-directed
description: Leader + 3 followers, directed chain (2.59), no delay (Fig. 7)
seed_figure: Fig. 7
kind: formation
leader:
  kind: circle
  z: 1.0
  radius: 1.0
  omega: 0.5
  ramp_start: 10.0
  track_start: 15.0
graph:
  adjacency: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
  pinning: [1, 0, 0]
offsets: [1.5, 0, 0, 3, 0, 0, 4.5, 0, 0]   # Delta stacked as in (2.58)
initial:
  leader_position: [0.0, 0.0, 1.0]
sim:
  t_final: 40.0
