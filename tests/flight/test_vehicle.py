"""The virtual vehicle's MAVLink contract (uavgames.flight.vehicle), on loopback UDP.

Physics tests drive ``VirtualVehicle.step()`` from the test (deterministic: sim time advances only
when the test says so, the I/O still goes through real sockets); real-time tests run ``run()`` in a
thread; the command line and the signals run ``python -m uavgames.flight.vehicle`` as a subprocess.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from uavgames.flight.frames import quat_to_ned
from uavgames.flight.link import MavSocket, mavlink
from uavgames.flight.vehicle import DT, HOVER_THRUST, LAND_SPEED, THRUST_MAX, Mode, VirtualVehicle, main
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.models.rotations import euler_to_quat, quat_to_euler

SYS = 7


class Client:
    """A ground station on its own socket; keeps every message it received, by type."""

    def __init__(self):
        self.link = MavSocket(system_id=255, component_id=190)
        self.got: dict[str, list] = {}

    def send(self, msg, addr):
        self.link.send(msg, addr)

    def pump(self):
        for msg, _ in self.link.receive():
            self.got.setdefault(msg.get_type(), []).append(msg)

    def wait_for(self, kind, timeout=3.0, pred=lambda m: True):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.pump()
            hits = [m for m in self.got.get(kind, []) if pred(m)]
            if hits:
                return hits[-1]
            self.link.wait(0.02)
        raise AssertionError(f"no {kind} within {timeout} s; got {sorted(self.got)}")

    def last(self, kind):
        self.pump()
        return self.got[kind][-1]

    def close(self):
        self.link.close()


def heartbeat():
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)


def command(cmd, p1=0.0, p2=0.0, target=SYS):
    return mavlink.MAVLink_command_long_message(target, 1, cmd, 0, p1, p2, 0, 0, 0, 0, 0)


def setpoint(roll=0.0, pitch=0.0, yaw=0.0, thrust=HOVER_THRUST, target=SYS):
    """SET_ATTITUDE_TARGET from NED Euler angles (the quaternion is NED's own ZYX one)."""
    q = euler_to_quat([roll, pitch, yaw])
    return mavlink.MAVLink_set_attitude_target_message(0, target, 1, 7, q.tolist(), 0, 0, 0, thrust)


@pytest.fixture
def rig():
    made = []

    def make(**kw):
        v = VirtualVehicle(SYS, 0, **kw)
        c = Client()
        c.send(heartbeat(), v.address)
        made.append((v, c))
        return v, c

    yield make
    for v, c in made:
        v.close()
        c.close()


def fly(v, c, seconds, sp=None, every=10):
    """Step the vehicle for ``seconds`` of sim time, sending ``sp`` every ``every`` ticks (20 ms)."""
    for k in range(round(seconds / DT)):
        if sp is not None and k % every == 0:
            c.send(sp, v.address)
        v.step()
    c.pump()


def ned(c):
    m = c.last("LOCAL_POSITION_NED")
    return np.array([m.x, m.y, m.z]), np.array([m.vx, m.vy, m.vz])


def ack_of(c, cmd):
    return c.wait_for("COMMAND_ACK", 1.0, lambda m: m.command == cmd)


def test_heartbeat_answered_with_heartbeat_and_telemetry(rig):
    v, c = rig(time_scale=4.0)
    stop = threading.Event()
    th = threading.Thread(target=v.run, args=(stop,), daemon=True)
    th.start()
    try:
        hb = c.wait_for("HEARTBEAT", 1.0)
        assert hb.get_srcSystem() == SYS
        assert (hb.type, hb.autopilot) == (mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_GENERIC)
        assert hb.custom_mode == Mode.DISARMED and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        c.wait_for("NAMED_VALUE_INT", 2.0, lambda m: m.name == "sp_rx")
        time.sleep(0.3)
        c.pump()
    finally:
        stop.set()
        th.join(2.0)
    assert not th.is_alive()
    pos = c.got["LOCAL_POSITION_NED"]
    span = (pos[-1].time_boot_ms - pos[0].time_boot_ms) / 1000.0
    assert span > 1.0 and abs(len(pos) - 1 - 50.0 * span) <= 2  # 50 Hz of sim time
    assert len(c.got["ATTITUDE"]) >= len(pos) - 2
    assert np.allclose([pos[-1].x, pos[-1].y, pos[-1].z], 0.0)  # on the ground at the origin
    names = {m.name: m.value for m in c.got["NAMED_VALUE_INT"]}
    assert names["rx_ok"] >= 1 and names["rx_bad"] == 0 and names["sp_rx"] == 0


def test_realtime_pacing_and_time_scale(rig):
    for scale in (1.0, 5.0):
        v, _c = rig(time_scale=scale)
        stop = threading.Event()
        th = threading.Thread(target=v.run, args=(stop,), daemon=True)
        t0 = time.monotonic()
        th.start()
        time.sleep(0.6)
        stop.set()
        th.join(2.0)
        wall = time.monotonic() - t0
        assert not th.is_alive()
        assert v.t == pytest.approx(scale * wall, rel=0.1, abs=0.03)
        assert v.overruns == 0


def test_commands_are_acknowledged(rig):
    v, c = rig()
    c.send(command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.5), v.address)
    c.send(command(31010), v.address)
    c.send(command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, target=SYS + 1), v.address)  # not ours: no ACK
    v.step()
    assert ack_of(c, mavlink.MAV_CMD_COMPONENT_ARM_DISARM).result == mavlink.MAV_RESULT_DENIED
    assert ack_of(c, 31010).result == mavlink.MAV_RESULT_UNSUPPORTED
    assert len(c.got["COMMAND_ACK"]) == 2 and v.mode is Mode.DISARMED
    c.send(command(mavlink.MAV_CMD_NAV_TAKEOFF), v.address)
    c.send(command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, target=0), v.address)  # broadcast
    v.step()
    assert ack_of(c, mavlink.MAV_CMD_NAV_TAKEOFF).result == mavlink.MAV_RESULT_ACCEPTED
    assert c.got["COMMAND_ACK"][-1].result == mavlink.MAV_RESULT_ACCEPTED
    assert v.mode is Mode.OFFBOARD
    c.send(setpoint(thrust=0.9, target=SYS + 1), v.address)  # another vehicle's set point
    fly(v, c, 1.0)
    assert v.sp_rx == 0 and v.on_ground and v.x[2] == 0.0  # armed, idle: stays on the ground
    hb = c.last("HEARTBEAT")
    assert hb.custom_mode == Mode.OFFBOARD and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def take_off_and_hover(v, c):
    c.send(command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0), v.address)
    fly(v, c, 1.0, setpoint(thrust=0.55))
    assert not v.on_ground
    fly(v, c, 1.0, setpoint(thrust=0.45))
    fly(v, c, 0.5, setpoint())
    return ned(c)


