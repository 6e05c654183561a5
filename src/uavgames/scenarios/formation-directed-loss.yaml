# Directed chain (2.59) over lossy links as in the flight tests (section 2.4.1):
# positions arrive as 100 Hz motion-capture packets, commands run at 500 Hz,
# and 10 % of the packets are lost (i.i.d.); the receiver holds the last one.
name: formation-directed-loss
description: Directed chain (2.59), 100 Hz packets with 10 % Bernoulli loss, 500 Hz control (section 2.4.1)
seed_figure: section 2.4.1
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
links:
  packet_period: 0.01
  loss: {kind: bernoulli, p: 0.1}
  seed: 0
sim:
  t_final: 40.0
