"""Physical constants used across uavgames -- defined once, here."""

from __future__ import annotations

#: Standard gravity [m/s^2].  The seed uses g without a value; we take the
#: conventional 9.81 used by the AR.Drone literature (not 9.80665) and use it
#: everywhere.
G: float = 9.81
