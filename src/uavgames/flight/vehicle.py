"""Virtual vehicle: the chapter-2 quadrotor and its inner loop in real time, behind a MAVLink 2 UDP port.

Run as ``python -m uavgames.flight.vehicle --system-id N --port P`` (see ``--help``), or in-process
with :class:`VirtualVehicle` (``step()`` advances one tick, ``run()`` paces ticks in real time).

Physics (sim time, tick ``DT`` = 2 ms): every tick the inner loop :func:`attitude_control` (seed
(2.14)-(2.18), Table 1 gains, period ``DT``) gives rotor speeds, :func:`rotor_wrench` (2.19)-(2.20) the
thrust and torques, and one RK4 step of :func:`dynamics` (2.1)-(2.6) the new state (z-up frame); all three
run compiled (:func:`uavgames.sim.compiled.inner_loop`, :func:`~uavgames.sim.compiled.rigid_body_rk4`: the same
formulas, equal to the numpy functions to rounding).
Ground at ``z = 0``: on the ground and with ``mu - m g <= 0`` the vehicle is held (``z = 0``, velocity 0,
level, yaw kept, body rates 0, PID integrals reset); an airborne vehicle that reaches ``z <= 0`` is put
down the same way.  It starts on the ground DISARMED (rotors stopped: zero thrust and torque).  A
start above the ground (``--start X Y Z`` with ``Z > 0``) starts ARMED in OFFBOARD, hovering at rest,
with the set-point clock at 0: without set points it goes to FAILSAFE after 0.5 s and lands.

MAVLink in, on UDP 127.0.0.1:P (each datagram parsed by :class:`~uavgames.flight.link.MavSocket`;
malformed ones only count in ``stats.rejected``):

* HEARTBEAT from any sender registers its address as a peer (at most ``MAX_PEERS``); a new peer gets
  a HEARTBEAT at once.
* COMMAND_LONG / COMMAND_INT with ``target_system`` N or 0, each answered with COMMAND_ACK to its sender:
  ``MAV_CMD_COMPONENT_ARM_DISARM`` (param1 1: arm; 0: disarm, which stops the rotors at once, even
  airborne, with or without param2 = 21196; other values DENIED); ``MAV_CMD_NAV_TAKEOFF`` ACCEPTED
  (no action: the master flies the take-off with set points); ``MAV_CMD_NAV_LAND`` ACCEPTED (armed:
  mode LANDING; on the ground it disarms at once); anything else UNSUPPORTED.
* SET_ATTITUDE_TARGET with ``target_system`` N: ``q`` (NED, ``[w, x, y, z]``) -> z-up Euler angles
  ``eta_d`` (roll and pitch clipped to +-``MAX_TILT``); ``thrust`` clipped to [0, 1] means
  ``thrust * THRUST_MAX_WEIGHTS * m g`` newtons; the inner loop gets ``eta_d`` and (2.13)
  ``w_d' = mu_d / m - g c(phi_d) c(theta_d)``.  Type-mask bits 64 (thrust) and 128 (attitude) keep the
  previous value; a non-finite or zero quaternion or non-finite thrust is ignored.  Set points are kept
  while DISARMED (so a master may stream them before arming); in LANDING and FAILSAFE, and after a
  FAILSAFE until the next ARM command, they are counted but ignored (a lost link must not give the
  vehicle back to a master that may be stale).  An ARM command while armed in LANDING or FAILSAFE
  returns to OFFBOARD with a level hover set point stamped now.

On ARM from DISARMED the stored set point is kept if it is fresh (< 0.5 s old), else replaced by a
level, zero-thrust one (rotors idle at ``Omega_h / 2``, thrust ``m g / 4``: it stays on the ground).

Failsafe: armed in OFFBOARD, airborne, and no accepted set point for ``SETPOINT_TIMEOUT`` = 0.5 s of sim
time -> FAILSAFE: the LANDING controller (level, yaw held, vertical speed ``LAND_SPEED`` = 0.3 m/s down,
``mu_d = m g + m LAND_GAIN (v_d - v_z)``), disarm on touchdown.

MAVLink out, to every peer, rates in sim time: HEARTBEAT at 1 Hz (MAV_TYPE_QUADROTOR,
MAV_AUTOPILOT_GENERIC, base_mode = CUSTOM_MODE_ENABLED | SAFETY_ARMED when armed, custom_mode =
:class:`Mode`: 0 DISARMED, 1 OFFBOARD (armed), 2 LANDING, 3 FAILSAFE; system_status STANDBY / ACTIVE /
CRITICAL in FAILSAFE); at the telemetry rate ATTITUDE (NED roll, pitch, yaw in (-pi, pi], body rates in
forward-right-down axes) and LOCAL_POSITION_NED; once a second NAMED_VALUE_INT ``rx_ok`` (accepted
datagrams), ``rx_bad`` (rejected datagrams), ``sp_rx`` (SET_ATTITUDE_TARGET for N received, ignored ones
included).  ``time_boot_ms`` / ``time_usec`` are sim time.  With ``--mocap-to``: ATT_POS_MOCAP at the
mocap rate (true NED position plus seeded Gaussian noise of ``--mocap-noise`` metres per axis, true NED
quaternion), from the same socket (srcSystem N).

Real time: ``run`` paces ticks on ``time.monotonic`` (sim time = S x wall time), sleeps in ``select``
on the socket until the next tick (input that arrives meanwhile is handled at once), catches up in
bursts of at most ``MAX_BURST`` ticks per wake-up and counts a wake-up that hit the bound in
``overruns``.  It returns on ``stop_event``, or when no peer HEARTBEAT came for ``orphan_timeout``
seconds of wall time after the first one.  The command line exits 0 on SIGINT / SIGTERM and orphaning,
2 on bad arguments (one line on stderr).
"""

