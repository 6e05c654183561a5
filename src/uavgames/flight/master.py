"""The master of the software-in-the-loop flight stack (seed sections 2.4.1-2.4.2): it starts (or
connects to) one virtual vehicle per agent of a formation scenario, reads motion-capture poses,
runs a :class:`~uavgames.flight.fsm.VehicleFsm` per vehicle and the chapter-2 controllers at
500 Hz, and sends SET_ATTITUDE_TARGET set points over MAVLink 2 / UDP.

Formation policy when a vehicle leaves early (a failsafe, an emergency or a ground-station land
command): every other vehicle still in HOVER or TRACK_PATH switches to HOVER at its current
position (``hold``) and lands when the path would have ended.  Followers cannot keep the
formation without the poses of the vehicles they listen to, and holding is the state that needs
no neighbour; the planned landing keeps the end of the flight deterministic.

SIGINT / SIGTERM: every airborne vehicle goes to SAFE_LAND; the flight ends when all are IDLE (a
second signal stops the rotors of all at once: EMERGENCY_LAND).

Time: with ``time_scale = S`` every clock (the master's, the vehicles') runs S times wall time,
so a test can fly a 40 s flight in 40 / S s; the 500 Hz tick is 500 Hz of flight time.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uavgames.control.trajectory import Takeoff
from uavgames.errors import OutputError, ParameterError
from uavgames.flight.control import FormationSetpoints, PoseEstimator, setpoint
from uavgames.flight.frames import quat_from_ned, vec_from_ned
from uavgames.flight.fsm import FlightState, FsmConfig, VehicleFsm
from uavgames.flight.link import MavSocket, mavlink
from uavgames.flight.log import FlightLog

__all__ = ["FlyOptions", "VehicleReport", "FlightReport", "fly", "TICK_S", "MASTER_SYSTEM_ID"]

TICK_S = 0.002  #: 500 Hz of flight time
MASTER_SYSTEM_ID = 255
TAKEOFF_S = 3.0  #: take-off duration [s]
LAND_SPEED = 0.3  #: SafeLand descent [m/s]
ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
TELEMETRY_HZ = 10.0  #: ATTITUDE / LOCAL_POSITION_NED rate asked of the vehicles (the master flies on motion capture)
POSE_LOG_EVERY = 10  #: log every 10th motion-capture pose (10 Hz of 100 Hz)
#: datagrams read per socket per tick: a flood waits in the kernel (which drops what does not fit)
#: instead of starving the controllers (nominal traffic is a few datagrams per tick)
MAX_READ_PER_TICK = 200


@dataclass(frozen=True)
class FlyOptions:
    loss: float = 0.0  #: Bernoulli loss of every master <-> vehicle and mocap datagram
    jitter_ms: float = 0.0  #: uniform extra delay of every datagram [ms]
    gcs: tuple[str, int] | None = None  #: ground station address (telemetry mirror, land commands)
    time_scale: float = 1.0
    mocap_noise: float = 0.0  #: std of the motion-capture position noise [m]
    seed: int = 0
    track_until: float | None = None  #: default: the formation scenario's sim.t_final
    startup_timeout: float = 20.0  #: wall seconds to wait for every vehicle's first HEARTBEAT
    out_dir: Path = Path("out")
    #: vehicles already running (real ones, or started by hand): one (host, port) per agent, in the
    #: scenario's order (leader first); none are spawned then, and motion capture must stream to ``mocap_port``
    connect: tuple[tuple[str, int], ...] = ()
    mocap_port: int = 0  #: UDP port of the master's motion-capture socket (0: a free one)

    def __post_init__(self) -> None:
        if not 0.0 <= self.loss < 1.0:
            raise ParameterError(f"--loss must be in [0, 1); got {self.loss!r}")
        if not 0.0 <= self.jitter_ms <= 1000.0:
            raise ParameterError(f"--jitter-ms must be in [0, 1000]; got {self.jitter_ms!r}")
        if not 0.05 <= self.time_scale <= 20.0:
            raise ParameterError(f"--time-scale must be in [0.05, 20]; got {self.time_scale!r}")
        if self.mocap_noise < 0:
            raise ParameterError(f"--mocap-noise must be >= 0; got {self.mocap_noise!r}")
        if self.connect and (self.loss > 0 or self.jitter_ms > 0 or self.mocap_noise > 0):
            raise ParameterError("--loss, --jitter-ms and --mocap-noise simulate links and sensors of spawned "
                                 "vehicles; with --connect the links and the motion capture are real: remove them")
        if self.connect and not self.mocap_port:
            raise ParameterError("--connect needs --mocap-port: the port the motion-capture system streams to")


@dataclass
class _Vehicle:
    name: str
    system_id: int
    addr: tuple[str, int]  #: where the master sends (the vehicle, or its relay)
    fsm: VehicleFsm
    est: PoseEstimator = field(default_factory=PoseEstimator)
    proc: subprocess.Popen | None = None
    relays: tuple = ()
    armed: bool = False
    heard: bool = False
    sent: int = 0
    telemetry: int = 0
    mocap: int = 0
    vehicle_counters: dict = field(default_factory=dict)
    ref: object = None  #: the reference trajectory of TAKEOFF / SAFE_LAND (or a hold point)
    ref_t0: float = 0.0
    err2: float = 0.0
    n_err: int = 0
    last_cmd: float = -1.0
    counters_t: dict = field(default_factory=dict)  #: counter name -> when it last arrived (master clock)
    counters_final: bool = False  #: the vehicle's counters were read after its last set point


@dataclass(frozen=True)
class VehicleReport:
    name: str
    system_id: int
    final_state: str
    formation_rms_error_m: float | None
    timeline: list
    failsafes: list
    link: dict

    def to_dict(self) -> dict:
        return {"name": self.name, "system_id": self.system_id, "final_state": self.final_state,
                "formation_rms_error_m": self.formation_rms_error_m, "timeline": self.timeline,
                "failsafes": self.failsafes, "link": self.link}


@dataclass(frozen=True)
class FlightReport:
    scenario: str
    vehicles: list[VehicleReport]
    t_end_s: float
    exit_reason: str
    tick: dict
    log: str
    master_sockets: dict = field(default_factory=dict)  #: LinkStats of the master's own sockets

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "exit_reason": self.exit_reason, "t_end_s": self.t_end_s,
                "vehicles": [v.to_dict() for v in self.vehicles], "tick": self.tick, "log": self.log,
                "master_sockets": self.master_sockets}


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cmd(target: int, command: int, *params: float):
    p = list(params) + [0.0] * (7 - len(params))
    return mavlink.MAVLink_command_long_message(target, 1, command, 0, *p)


class _Master:
    def __init__(self, scn, opts: FlyOptions) -> None:
        self.scn, self.opts = scn, opts
        self.b = scn.to_domain()
        self.ctl = FormationSetpoints(self.b)
        self.hover = self.ctl.hover_points()
        self.track_until = float(opts.track_until if opts.track_until is not None else scn.sim.t_final)
        self.fsm_cfg = FsmConfig(hover_height=float(self.hover[:, 2].min()), track_until=self.track_until)
        self.sock = MavSocket(system_id=MASTER_SYSTEM_ID)
        self.mocap_sock = MavSocket(("127.0.0.1" if not opts.connect else "0.0.0.0", opts.mocap_port),
                                    system_id=MASTER_SYSTEM_ID)
        self.gcs_sock = MavSocket(system_id=MASTER_SYSTEM_ID) if opts.gcs else None
        self.stop_requests = 0
        self.vehicles: list[_Vehicle] = []
        self.by_id: dict[int, _Vehicle] = {}
        self.periods: list[float] = []
        self.computes: list[float] = []
        self.left_formation = False
        self.skipped = 0  #: ticks skipped because the loop was late
        self.stop = None  #: a StopSignal from the caller (see :func:`fly`)
        self.log: FlightLog | None = None  #: opened by :meth:`run`
        self.log_path: Path | None = None  #: set by :func:`fly`

    # ------------------------------------------------------------------ start-up
    def _relay(self, target, seed):
        from uavgames.flight.relay import LinkImpairment, LossyRelay

        imp = LinkImpairment.bernoulli(self.opts.loss, jitter_s=self.opts.jitter_ms / 1000.0 / self.opts.time_scale)
        r = LossyRelay(target, imp, seed=seed)
        r.start()
        return r

    def connect_vehicles(self) -> None:
        """Vehicles already running at the given addresses (system id = position in the scenario + 1)."""
        names = self.b.names
        if len(self.opts.connect) != len(names):
            raise ParameterError(f"--connect lists {len(self.opts.connect)} vehicles; scenario {self.scn.name!r} has "
                                 f"{len(names)} ({', '.join(names)}): give one address per agent, leader first")
        for i, (name, addr) in enumerate(zip(names, self.opts.connect)):
            v = _Vehicle(name, i + 1, addr, VehicleFsm(self.fsm_cfg))
            self.vehicles.append(v)
            self.by_id[v.system_id] = v

    def start_vehicles(self) -> None:
        if self.opts.connect:
            self.connect_vehicles()
            return
        impaired = self.opts.loss > 0 or self.opts.jitter_ms > 0
        for i, name in enumerate(self.b.names):
            sid = i + 1
            port = _free_port()
            mocap_to = self.mocap_sock.address
            relays = ()
            addr = ("127.0.0.1", port)
            if impaired:
                cmd_relay = self._relay(addr, self.opts.seed * 1000 + 2 * i)
                mocap_relay = self._relay(self.mocap_sock.address, self.opts.seed * 1000 + 2 * i + 1)
                addr, mocap_to, relays = cmd_relay.address, mocap_relay.address, (cmd_relay, mocap_relay)
            x, y, _ = self.hover[i]
            args = [sys.executable, "-m", "uavgames.flight.vehicle", "--system-id", str(sid), "--port", str(port),
                    "--mocap-to", f"{mocap_to[0]}:{mocap_to[1]}", "--start", repr(float(x)), repr(float(y)), "0",
                    "--time-scale", repr(self.opts.time_scale), "--seed", str(self.opts.seed * 100 + sid),
                    "--mocap-noise", repr(self.opts.mocap_noise), "--mass", repr(self.b.params.mass),
                    "--telemetry-rate", repr(TELEMETRY_HZ)]
            err_path = self.opts.out_dir / f"vehicle{sid}.log"  # never a pipe: a full pipe would stall the vehicle
            with open(err_path, "wb") as err:
                proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=err, stderr=err)
            v = _Vehicle(name, sid, addr, VehicleFsm(self.fsm_cfg), proc=proc, relays=relays)
            self.vehicles.append(v)
            self.by_id[sid] = v

    def wait_for_vehicles(self) -> None:
        deadline = time.monotonic() + self.opts.startup_timeout
        hb = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
        while not all(v.heard and v.est.count > 0 for v in self.vehicles):
            for v in self.vehicles:
                if v.proc is not None and v.proc.poll() is not None:
                    err_path = self.opts.out_dir / f"vehicle{v.system_id}.log"
                    err = err_path.read_text(errors="replace").strip().splitlines()[-1:] if err_path.exists() else []
                    raise OutputError(f"vehicle {v.name} (system {v.system_id}) exited at start-up with code "
                                      f"{v.proc.returncode}: {' '.join(err)}")
                self.sock.send(hb, v.addr)
            self._drain(0.0)
            if time.monotonic() > deadline:
                missing = [v.name for v in self.vehicles if not (v.heard and v.est.count > 0)]
                raise OutputError(f"no HEARTBEAT and motion capture from {', '.join(missing)} within "
                                  f"{self.opts.startup_timeout:g} s; check the vehicle processes and ports")
            self.sock.wait(0.05)

    # ------------------------------------------------------------------ I/O
    def _drain(self, t: float) -> None:
        for msg, _addr in self.mocap_sock.receive(MAX_READ_PER_TICK):
            v = self.by_id.get(msg.get_srcSystem())
            if v is None or msg.get_type() != "ATT_POS_MOCAP":
                continue
            pos = vec_from_ned(np.array([msg.x, msg.y, msg.z]))
            q = quat_from_ned(np.array(msg.q))
            v.est.update(msg.time_usec * 1e-6, pos, q, t_rx=t)
            v.mocap += 1
            if self.log is not None and v.mocap % POSE_LOG_EVERY == 0:
                self.log.pose(v.name, t, pos, q)
        for msg, _addr in self.sock.receive(MAX_READ_PER_TICK):
            v = self.by_id.get(msg.get_srcSystem())
            if v is None:
                continue
            kind = msg.get_type()
            v.telemetry += 1
            if kind == "HEARTBEAT":
                v.heard = True
                v.armed = bool(msg.base_mode & ARMED_FLAG)
            elif kind == "NAMED_VALUE_INT":
                name = msg.name.rstrip("\x00") if isinstance(msg.name, str) else str(msg.name)
                v.vehicle_counters[name] = msg.value
                v.counters_t[name] = t
            if self.gcs_sock is not None and kind in ("HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED"):
                self.gcs_sock.send_bytes(msg.get_msgbuf(), self.opts.gcs)
        if self.gcs_sock is not None:
            for msg, _addr in self.gcs_sock.receive(MAX_READ_PER_TICK // 4):
                if msg.get_type() == "COMMAND_LONG" and msg.command == mavlink.MAV_CMD_NAV_LAND:
                    v = self.by_id.get(msg.target_system)
                    if v is not None:
                        v.fsm.command(t, "land")
                    ack = mavlink.MAVLink_command_ack_message(msg.command, 0 if v is not None else 2)
                    self.gcs_sock.send(ack, self.opts.gcs)

    def _left(self, t: float, gone: _Vehicle, why: str) -> None:
        """Formation policy (module doc): the others hold."""
        self.log.event("failsafe", t, {"vehicle": gone.name, "event": "left formation", "why": why})
        self.left_formation = True
        for v in self.vehicles:
            if v is not gone and v.fsm.state in (FlightState.HOVER, FlightState.TRACK_PATH, FlightState.TAKEOFF):
                if v.fsm.command(t, "hold") or v.fsm.held:
                    v.ref, v.ref_t0 = ("hold", v.est.pos.copy()), t

    # ------------------------------------------------------------------ control
    def _reference(self, t: float, v: _Vehicle, i: int):
        """(pos, vel, acc) of the vehicle's reference in TAKEOFF / HOVER / SAFE_LAND."""
        s = v.fsm.state
        if s is FlightState.TAKEOFF:
            if not isinstance(v.ref, Takeoff):
                v.ref = Takeoff(z0=float(v.est.pos[2]), z1=float(self.hover[i, 2]), duration=TAKEOFF_S, t0=t,
                                xy=(float(self.hover[i, 0]), float(self.hover[i, 1])))
        elif s is FlightState.HOVER:
            if isinstance(v.ref, tuple) and v.ref[0] == "hold":
                p = v.ref[1]
                return p, np.zeros(3), np.zeros(3)
            return self.hover[i], np.zeros(3), np.zeros(3)
        elif s is FlightState.SAFE_LAND:
            if not (isinstance(v.ref, Takeoff) and v.ref.z1 < v.ref.z0):
                z0 = float(v.est.pos[2])
                v.ref = Takeoff(z0=z0, z1=0.0, duration=max(z0 / LAND_SPEED, 0.5), t0=t,
                                xy=(float(v.est.pos[0]), float(v.est.pos[1])))
        p, vel, a = (x[0] for x in v.ref(np.array([t])))
        return p, vel, a

    def control(self, t: float) -> None:
        pos = np.array([v.est.pos for v in self.vehicles])
        vel = np.array([v.est.vel for v in self.vehicles])
        tracking = [v.fsm.state is FlightState.TRACK_PATH for v in self.vehicles]
        forces = targets = None
        if any(tracking):
            tau = t - min(v.fsm.t_takeoff for v, tr in zip(self.vehicles, tracking) if tr)
            forces, targets = self.ctl.formation(tau, pos, vel)
        m, g = self.b.params.mass, self.b.params.g
        active, fs = [], []
        for i, v in enumerate(self.vehicles):
            s = v.fsm.state
            if s is FlightState.TRACK_PATH:
                f = forces[i]
                if i > 0:
                    e = pos[i] - targets[i]
                    v.err2 += float(e @ e)
                    v.n_err += 1
            elif s in (FlightState.TAKEOFF, FlightState.HOVER) or (s is FlightState.SAFE_LAND and not v.fsm.blind):
                f = self.ctl.track(pos[i], vel[i], *self._reference(t, v, i))
            else:
                continue
            active.append(v)
            fs.append(f)
        if not active:
            return
        q, thrust, eta = setpoint(np.array(fs), self.ctl.yaw, m, g)  # every vehicle in one call
        stamp = int(t * 1000) & 0xFFFFFFFF
        for j, v in enumerate(active):
            msg = mavlink.MAVLink_set_attitude_target_message(stamp, v.system_id, 1, 0b0000_0111, q[j].tolist(),
                                                              0.0, 0.0, 0.0, float(thrust[j]))
            self.sock.send(msg, v.addr)
            v.sent += 1
            if v.sent % 10 == 0:
                self.log.setpoint(v.name, t, {"state": v.fsm.state.value, "euler_des": eta[j].tolist(),
                                              "thrust": float(thrust[j])})

    def _commands(self, t: float, v: _Vehicle) -> None:
        """What the state asks the vehicle to do, repeated (at most 5 Hz) until its HEARTBEAT agrees."""
        s = v.fsm.state
        if t - v.last_cmd < 0.2:
            return
        want_armed = s in (FlightState.TAKEOFF, FlightState.HOVER, FlightState.TRACK_PATH) or \
            (s is FlightState.SAFE_LAND and not v.fsm.blind)
        if s is FlightState.SAFE_LAND and v.fsm.blind and v.armed:
            self.sock.send(_cmd(v.system_id, mavlink.MAV_CMD_NAV_LAND), v.addr)
        elif want_armed and not v.armed:
            self.sock.send(_cmd(v.system_id, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0), v.addr)
            if s is FlightState.TAKEOFF:
                self.sock.send(_cmd(v.system_id, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0,
                                    float(self.hover[0, 2])), v.addr)
        elif not want_armed and v.armed and not (s is FlightState.SAFE_LAND and v.fsm.blind):
            self.sock.send(_cmd(v.system_id, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 21196.0), v.addr)
        else:
            return
        v.last_cmd = t

    # ------------------------------------------------------------------ the loop
    def run(self, progress=None) -> FlightReport:
        S = self.opts.time_scale
        names = [v.name for v in self.vehicles]
        self.log = FlightLog(self.log_path, names)
        hb = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                               mavlink.MAV_STATE_ACTIVE, 3)
        n_seen = {id(v): 0 for v in self.vehicles}
        for v in self.vehicles:
            v.fsm.command(0.0, "takeoff")
        t0_wall = time.monotonic()
        k, last_hb, last_stats, prev_wall, exit_reason = 0, -1.0, 0.0, None, "landed"
        t_limit = self.track_until + 30.0
        while True:
            wall = time.monotonic()
            if prev_wall is not None:
                self.periods.append((wall - prev_wall) * S)
            prev_wall = wall
            t = k * TICK_S
            self._drain(t)
            if self.stop is not None and self.stop.is_set() and not self.stop_requests:
                self.stop_requests = 1
            if self.stop_requests:
                for v in self.vehicles:
                    if self.stop_requests == 1 and v.fsm.command(t, "land"):
                        self.log.event("failsafe", t, {"vehicle": v.name, "event": "signal", "action": "SAFE_LAND"})
                    elif self.stop_requests > 1 and v.fsm.command(t, "emergency"):
                        self.log.event("failsafe", t, {"vehicle": v.name, "event": "second signal",
                                                       "action": "EMERGENCY_LAND"})
                exit_reason = "interrupted"
            for v in self.vehicles:
                v.fsm.step(t, float(v.est.pos[2]) if v.est.count else None, v.est.age(t))
                last = v.fsm.timeline[-1] if v.fsm.timeline else None
                if v.fsm.blind and last is not None and not v.armed and t - last.t > 0.5:
                    v.fsm.landed_blind(t)  # the vehicle's HEARTBEAT says it disarmed after landing itself
                for tr in v.fsm.timeline[n_seen[id(v)]:]:
                    self.log.event("fsm/transition", tr.t, {"vehicle": v.name, **tr.to_dict()})
                    unplanned = tr.reason.startswith(("failsafe", "land command", "emergency command"))
                    if tr.target in (FlightState.SAFE_LAND, FlightState.EMERGENCY_LAND) and unplanned \
                            and self.stop_requests == 0:
                        self._left(t, v, tr.reason)
                n_seen[id(v)] = len(v.fsm.timeline)
                self._commands(t, v)
            self.control(t)
            if t - last_hb >= 1.0:
                for v in self.vehicles:
                    self.sock.send(hb, v.addr)
                if self.gcs_sock is not None:
                    self.gcs_sock.send(hb, self.opts.gcs)
                last_hb = t
            if t - last_stats >= 1.0:
                self.log.event("link/stats", t, {v.name: self._link(v) for v in self.vehicles})
                last_stats = t
                if progress is not None:
                    progress(min(1.0, t / (self.track_until + 5.0)))
            self.log.tick()
            self.computes.append((time.monotonic() - wall) * S)
            flown = all(v.fsm.t_takeoff is not None for v in self.vehicles)
            if flown and all(v.fsm.state is FlightState.IDLE for v in self.vehicles):
                break
            if t > t_limit:
                exit_reason = "time_limit"
                break
            # real time: wait for the next tick; when late, skip the missed ticks (never burst through
            # them, which would age every pose at once) and count them
            now_k = int((time.monotonic() - t0_wall) * S / TICK_S)
            if now_k > k + 1:
                self.skipped += now_k - k - 1
            k = max(k + 1, now_k)
            delay = t0_wall + k * TICK_S / S - time.monotonic()
            if delay > 0:
                self.sock.wait(delay)
        self._final_counters(t, t0_wall)
        return self._report(t, exit_reason)

    def _final_counters(self, t_end: float, t0_wall: float) -> None:
        """Set points stop at IDLE; wait (at most 4.5 s of flight time: the counters come once a second and
        may be lost on a lossy link) for each vehicle's ``sp_rx`` sent after the end, so ``setpoints_lost``
        compares final numbers."""
        S = self.opts.time_scale
        deadline = time.monotonic() + 4.5 / S
        while time.monotonic() < deadline and any(v.counters_t.get("sp_rx", -1.0) <= t_end + 0.01
                                                  for v in self.vehicles):
            self.sock.wait(0.02)
            self._drain((time.monotonic() - t0_wall) * S)
        for v in self.vehicles:
            v.counters_final = v.counters_t.get("sp_rx", -1.0) > t_end + 0.01

    def _link(self, v: _Vehicle) -> dict:
        c = v.vehicle_counters
        out = {"setpoints_sent": v.sent, "setpoints_received": c.get("sp_rx"), "vehicle_rx_ok": c.get("rx_ok"),
               "vehicle_rx_rejected": c.get("rx_bad"), "telemetry_received": v.telemetry, "mocap_received": v.mocap}
        if c.get("sp_rx") is not None:
            out["setpoints_lost"] = max(0, v.sent - int(c["sp_rx"]))
            out["counters_final"] = v.counters_final  #: False: the last counters were lost, the count is stale
        if v.relays:
            out["relay_command"] = v.relays[0].to_dict()
            out["relay_mocap"] = v.relays[1].to_dict()
        return out

    def _report(self, t: float, exit_reason: str) -> FlightReport:
        per = np.array(self.periods[1:] or [0.0]) * 1e3
        comp = np.array(self.computes or [0.0]) * 1e3
        tick = {"ticks": len(self.computes), "skipped": self.skipped, "period_p50_ms": float(np.percentile(per, 50)),
                "period_p99_ms": float(np.percentile(per, 99)), "compute_p50_ms": float(np.percentile(comp, 50)),
                "compute_p99_ms": float(np.percentile(comp, 99)), "time_scale": self.opts.time_scale,
                "note": "flight-time milliseconds (wall time x time_scale)"}
        reports = []
        for i, v in enumerate(self.vehicles):
            rms = float(np.sqrt(v.err2 / v.n_err)) if (i > 0 and v.n_err) else None
            reports.append(VehicleReport(v.name, v.system_id, v.fsm.state.value, rms,
                                         [tr.to_dict() for tr in v.fsm.timeline], list(v.fsm.failsafes), self._link(v)))
        socks = {"command": self.sock.stats.to_dict(), "mocap": self.mocap_sock.stats.to_dict()}
        if self.gcs_sock is not None:
            socks["gcs"] = self.gcs_sock.stats.to_dict()
        rep = FlightReport(self.scn.name, reports, t, exit_reason, tick, str(self.log_path), socks)
        self.log.close(rep.to_dict(), t)
        return rep

    def shutdown(self) -> None:
        for v in self.vehicles:
            if v.proc is not None and v.proc.poll() is None:
                v.proc.send_signal(signal.SIGTERM)
        for v in self.vehicles:
            if v.proc is not None:
                try:
                    v.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    v.proc.kill()
                    v.proc.wait(timeout=5)
            for r in v.relays:
                r.stop()
        for s in (self.sock, self.mocap_sock, self.gcs_sock):
            if s is not None:
                s.close()


