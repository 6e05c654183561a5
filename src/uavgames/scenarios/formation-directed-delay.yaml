# Directed chain (2.59) with the 2 s communication delay of seed section 2.4.3.3 (Fig. 8).
# Physical model: each follower receives its neighbour's (and the leader's)
# position and velocity 2 s late, its own state undelayed.  The seed's own
# form (2.48), x' = J x + beta J x(t - tau), is simulated alongside from the
# same initial formation error.
name: formation-directed-delay
description: Directed chain (2.59) with 2 s link delay, physical links + the seed's form (2.48) (Fig. 8)
seed_figure: Fig. 8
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
offsets: [1.5, 0, 0, 3, 0, 0, 4.5, 0, 0]
initial:
  leader_position: [0.0, 0.0, 1.0]
  follower_error: [[0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]
links:
  delay: {kind: constant, tau: 2.0}
seed_form:
  enabled: true
  form: retarded
  beta: 1.0
  tau: 2.0
  t_final: 60.0
sim:
  t_final: 60.0