from __future__ import annotations

import argparse
import math
import signal
import socket
import sys
import threading
import time
from enum import IntEnum

import numpy as np

from uavgames.control.attitude import AttitudePID, wrap_angle
from uavgames.flight.frames import euler_to_ned, quat_from_ned, quat_to_ned, vec_to_ned
from uavgames.flight.link import MavSocket, mavlink
from uavgames.models.layout import EULER, N_STATE, OMEGA, PHI, POS, PSI, THETA, VEL, VZ, Z
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.models.rotations import euler_to_quat, quat_to_euler
from uavgames.sim.compiled import constants, inner_loop, pid_gains, rigid_body_rk4

__all__ = [
    "DT",
    "HOVER_THRUST",
    "LAND_SPEED",
    "MAX_TILT",
    "SETPOINT_TIMEOUT",
    "THRUST_MAX",
    "THRUST_MAX_WEIGHTS",
    "Mode",
    "VirtualVehicle",
    "main",
]

DT = 0.002  #: physics and inner-loop tick [s of sim time] (500 Hz)
THRUST_MAX_WEIGHTS = 2.0  #: full normalised thrust (1.0) in weights: THRUST_MAX = 2 m g for the vehicle's mass
THRUST_MAX = THRUST_MAX_WEIGHTS * QuadrotorParams().weight  #: [N] for the default mass 0.467 kg (9.16 N)
HOVER_THRUST = 1.0 / THRUST_MAX_WEIGHTS  #: normalised thrust that hovers level (0.5, any mass)
SETPOINT_TIMEOUT = 0.5  #: set-point silence [s sim] that makes an airborne OFFBOARD vehicle go FAILSAFE
LAND_SPEED = 0.3  #: descent speed of LANDING / FAILSAFE [m/s]
LAND_GAIN = 2.0  #: vertical-speed gain of LANDING / FAILSAFE [1/s]
MAX_TILT = math.radians(45.0)  #: roll / pitch set points are clipped to +-MAX_TILT [rad]
MAX_BURST = 50  #: most ticks per wake-up when catching up
MAX_DRAIN = 256  #: most datagrams read per poll (a flood cannot stall the physics)
MAX_PEERS = 16
FORCE_DISARM = 21196.0  #: param2 magic of a forced disarm (accepted but not required)
_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
_ACCEPTED = mavlink.MAV_RESULT_ACCEPTED


