# Single AR.Drone 2.0 with the backstepping tracker on the seed's circle
# (seed section 2.4.3 and Fig. 10).  Hover at (0, 0, 1) m, ramp x_d by 1 m over
# [10, 15] s, one circle of radius 1 m at omega = 0.5 rad/s, then hold.
name: single-circle
description: One UAV, backstepping (2.22) + attitude PID (Table 1), circular path (Fig. 10)
seed_figure: Fig. 10
kind: single
vehicle:
  mass: 0.467        # kg, seed 2.4.3
  arm: 0.1785        # m
  k_thrust: 8.0e-6   # N s^2/rad^2
  d_drag: 2.0e-7     # N m s^2/rad^2
  inertia: [2.24e-3, 2.99e-3, 4.80e-3]   # kg m^2 -- NOT in the seed (assumption, docs/seed-notes.md)
gains:
  K1: [2.0, 2.0, 3.0]
  K2: [1.5, 1.5, 3.0]
  attitude_pid:
    P: [6.42, 6.42, 4.82]
    D: [5.54, 5.54, 7.89]
    I: [1.85, 1.85, 0.11]
trajectory:
  kind: circle
  z: 1.0
  radius: 1.0
  omega: 0.5
  ramp_start: 10.0
  track_start: 15.0
  loops: 1
  yaw: 0.0
initial:
  position: [0.0, 0.0, 1.0]
sim:
  t_final: 40.0
  dt: 0.002          # integration step (RK4)
  control_dt: 0.002  # 500 Hz commands, as in the flight tests (section 2.4.1)
