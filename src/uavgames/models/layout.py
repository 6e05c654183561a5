"""The one named state layout of the Euler-angle quadrotor (seed 2.1-2.6).

All code indexes the 12-vector through these slices; no bare ``x[6:9]``
elsewhere.  Frame: Earth frame x-y-z with z **up** (gravity ``[0, 0, -g]``),
Euler angles (phi, theta, psi) of the yaw-pitch-roll 3-2-1 sequence, body
rates (p, q, r) in body axes.  See docs/architecture.md.
"""

from __future__ import annotations

POS = slice(0, 3)  #: position xi = (x, y, z) in the Earth frame [m]
VEL = slice(3, 6)  #: velocity V = d xi / dt in the Earth frame [m/s]
EULER = slice(6, 9)  #: Euler angles eta = (phi, theta, psi) [rad]
OMEGA = slice(9, 12)  #: body rates w_B = (p, q, r) [rad/s]
N_STATE = 12

X, Y, Z = 0, 1, 2
VX, VY, VZ = 3, 4, 5
PHI, THETA, PSI = 6, 7, 8
P, Q, R = 9, 10, 11

NAMES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")

#: Position and velocity together: what a formation link packet carries,
#: in the same order (so POS and VEL also index a packet).
POSVEL = slice(0, 6)