class Mode(IntEnum):
    """HEARTBEAT custom_mode."""

    DISARMED = 0
    OFFBOARD = 1  #: armed, following SET_ATTITUDE_TARGET
    LANDING = 2  #: MAV_CMD_NAV_LAND: level descent, disarm on touchdown
    FAILSAFE = 3  #: set points lost while airborne: as LANDING; set points ignored until re-armed


def _rate(name: str, hz: float) -> float:
    hz = float(hz)
    if not (0.0 < hz <= 1.0 / DT):
        raise ValueError(f"{name} must be in (0, {1.0 / DT:g}] Hz (the physics tick rate), got {hz!r}")
    return hz


class VirtualVehicle:
    """One simulated quadrotor with its MAVLink endpoint (see the module doc for the contract).

    ``port`` 0 binds a free port (:attr:`address`).  ``mocap_to`` is ``(host, port)`` or ``None``.
    Invalid options raise ``ValueError``; a port in use raises ``OSError``.
    """

    def __init__(self, system_id: int = 1, port: int = 0, *, mocap_to: tuple[str, int] | None = None,
                 mocap_noise: float = 0.0, mocap_rate: float = 100.0, telemetry_rate: float = 50.0,
                 start=(0.0, 0.0, 0.0), time_scale: float = 1.0, orphan_timeout: float = 5.0,
                 seed: int | None = None, mass: float | None = None, host: str = "127.0.0.1") -> None:
        if not 1 <= int(system_id) <= 255:
            raise ValueError(f"system id must be in 1..255, got {system_id}")
        if not 0 <= int(port) <= 65535:
            raise ValueError(f"port must be in 0..65535, got {port}")
        self.system_id = int(system_id)
        self.mocap_rate = _rate("mocap rate", mocap_rate)
        self.telemetry_rate = _rate("telemetry rate", telemetry_rate)
        self.mocap_noise = float(mocap_noise)
        if not (self.mocap_noise >= 0.0 and math.isfinite(self.mocap_noise)):
            raise ValueError(f"mocap noise must be a finite sigma >= 0 [m], got {mocap_noise!r}")
        self.time_scale = float(time_scale)
        if not (self.time_scale > 0.0 and math.isfinite(self.time_scale)):
            raise ValueError(f"time scale must be a finite number > 0, got {time_scale!r}")
        self.orphan_timeout = float(orphan_timeout)
        if not (self.orphan_timeout >= 0.0 and math.isfinite(self.orphan_timeout)):
            raise ValueError(f"orphan timeout must be >= 0 s (0 disables), got {orphan_timeout!r}")
        start = np.asarray(start, dtype=float).ravel()
        if start.shape != (3,) or not np.all(np.isfinite(start)) or start[2] < 0.0:
            raise ValueError(f"start must be 3 finite numbers X Y Z (z-up) with Z >= 0, got {start.tolist()}")
        self.params = QuadrotorParams() if mass is None else QuadrotorParams(mass=float(mass))
        self.pid = AttitudePID()
        # the inner loop and the RK4 step run compiled (sim.compiled: the formulas of attitude_control,
        # rotor_wrench and rk4_step(dynamics), checked against them in tests/flight/test_vehicle_compiled.py)
        self._consts = constants(self.params)
        self._gains = pid_gains(self.pid)
        # load (or compile) both now: a first call in flight would stall the vehicle past the mocap failsafe
        self._no_dw = np.zeros((1, 6))
        inner_loop(np.zeros((1, N_STATE)), np.zeros((1, 3)), np.zeros(1), np.zeros((1, 6)), True, *self._gains, DT,
                   self._consts)
        rigid_body_rk4(np.zeros((1, N_STATE)), np.zeros(1), np.zeros((1, 3)), self._no_dw, DT, 1, self._consts)
        self.thrust_max = THRUST_MAX_WEIGHTS * self.params.weight  #: [N] thrust of a set point's 1.0
        self.mocap_to = None
        if mocap_to is not None:
            self.mocap_to = (socket.gethostbyname(mocap_to[0]), int(mocap_to[1]))
        self.rng = np.random.default_rng(seed)
        self.link = MavSocket((host, int(port)), system_id=self.system_id)
        self.stats = self.link.stats
        # state (z-up, layout uavgames.models.layout)
        self.x = np.zeros(N_STATE)
        self.x[POS] = start
        self.ticks = 0
        self.on_ground = bool(start[2] == 0.0)
        self._reset_attitude()
        self.rotor = np.zeros(4)
        self.mu = 0.0
        self.tau = np.zeros(3)
        self.mode = Mode.DISARMED
        self.failsafe_latched = False
        self.sp_eta = np.zeros(3)
        self.sp_thrust = 0.0
        self.sp_time = -math.inf
        self.land_yaw = 0.0
        # counters
        self.sp_rx = 0
        self.sp_ignored = 0
        self.overruns = 0
        self.handler_errors = 0  #: valid messages whose handling raised (absurd field values)
        self.touchdowns = 0
        self.last_touchdown_speed = 0.0
        self.peers: dict[tuple[str, int], float] = {}
        self.last_peer_heartbeat: float | None = None  # wall time (monotonic)
        if not self.on_ground:
            self.mode = Mode.OFFBOARD
            self.sp_thrust = HOVER_THRUST
            self.sp_time = 0.0

    # ------------------------------------------------------------------ properties
    @property
    def t(self) -> float:
        """Sim time [s]."""
        return self.ticks * DT

    @property
    def address(self) -> tuple[str, int]:
        return self.link.address

    @property
    def armed(self) -> bool:
        return self.mode is not Mode.DISARMED

    def close(self) -> None:
        self.link.close()

    # ------------------------------------------------------------------ ticks
    def step(self) -> None:
        """One tick: read input, advance the physics by DT, send what is due."""
        self.poll()
        self._physics()
        self.ticks += 1
        self._send_due()

    def poll(self) -> int:
        """Handle the datagrams waiting now (at most MAX_DRAIN); returns the messages handled."""
        msgs = self.link.receive(MAX_DRAIN)
        for msg, addr in msgs:
            try:
                self._handle(msg, addr)
            except Exception:  # noqa: BLE001 - a valid frame with absurd fields must not stop the vehicle
                self.handler_errors += 1
        return len(msgs)

    def _physics(self) -> None:
        p, x = self.params, self.x
        if self.mode is Mode.OFFBOARD and not self.on_ground and self.t - self.sp_time > SETPOINT_TIMEOUT:
            self._start_landing(Mode.FAILSAFE)
        if self.mode is Mode.DISARMED:
            self.rotor = np.zeros(4)
            self._reset_attitude()
            mu, tau = 0.0, np.zeros(3)  # rotor_wrench of stopped rotors
        else:
            if self.mode is Mode.OFFBOARD:
                eta_d, thrust_n = self.sp_eta, self.sp_thrust * self.thrust_max
            else:  # LANDING / FAILSAFE
                eta_d = np.array([0.0, 0.0, self.land_yaw])
                thrust_n = p.mass * (p.g + LAND_GAIN * (-LAND_SPEED - x[VZ]))
                thrust_n = min(max(thrust_n, 0.0), self.thrust_max)
            wdot_d = thrust_n / p.mass - p.g * math.cos(eta_d[0]) * math.cos(eta_d[1])  # (2.13)
            rotor, mu, tau = inner_loop(x[None], np.asarray(eta_d, dtype=float)[None], np.array([wdot_d]),
                                        self._att_mem, self._att_first, *self._gains, DT, self._consts)
            self.rotor, mu, tau = rotor[0], mu[0], tau[0]  # attitude_control, rotor_wrench
            self._att_first = False
        self.mu, self.tau = float(mu), tau
        if self.on_ground and self.mu - p.weight <= 0.0:
            self._hold_on_ground()
            return
        new = rigid_body_rk4(x[None], np.array([self.mu]), tau[None], self._no_dw, DT, 1, self._consts)[0]  # rk4_step
        if not np.all(np.isfinite(new)):  # cannot happen with finite inputs; never propagate NaN
            self.mode = Mode.DISARMED
            new = x.copy()
            new[Z] = 0.0
        self.x = new
        if new[Z] <= 0.0:
            self.touchdowns += 1
            self.last_touchdown_speed = float(-new[VZ])
            self._hold_on_ground()
        else:
            self.on_ground = False

    def _reset_attitude(self) -> None:
        """The inner loop's memory cleared (``AttitudeState.zeros()``): PID integrals and previous command."""
        self._att_mem = np.zeros((1, 6))
        self._att_first = True

    def _hold_on_ground(self) -> None:
        x = self.x
        x[Z] = 0.0
        x[VEL] = 0.0
        x[PHI] = x[THETA] = 0.0
        x[OMEGA] = 0.0
        self.on_ground = True
        self._reset_attitude()
        if self.mode in (Mode.LANDING, Mode.FAILSAFE):
            self.mode = Mode.DISARMED
            self.rotor = np.zeros(4)

    def _start_landing(self, mode: Mode) -> None:
        self.mode = mode
        self.land_yaw = float(self.x[PSI])
        if mode is Mode.FAILSAFE:
            self.failsafe_latched = True

    # ------------------------------------------------------------------ input
    def _handle(self, msg, addr) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.last_peer_heartbeat = time.monotonic()
            if addr not in self.peers and len(self.peers) < MAX_PEERS:
                self.peers[addr] = self.last_peer_heartbeat
                self.link.send(self._heartbeat_msg(), addr)
            elif addr in self.peers:
                self.peers[addr] = self.last_peer_heartbeat
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            if msg.target_system in (0, self.system_id):
                result = self._command(int(msg.command), float(msg.param1), float(msg.param2))
                ack = mavlink.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(),
                                                          msg.get_srcComponent())
                self.link.send(ack, addr)
        elif kind == "SET_ATTITUDE_TARGET" and msg.target_system == self.system_id:
            self._set_point(msg)

    def _command(self, command: int, p1: float, p2: float) -> int:
        if command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if p1 == 1.0:
                self._arm()
            elif p1 == 0.0:  # kill: rotors stop now, even airborne (param2 FORCE_DISARM not required)
                self.mode = Mode.DISARMED
                self.rotor = np.zeros(4)
                self._reset_attitude()
            else:
                return mavlink.MAV_RESULT_DENIED
            return _ACCEPTED
        if command == mavlink.MAV_CMD_NAV_TAKEOFF:
            return _ACCEPTED
        if command == mavlink.MAV_CMD_NAV_LAND:
            if self.armed and self.mode is not Mode.FAILSAFE:
                self._start_landing(Mode.LANDING)
            return _ACCEPTED
        return mavlink.MAV_RESULT_UNSUPPORTED

    def _arm(self) -> None:
        self.failsafe_latched = False
        if self.mode is Mode.OFFBOARD:
            return
        if self.mode in (Mode.LANDING, Mode.FAILSAFE):  # resume offboard: level hover, clock restarted
            self.sp_eta = np.array([0.0, 0.0, self.x[PSI]])
            self.sp_thrust, self.sp_time = HOVER_THRUST, self.t
        elif self.t - self.sp_time >= SETPOINT_TIMEOUT:  # stale: level, idle
            self.sp_eta = np.array([0.0, 0.0, self.x[PSI]])
            self.sp_thrust = 0.0
        self.mode = Mode.OFFBOARD
        self._reset_attitude()

    def _set_point(self, msg) -> None:
        self.sp_rx += 1
        if self.failsafe_latched or self.mode in (Mode.LANDING, Mode.FAILSAFE):
            self.sp_ignored += 1
            return
        mask = int(msg.type_mask)
        eta, thrust = self.sp_eta, self.sp_thrust
        if not mask & mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE:
            q = np.asarray(msg.q, dtype=float)
            n = float(np.linalg.norm(q))
            if not (math.isfinite(n) and n > 1e-6):
                self.sp_ignored += 1
                return
            eta = quat_to_euler(quat_from_ned(q / n))
            eta[:2] = np.clip(eta[:2], -MAX_TILT, MAX_TILT)
        if not mask & mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE:
            thrust = float(msg.thrust)
            if not math.isfinite(thrust):
                self.sp_ignored += 1
                return
            thrust = min(max(thrust, 0.0), 1.0)
        self.sp_eta, self.sp_thrust, self.sp_time = eta, thrust, self.t

    # ------------------------------------------------------------------ output
    def _heartbeat_msg(self):
        base = _CUSTOM | (_ARMED if self.armed else 0)
        status = {Mode.DISARMED: mavlink.MAV_STATE_STANDBY, Mode.FAILSAFE: mavlink.MAV_STATE_CRITICAL}.get(
            self.mode, mavlink.MAV_STATE_ACTIVE)
        return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_GENERIC,
                                                 base, int(self.mode), status, 3)

    def _broadcast(self, msg) -> None:
        data = self.link.pack(msg)
        for addr in self.peers:
            self.link.send_bytes(data, addr)

    def _crossed(self, rate: float) -> bool:
        """True on the tick where sim time crosses a multiple of 1/rate."""
        return int(self.ticks * DT * rate + 1e-9) != int((self.ticks - 1) * DT * rate + 1e-9)

    def _send_due(self) -> None:
        ms = round(self.t * 1000.0)
        if self.peers:
            if self._crossed(1.0):
                self._broadcast(self._heartbeat_msg())
                for name, value in ((b"rx_ok", self.stats.received), (b"rx_bad", self.stats.rejected),
                                    (b"sp_rx", self.sp_rx)):
                    self._broadcast(mavlink.MAVLink_named_value_int_message(ms, name, min(value, 2**31 - 1)))
            if self._crossed(self.telemetry_rate):
                x = self.x
                rpy = euler_to_ned(x[EULER])
                rates = vec_to_ned(x[OMEGA])  # forward-left-up body axes -> forward-right-down
                self._broadcast(mavlink.MAVLink_attitude_message(ms, rpy[0], rpy[1], float(wrap_angle(rpy[2])),
                                                                 rates[0], rates[1], rates[2]))
                pos, vel = vec_to_ned(x[POS]), vec_to_ned(x[VEL])
                self._broadcast(mavlink.MAVLink_local_position_ned_message(ms, *pos.tolist(), *vel.tolist()))
        if self.mocap_to is not None and self._crossed(self.mocap_rate):
            pos = vec_to_ned(self.x[POS])
            if self.mocap_noise > 0.0:
                pos = pos + self.rng.normal(0.0, self.mocap_noise, 3)
            q = quat_to_ned(euler_to_quat(self.x[EULER]))
            msg = mavlink.MAVLink_att_pos_mocap_message(round(self.t * 1e6), q.tolist(), *pos.tolist(),
                                                        [math.nan] + [0.0] * 20)
            self.link.send(msg, self.mocap_to)

    # ------------------------------------------------------------------ real time
    def orphaned(self, now: float | None = None) -> bool:
        if self.orphan_timeout <= 0.0 or self.last_peer_heartbeat is None:
            return False
        return (time.monotonic() if now is None else now) - self.last_peer_heartbeat > self.orphan_timeout

    def run(self, stop_event: threading.Event | None = None) -> str:
        """Tick in real time until ``stop_event`` is set ("stopped") or the vehicle is orphaned ("orphaned")."""
        wall0, ticks0 = time.monotonic(), self.ticks
        tick_wall = DT / self.time_scale
        while True:
            if stop_event is not None and stop_event.is_set():
                return "stopped"
            now = time.monotonic()
            if self.orphaned(now):
                return "orphaned"
            due = int((now - wall0) / tick_wall + 1e-9) - (self.ticks - ticks0)
            if due > 0:
                if due > MAX_BURST:
                    self.overruns += 1
                for _ in range(min(due, MAX_BURST)):
                    self.step()
                continue
            next_wall = wall0 + (self.ticks - ticks0 + 1) * tick_wall
            if self.link.wait(min(next_wall - now, 0.05)):
                self.poll()