def test_take_off_then_hover_set_point_holds_height(rig):
    v, c = rig()
    p0, _v0 = take_off_and_hover(v, c)
    assert -p0[2] > 0.5  # NED z = -height
    fly(v, c, 2.0, setpoint())
    p1, v1 = ned(c)
    assert abs(p1[2] - p0[2]) < 0.15 and abs(v1[2]) < 0.1
    assert np.hypot(*p1[:2]) < 0.01
    assert v.thrust_max == pytest.approx(THRUST_MAX) and v.sp_rx == 225


@pytest.mark.parametrize("roll, pitch, axis, sign", [(0.0, -0.15, 0, +1), (0.0, 0.15, 0, -1),
                                                     (0.15, 0.0, 1, +1), (-0.15, 0.0, 1, -1)])
def test_tilt_accelerates_in_the_ned_direction(rig, roll, pitch, axis, sign):
    """NED pitch > 0 is nose UP (body x towards -z_NED), so it accelerates to -x (south); NED pitch < 0
    (nose down) to +x (north).  NED roll > 0 (right side down) accelerates to +y (east).  In the z-up model
    theta = -pitch_ned > 0 tilts the thrust to +x: ``dynamics`` gives x'' = mu/m s(theta)."""
    v, c = rig(start=(0.0, 0.0, 3.0), mocap_to=None)
    thrust = HOVER_THRUST / (math.cos(roll) * math.cos(pitch))
    fly(v, c, 1.5, setpoint(roll, pitch, 0.0, thrust))
    _, vel = ned(c)
    assert sign * vel[axis] > 0.5
    assert abs(vel[1 - axis]) < 0.05 * abs(vel[axis])
    att = c.last("ATTITUDE")
    assert att.roll == pytest.approx(roll, abs=0.02) and att.pitch == pytest.approx(pitch, abs=0.02)
    assert abs(att.yaw) < 0.02
    assert v.x[6] == pytest.approx(roll, abs=0.02) and v.x[7] == pytest.approx(-pitch, abs=0.02)  # z-up


