# Leader + 3 followers, undirected line graph, no delay (seed 2.4.3.1, eq. 2.58, Fig. 6).
name: formation-undirected
description: Leader + 3 followers, undirected graph (2.58), no delay (Fig. 6)
seed_figure: Fig. 6
kind: formation
leader:
  kind: circle
  z: 1.0
  radius: 1.0
  omega: 0.5
  ramp_start: 10.0
  track_start: 15.0
graph:
  adjacency: [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
  pinning: [1, 0, 0]
offsets: [1.5, 0, 0, 3, 0, 0, 4.5, 0, 0]   # Delta stacked as in (2.58)
initial:
  leader_position: [0.0, 0.0, 1.0]
sim:
  t_final: 40.0
