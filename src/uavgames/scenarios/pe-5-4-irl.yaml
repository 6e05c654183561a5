# Pursuit-evasion game of seed chapter 3 (section 3.6): Q = 3 I, R_p = 0.1 I, R_e = 0.125 I,
# r_p + r_e = 0.25 m.  The seed prints no initial positions: the start below is our choice.
name: pe-5-4-irl
description: "pe-5-4 with both players on a critic learned online (Algorithm 1, (3.36)-(3.45); Fig. 18 h)"
seed_figure: "Fig. 18h"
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
  policy: irl
  irl: {T: 0.01, alpha: 1.0e+5, episodes: 200, seed: 0}
sim:
  dt: 0.01
  t_final: 20.0
