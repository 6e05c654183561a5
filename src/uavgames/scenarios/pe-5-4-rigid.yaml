# Pursuit-evasion game of seed chapter 3 (section 3.6): Q = 3 I, R_p = 0.1 I, R_e = 0.125 I,
# r_p + r_e = 0.25 m.  The seed prints no initial positions: the start below is our choice.
name: pe-5-4-rigid
description: "pe-5-4 with rigid-body players (3.1)-(3.2): thrust along body x, quaternion attitude, torque (3.59) (Fig. 18 b-g)"
seed_figure: "Fig. 18"
kind: pursuit
players:
  pursuer: {position: [0.0, 0.0, 0.0]}
  evader: {position: [2.0, 1.5, 1.0]}
game:
  lambda_p: 5.0
  lambda_e: 4.0
  Q: [3.0, 3.0, 3.0]
  R_p: [0.1, 0.1, 0.1]
  R_e: [0.125, 0.125, 0.125]
  capture_radius: 0.25
  evader: nash
  dynamics: rigid_body
sim:
  dt: 0.01
  t_final: 20.0