def test_failsafe_after_half_a_second_lands_and_disarms(rig):
    v, c = rig()
    take_off_and_hover(v, c)
    fly(v, c, 0.48)  # silence shorter than the timeout: still offboard
    assert v.mode is Mode.OFFBOARD
    fly(v, c, 0.1)
    assert v.mode is Mode.FAILSAFE
    c.send(setpoint(thrust=0.9), v.address)  # ignored until re-armed
    fly(v, c, 1.5)
    assert v.sp_ignored == 1
    assert c.last("HEARTBEAT").custom_mode == Mode.FAILSAFE
    assert c.last("HEARTBEAT").system_status == mavlink.MAV_STATE_CRITICAL
    _, vel = ned(c)
    assert vel[2] == pytest.approx(LAND_SPEED, abs=0.05)  # descending (NED vz > 0)
    for _ in range(20):
        if not v.armed:
            break
        fly(v, c, 0.5)
    assert v.mode is Mode.DISARMED and v.on_ground and v.last_touchdown_speed < 0.4
    fly(v, c, 1.0, setpoint(thrust=0.9))
    assert v.sp_ignored > 1 and v.x[2] == 0.0
    hb = c.last("HEARTBEAT")
    assert hb.custom_mode == Mode.DISARMED and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert c.last("LOCAL_POSITION_NED").z == 0.0
    fly(v, c, 1.0)  # one more once-a-second report, after the last set point
    names = {m.name: m.value for m in c.got["NAMED_VALUE_INT"]}
    assert names["sp_rx"] == v.sp_rx


def test_nav_land_descends_and_disarms(rig):
    v, c = rig(start=(1.0, 2.0, 0.6))
    fly(v, c, 0.2, setpoint())
    c.send(command(mavlink.MAV_CMD_NAV_LAND), v.address)
    fly(v, c, 1.0)
    assert ack_of(c, mavlink.MAV_CMD_NAV_LAND).result == mavlink.MAV_RESULT_ACCEPTED
    assert c.last("HEARTBEAT").custom_mode == Mode.LANDING
    for _ in range(20):
        if not v.armed:
            break
        fly(v, c, 0.5)
    assert v.mode is Mode.DISARMED and v.on_ground
    pos, _ = ned(c)
    assert pos == pytest.approx([1.0, -2.0, 0.0], abs=0.02)


def test_disarm_stops_the_rotors_in_flight(rig):
    v, c = rig(start=(0.0, 0.0, 5.0))
    fly(v, c, 0.2, setpoint())
    c.send(command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 21196.0), v.address)
    fly(v, c, 0.3)
    assert ack_of(c, mavlink.MAV_CMD_COMPONENT_ARM_DISARM).result == mavlink.MAV_RESULT_ACCEPTED
    assert v.mu == 0.0 and not v.tau.any()
    _, vel = ned(c)
    assert vel[2] == pytest.approx(QuadrotorParams().g * 0.3, rel=0.03)  # free fall, NED z down


def test_mocap_stream_rate_and_frame(rig):
    sink = Client()
    try:
        v, _c = rig(start=(0.5, 1.0, 1.5), mocap_to=sink.link.address, time_scale=2.0)
        stop = threading.Event()
        th = threading.Thread(target=v.run, args=(stop,), daemon=True)
        th.start()
        time.sleep(0.5)
        stop.set()
        th.join(2.0)
        sink.pump()
        mocap = sink.got["ATT_POS_MOCAP"]
        t = np.array([m.time_usec for m in mocap])
        assert np.all(np.diff(t) == 10_000)  # 100 Hz of sim time, none lost
        assert len(mocap) == pytest.approx(100 * v.t, abs=2)
        assert all(m.get_srcSystem() == SYS for m in mocap)
        first = mocap[0]
        assert (first.x, first.y, first.z) == pytest.approx((0.5, -1.0, -1.5), abs=1e-3)  # NED: z = -height
        assert first.q == pytest.approx([1.0, 0.0, 0.0, 0.0], abs=1e-6)
    finally:
        sink.close()


