# F-16 lateral H-infinity static output feedback (seed section 4.4, eqs. 4.56-4.60, Figs 20-25):
# Nash gains, Algorithms 1-4, responses and gain convergence.
name: hinf-f16
description: F-16 lateral H-inf static OPFB, Nash + Algorithms 1-4 (Figs 20-25)
seed_figure: Figs 20-25
kind: hinf
t_final: 10.0
dt: 0.01
seed: 0
