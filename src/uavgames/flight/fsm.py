"""The flight state machine of seed section 2.4.2, one per vehicle, as pure logic (no I/O).

States: ``IDLE -> TAKEOFF -> HOVER -> TRACK_PATH -> SAFE_LAND -> IDLE``; ``EMERGENCY_LAND`` is
reachable from every airborne state.

* ``IDLE``: rotors stopped; a ``takeoff`` command starts ``TAKEOFF`` (the take-off time ``t0``).
* ``TAKEOFF``: climb to the hover point; within ``takeoff_tolerance`` of its height -> ``HOVER``.
* ``HOVER``: hold the hover point; ``track_after`` seconds after take-off (10 s in the seed) ->
  ``TRACK_PATH``.
* ``TRACK_PATH``: the formation controller; when the path ends (``track_until`` seconds after
  take-off) -> ``SAFE_LAND``.
* ``SAFE_LAND``: descend; at or below ``land_height`` (0.1 m: "descends to 0-0.1 m") the rotors
  stop -> ``IDLE``.
* ``EMERGENCY_LAND``: the rotors stop at once; -> ``IDLE`` on the ground.

Commands: ``land`` (any airborne state but the landings -> ``SAFE_LAND``), ``emergency`` (any
airborne state -> ``EMERGENCY_LAND``), ``hold`` (``TRACK_PATH`` -> ``HOVER`` at the current
position, and it stays there: the formation policy when another vehicle leaves, see
:mod:`uavgames.flight.master`).  Failsafe: motion capture silent for more than
``mocap_timeout`` seconds while airborne -> ``SAFE_LAND`` with ``blind = True`` (the master cannot
fly it without poses: it hands the landing to the vehicle).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

__all__ = ["FlightState", "FsmConfig", "Transition", "VehicleFsm", "AIRBORNE"]


class FlightState(str, Enum):
    IDLE = "IDLE"
    TAKEOFF = "TAKEOFF"
    HOVER = "HOVER"
    TRACK_PATH = "TRACK_PATH"
    SAFE_LAND = "SAFE_LAND"
    EMERGENCY_LAND = "EMERGENCY_LAND"


AIRBORNE = frozenset({FlightState.TAKEOFF, FlightState.HOVER, FlightState.TRACK_PATH, FlightState.SAFE_LAND,
                      FlightState.EMERGENCY_LAND})


@dataclass(frozen=True)
class FsmConfig:
    hover_height: float  #: height of the hover point [m]
    takeoff_tolerance: float = 0.1  #: [m]
    track_after: float = 10.0  #: TRACK_PATH this long after take-off [s] (seed 2.4.2)
    track_until: float = 40.0  #: the path ends this long after take-off [s]
    land_height: float = 0.1  #: SafeLand stops the rotors at or below this height [m]
    mocap_timeout: float = 0.5  #: [s]

    def __post_init__(self) -> None:
        if not self.track_until > self.track_after:
            raise ValueError(f"the path must end after TRACK_PATH starts: track_until = {self.track_until:g} s "
                             f"<= track_after = {self.track_after:g} s")
        if not self.hover_height > self.land_height:
            raise ValueError(f"hover height {self.hover_height:g} m must be above the landing height "
                             f"{self.land_height:g} m")


@dataclass(frozen=True)
class Transition:
    t: float
    source: FlightState
    target: FlightState
    reason: str

    def to_dict(self) -> dict:
        return {"t_s": self.t, "from": self.source.value, "to": self.target.value, "reason": self.reason}


@dataclass
class VehicleFsm:
    cfg: FsmConfig
    state: FlightState = FlightState.IDLE
    t_takeoff: float | None = None
    blind: bool = False  #: SAFE_LAND without poses (the vehicle lands itself)
    held: bool = False  #: HOVER on a ``hold`` command (stays there until ``land``)
    timeline: list[Transition] = field(default_factory=list)
    failsafes: list[dict] = field(default_factory=list)

    def _go(self, t: float, target: FlightState, reason: str) -> None:
        self.timeline.append(Transition(t, self.state, target, reason))
        self.state = target

    def command(self, t: float, name: str) -> bool:
        """Apply a command now; returns whether it changed the state."""
        s = self.state
        if name == "takeoff" and s is FlightState.IDLE:
            self.t_takeoff, self.blind, self.held = t, False, False
            self._go(t, FlightState.TAKEOFF, "takeoff command")
        elif name == "land" and s in (FlightState.TAKEOFF, FlightState.HOVER, FlightState.TRACK_PATH):
            self._go(t, FlightState.SAFE_LAND, "land command")
        elif name == "emergency" and s in AIRBORNE and s is not FlightState.EMERGENCY_LAND:
            self._go(t, FlightState.EMERGENCY_LAND, "emergency command")
        elif name == "hold" and s in (FlightState.TAKEOFF, FlightState.HOVER, FlightState.TRACK_PATH):
            if s is FlightState.TRACK_PATH:
                self._go(t, FlightState.HOVER, "hold: a vehicle left the formation")
            self.held = True
        else:
            return False
        return True

    def step(self, t: float, height: float | None, mocap_age: float) -> FlightState:
        """Advance on the latest height estimate (None before the first pose) and motion-capture age."""
        s, c = self.state, self.cfg
        if s in (FlightState.TAKEOFF, FlightState.HOVER, FlightState.TRACK_PATH) and mocap_age > c.mocap_timeout:
            self.blind = True
            self.failsafes.append({"t_s": t, "event": "mocap_silent", "age_s": mocap_age, "state": s.value})
            self._go(t, FlightState.SAFE_LAND, f"failsafe: no motion capture for {mocap_age:.3g} s")
            return self.state
        since = None if self.t_takeoff is None else t - self.t_takeoff
        if s is FlightState.TAKEOFF and height is not None and height >= c.hover_height - c.takeoff_tolerance:
            self._go(t, FlightState.HOVER, "hover height reached")
        elif s is FlightState.HOVER and since is not None and since >= c.track_until:
            self._go(t, FlightState.SAFE_LAND, "path finished (held)")
        elif s is FlightState.HOVER and not self.held and since is not None and since >= c.track_after:
            self._go(t, FlightState.TRACK_PATH, f"{c.track_after:g} s after take-off")
        elif s is FlightState.TRACK_PATH and since is not None and since >= c.track_until:
            self._go(t, FlightState.SAFE_LAND, "path finished")
        elif s in (FlightState.SAFE_LAND, FlightState.EMERGENCY_LAND) and height is not None \
                and height <= c.land_height and not self.blind:
            self._go(t, FlightState.IDLE, "on the ground: rotors stopped")
        return self.state

    def landed_blind(self, t: float) -> None:
        """The vehicle reports it disarmed after a blind landing -> ``IDLE``."""
        if self.state in (FlightState.SAFE_LAND, FlightState.EMERGENCY_LAND):
            self._go(t, FlightState.IDLE, "vehicle disarmed on the ground")