def test_mocap_noise_and_quaternion_frame(rig):
    sink = Client()
    try:
        v, c = rig(start=(0.0, 0.0, 3.0), mocap_to=sink.link.address, mocap_noise=0.02, seed=3)
        fly(v, c, 1.0, setpoint(0.1, -0.2, 0.3, 0.55))
        sink.pump()
        m = sink.got["ATT_POS_MOCAP"][-1]
        att = c.last("ATTITUDE")
        # NED quaternion <-> NED Euler angles of ATTITUDE, and the z-up state through frames.quat_to_ned
        assert quat_to_euler(m.q) == pytest.approx([att.roll, att.pitch, att.yaw], abs=2e-3)
        assert m.q == pytest.approx(quat_to_ned(euler_to_quat(v.x[6:9])), abs=2e-3)
        z = np.array([s.z for s in sink.got["ATT_POS_MOCAP"][:20]])  # first 0.2 s: still near z = -3
        assert 0.01 < np.std(z - np.mean(z)) < 0.04
    finally:
        sink.close()


@pytest.mark.parametrize("argv", [
    [],
    ["--system-id", "0", "--port", "14550"],
    ["--system-id", "1", "--port", "abc"],
    ["--system-id", "1", "--port", "70000"],
    ["--system-id", "1", "--port", "0", "--mocap-to", "nohostport"],
    ["--system-id", "1", "--port", "0", "--start", "0", "0", "-1"],
    ["--system-id", "1", "--port", "0", "--telemetry-rate", "0"],
    ["--system-id", "1", "--port", "0", "--mocap-rate", "1000"],
    ["--system-id", "1", "--port", "0", "--time-scale", "0"],
    ["--system-id", "1", "--port", "0", "--mass", "-1"],
    ["--system-id", "1", "--port", "0", "--bogus"],
])
def test_main_bad_arguments_exit_2_with_one_line(capsys, argv):
    assert main(argv) == 2
    out = capsys.readouterr()
    assert out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uavgames vehicle: error:") and "Traceback" not in out.err


def spawn(*extra):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "uavgames.flight.vehicle", "--system-id", str(SYS),
                             "--port", "0", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    line = proc.stdout.readline()  # "vehicle 7 listening on 127.0.0.1:PORT"
    assert "listening on" in line, (line, proc.poll())
    host, port = line.split()[-1].rsplit(":", 1)
    return proc, (host, int(port))


def finish(proc, timeout):
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)
        raise


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_exits_cleanly_within_a_second(sig):
    proc, addr = spawn()
    c = Client()
    try:
        c.send(heartbeat(), addr)
        assert c.wait_for("HEARTBEAT", 5.0).get_srcSystem() == SYS
        t0 = time.monotonic()
        proc.send_signal(sig)
        assert finish(proc, 1.0) == 0
        assert time.monotonic() - t0 < 1.0
        err = proc.stderr.read()
        assert "stopped" in err and "Traceback" not in err
    finally:
        c.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_orphan_timeout_exits():
    proc, addr = spawn("--orphan-timeout", "0.3")
    c = Client()
    try:
        time.sleep(0.5)
        assert proc.poll() is None  # no peer yet: not an orphan
        c.send(heartbeat(), addr)
        c.wait_for("HEARTBEAT", 5.0)
        t0 = time.monotonic()
        assert finish(proc, 3.0) == 0
        assert 0.25 < time.monotonic() - t0 < 1.5
        assert "orphaned" in proc.stderr.read()
    finally:
        c.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_orphan_timeout_in_process_and_disabled(rig):
    v, _c = rig(orphan_timeout=0.2)  # the fixture's heartbeat is waiting in the socket
    out = {}
    th = threading.Thread(target=lambda: out.setdefault("r", v.run()), daemon=True)
    th.start()
    th.join(2.0)
    assert out.get("r") == "orphaned"
    v2, _ = rig(orphan_timeout=0.0)
    stop = threading.Event()
    th = threading.Thread(target=v2.run, args=(stop,), daemon=True)
    th.start()
    time.sleep(0.4)
    assert th.is_alive()
    stop.set()
    th.join(2.0)
    assert not th.is_alive()