# ---------------------------------------------------------------------- command line
class _ArgError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block, no SystemExit
        raise _ArgError(message)


def _host_port(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT with PORT in 1..65535, got {text!r}")
    return host, int(port)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="uavgames vehicle", description="Virtual quadrotor (chapter-2 model and inner loop) "
                 "behind a MAVLink 2 UDP port on 127.0.0.1; see the module doc of uavgames.flight.vehicle.")
    ap.add_argument("--system-id", type=int, required=True, help="MAVLink system id, 1..255")
    ap.add_argument("--port", type=int, required=True, help="UDP port to listen on (0: a free one, printed)")
    ap.add_argument("--mocap-to", type=_host_port, metavar="HOST:PORT", help="send ATT_POS_MOCAP there")
    ap.add_argument("--mocap-noise", type=float, default=0.0, metavar="SIGMA_M", help="position noise [m]")
    ap.add_argument("--mocap-rate", type=float, default=100.0, metavar="HZ", help="sim time (default 100)")
    ap.add_argument("--telemetry-rate", type=float, default=50.0, metavar="HZ", help="sim time (default 50)")
    ap.add_argument("--start", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
                    help="start position, z-up [m] (default 0 0 0: on the ground; Z > 0: armed, hovering)")
    ap.add_argument("--time-scale", type=float, default=1.0, metavar="S", help="sim time = S x wall time")
    ap.add_argument("--orphan-timeout", type=float, default=5.0, metavar="SEC",
                    help="exit after SEC s (wall) without a peer HEARTBEAT, once one came (0: never)")
    ap.add_argument("--seed", type=int, default=None, metavar="K", help="seed of the mocap noise")
    ap.add_argument("--mass", type=float, default=None, metavar="KG", help="vehicle mass (default 0.467)")
    return ap


def main(argv=None) -> int:
    """Command-line entry point (``uavgames vehicle``); returns the exit code."""
    prog = "uavgames vehicle"
    try:
        args = _parser().parse_args(argv)
        vehicle = VirtualVehicle(args.system_id, args.port, mocap_to=args.mocap_to, mocap_noise=args.mocap_noise,
                                 mocap_rate=args.mocap_rate, telemetry_rate=args.telemetry_rate, start=args.start,
                                 time_scale=args.time_scale, orphan_timeout=args.orphan_timeout, seed=args.seed,
                                 mass=args.mass)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (_ArgError, ValueError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{prog}: error: cannot open the UDP port: {exc}", file=sys.stderr)
        return 1
    stop = threading.Event()

    def _on_signal(signum, frame):
        stop.set()

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    host, port = vehicle.address
    print(f"vehicle {vehicle.system_id} listening on {host}:{port}", flush=True)
    try:
        reason = vehicle.run(stop)
    finally:
        vehicle.close()
    print(f"{prog}: {reason} at t = {vehicle.t:.3f} s (sim); rx_ok {vehicle.stats.received}, rx_bad "
          f"{vehicle.stats.rejected}, sp_rx {vehicle.sp_rx}, overruns {vehicle.overruns}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
