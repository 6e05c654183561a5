# The undirected line graph (2.58) with low outer-loop gains K1 = K2 = 0.5 I, so that the per-link delay
# model has a finite delay margin (1.45 s, `uavgames analyze formation-undirected-lowgain --model physical`);
# with the seed's gains it is delay-independent.  The leader hovers; the followers start 0.5 m off their
# slots, and their links deliver the neighbours' (and the leader's) states tau late, with packet loss.
# Links at 100 Hz (the seed's motion capture rate).  The inner loop is ideal (Assumption 1, the setting of the
# analysis); with the seed's attitude PID (sim.inner_loop: pid) the same formation loses stability near
# tau = 0.4 s already (docs/seed-notes.md, F4).  A campaign over tau and the loss rate shows the simulated
# stability boundary next to the computed margin (docs/sweeps.md):
#   uavgames sweep formation-undirected-lowgain --grid links.delay.tau=0.15,0.3,...,3.0
#       --grid links.loss.p=0,0.1,0.2,0.3,0.4 --samples 10 --set sim.sample_dt=none --out out/sweep-lowgain
name: formation-undirected-lowgain
description: Undirected graph (2.58), K1 = K2 = 0.5, link delay 1 s and 10 % loss (finite link-model margin)
kind: formation
gains:
  K1: [0.5, 0.5, 0.5]
  K2: [0.5, 0.5, 0.5]
leader:
  kind: hover
  z: 1.0
graph:
  adjacency: [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
  pinning: [1, 0, 0]
offsets: [1.5, 0, 0, 3, 0, 0, 4.5, 0, 0]
initial:
  leader_position: [0.0, 0.0, 1.0]
  follower_error: [[0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]
links:
  delay: {kind: constant, tau: 1.0}
  loss: {kind: bernoulli, p: 0.1}
  packet_period: 0.01
  seed: 0
sim:
  t_final: 60.0
  inner_loop: ideal
