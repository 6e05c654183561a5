# The directed formation (2.59) flown by the software-in-the-loop stack at 10 % packet loss on every
# link (seed section 2.4.1): one vehicle process per agent, MAVLink 2 over loopback UDP.  Flight
# time runs 1.5 times wall time; the path ends 20 s after take-off.
name: fly-formation-directed-loss10
description: "directed formation (2.59), 4 virtual vehicles, 10 % loss on every UDP link"
seed_figure: "section 2.4.1"
kind: flight
formation: formation-directed
set: ["sim.t_final=20"]
flight:
  loss: 0.1
  time_scale: 1.5
  seed: 1