def fly(scn, opts: FlyOptions, progress=None, *, stop=None) -> FlightReport:
    """Fly a formation scenario on virtual vehicles (module doc); writes ``<out>/<name>-flight.mcap``.

    ``stop``: a :class:`~uavgames.sim.guard.StopSignal` that requests the landing (the caller owns the
    signal handlers then, as :func:`uavgames.core.runner.run_to_folder` does); without it SIGINT /
    SIGTERM handlers are installed for the flight."""
    from uavgames.core.outputs import inside, safe_stem

    m = _Master(scn, opts)
    opts.out_dir.mkdir(parents=True, exist_ok=True)
    m.log_path = inside(opts.out_dir, f"{safe_stem(scn.name)}-flight.mcap")
    m.stop = stop
    previous = {}

    def on_signal(signum, frame):
        m.stop_requests += 1

    if stop is None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
    try:
        m.start_vehicles()
        socks = {"command": m.sock, "mocap": m.mocap_sock, "gcs": m.gcs_sock}
        print("uavgames fly: master sockets " + " ".join(f"{k}={s.address[0]}:{s.address[1]}" for k, s in socks.items()
                                                        if s is not None), file=sys.stderr, flush=True)
        m.wait_for_vehicles()
        return m.run(progress)
    finally:
        for sig, h in previous.items():
            signal.signal(sig, h)
        m.shutdown()
