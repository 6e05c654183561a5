"""End to end: the master (``uavgames fly``) and one virtual vehicle per agent, each a separate process,
over loopback UDP.  The directed formation (2.59) flies take-off, hover, circle tracking and SafeLand;
flight time runs ``TIME_SCALE`` times wall time so a test takes seconds, not minutes.

Bounds are measured, not tuned: the followers' formation rms error along the path is measured in
tests/flight_checks.py (FORMATION_RMS_BOUND leaves room for a loaded 2-core machine).  The 10 %-loss
flight is the reproduce row's own, checked in test_kind.py.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uavgames.flight.link import MavSocket, mavlink
from uavgames.io.mcaplog import iter_recovered
from flight_checks import FORMATION_RMS_BOUND_HEAVY, check_nominal

pytestmark = pytest.mark.cpu_exclusive  # alone on the machine: see tests/conftest.py

TIME_SCALE = 1.5
PATH_S = 14.0  #: the circle starts ramping 10 s after take-off; the path ends 14 s after it
def _args(tmp_path: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "uavgames.cli", "fly", "formation-directed", "--json", "--quiet",
            "--out", str(tmp_path), "--time-scale", str(TIME_SCALE), "--set", f"sim.t_final={PATH_S}", *extra]


def _fly(tmp_path: Path, *extra: str, timeout: float = 120.0) -> dict:
    res = subprocess.run(_args(tmp_path, *extra), capture_output=True, text=True, timeout=timeout, check=False)
    assert res.returncode == 0, (res.returncode, res.stdout[-2000:], res.stderr[-2000:])
    return json.loads(res.stdout)


def test_directed_formation_flies_and_lands(tmp_path):
    """At 0 % loss (10 %: the reproduce row's flight, checked the same way in test_kind.py)."""
    out = _fly(tmp_path, "--loss", "0", "--seed", "1")
    check_nominal(out)
    for v in out["vehicles"]:
        link = v["link"]
        assert link["setpoints_lost"] == 0 and link["vehicle_rx_rejected"] == 0
    assert Path(out["log"]).exists()
    topics = {ch.topic for _, ch, _ in iter_recovered(out["log"])}
    assert {"/fsm/transition", "/link/stats", "/run/summary"} <= topics


def test_heavy_loss_and_jitter_without_false_failsafe(tmp_path):
    out = _fly(tmp_path, "--loss", "0.3", "--jitter-ms", "50", "--seed", "2")
    check_nominal(out, FORMATION_RMS_BOUND_HEAVY)


def _gcs_flight(tmp_path, gcs: MavSocket):
    return subprocess.Popen(_args(tmp_path, "--gcs", f"udpout:127.0.0.1:{gcs.address[1]}"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_ground_station_gets_telemetry_and_lands_one_vehicle(tmp_path):
    gcs = MavSocket(system_id=250)
    proc = _gcs_flight(tmp_path, gcs)
    try:
        seen: dict[int, set] = {}
        master = None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (master is not None and len(seen) == 4 and all(
                {"HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED"} <= s for s in seen.values())):
            gcs.wait(0.2)
            for msg, addr in gcs.receive():
                if msg.get_srcSystem() == 255:
                    master = addr
                else:
                    seen.setdefault(msg.get_srcSystem(), set()).add(msg.get_type())
        assert sorted(seen) == [1, 2, 3, 4] and master is not None, seen
        time.sleep(12.0 / TIME_SCALE)  # into TRACK_PATH
        land = mavlink.MAVLink_command_long_message(4, 1, mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
        acked = False
        for _ in range(20):
            gcs.send(land, master)
            gcs.wait(0.2)
            acked = any(m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_NAV_LAND and m.result == 0
                        for m, _ in gcs.receive())
            if acked:
                break
        assert acked
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        gcs.close()
    assert proc.returncode == 0, stderr[-2000:]
    out = json.loads(stdout)
    by = {v["system_id"]: v for v in out["vehicles"]}
    assert any(tr["reason"] == "land command" for tr in by[4]["timeline"])
    for sid in (1, 2, 3):  # the formation policy: the others hold, then land when the path ends
        reasons = [tr["reason"] for tr in by[sid]["timeline"]]
        assert any(r.startswith("hold") for r in reasons) or "hover height reached" in reasons
        assert by[sid]["final_state"] == "IDLE"
    assert by[4]["final_state"] == "IDLE"


POLL_S = 0.05


def _wait_for(path: Path, text: str, timeout: float) -> float:
    """Poll the log until it has a readable message; returns the wall time it was first seen."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and any(True for _ in iter_recovered(path)):
            return time.monotonic()
        time.sleep(POLL_S)
    raise AssertionError(f"no {text} in {path}")


def test_sigint_lands_every_vehicle(tmp_path):
    proc = subprocess.Popen(_args(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = tmp_path / "formation-directed-flight.mcap"
    _wait_for(log, "messages", 60)
    time.sleep(6.0 / TIME_SCALE)  # hovering
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=90)
    assert proc.returncode == 130, stderr[-2000:]
    out = json.loads(stdout)
    assert out["exit_reason"] == "interrupted"
    for v in out["vehicles"]:
        assert v["final_state"] == "IDLE" and "SAFE_LAND" in [tr["to"] for tr in v["timeline"]]


def test_sigkill_leaves_a_log_readable_to_its_last_second(tmp_path):
    """The master flushes its chunk every 0.5 s of wall time.  Its flight clock at the kill is at most
    TIME_SCALE * (kill - first seen + 0.5 s flush + poll): the log must reach one second of wall time
    before that."""
    from uavgames.flight.log import FLUSH_PERIOD_S

    proc = subprocess.Popen(_args(tmp_path), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = tmp_path / "formation-directed-flight.mcap"
    first_seen = _wait_for(log, "messages", 60)
    time.sleep(5.0 / TIME_SCALE)
    killed = time.monotonic()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    msgs = list(iter_recovered(log))
    assert msgs, "nothing readable"
    last = max(m.log_time for _, _, m in msgs) * 1e-9
    t_kill_max = TIME_SCALE * (killed - first_seen + FLUSH_PERIOD_S + POLL_S)
    assert last >= t_kill_max - TIME_SCALE * 1.0, (last, t_kill_max)
    assert {"/fsm/transition", "/link/stats"} <= {ch.topic for _, ch, _ in msgs}


def _vehicle_pid(master_pid: int, system_id: int, timeout: float = 30.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            try:
                stat = (d / "stat").read_text()
                cmd = (d / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == master_pid and b"uavgames.flight.vehicle" in cmd and \
                    cmd[cmd.index(b"--system-id") + 1] == str(system_id).encode():
                return int(d.name)
        time.sleep(0.1)
    raise AssertionError(f"no vehicle {system_id} under the master {master_pid}")


def test_a_vehicle_lost_mid_flight_lands_and_the_others_hold(tmp_path):
    """Freeze vehicle 3 (SIGSTOP) in the air: its motion capture goes silent, the master's failsafe sends
    it to SAFE_LAND (the vehicle lands itself once it runs again) and the others hold, then land."""
    proc = subprocess.Popen(_args(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        pid = _vehicle_pid(proc.pid, 3)
        _wait_for(tmp_path / "formation-directed-flight.mcap", "messages", 60)
        time.sleep(7.0 / TIME_SCALE)  # hovering
        os.kill(pid, signal.SIGSTOP)
        time.sleep(1.5 / TIME_SCALE)
        os.kill(pid, signal.SIGCONT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr[-2000:]
    out = json.loads(stdout)
    by = {v["system_id"]: v for v in out["vehicles"]}
    lost = by[3]
    assert [f["event"] for f in lost["failsafes"]] == ["mocap_silent"]
    assert any(tr["reason"].startswith("failsafe") and tr["to"] == "SAFE_LAND" for tr in lost["timeline"])
    assert lost["final_state"] == "IDLE"
    for sid in (1, 2, 4):
        v = by[sid]
        assert v["failsafes"] == [] and v["final_state"] == "IDLE", v
        assert "path finished (held)" in [tr["reason"] for tr in v["timeline"]], v["timeline"]


def _udp_drops(port: int) -> int:
    """The kernel's count of datagrams dropped at a full receive buffer, for the loopback socket on ``port``
    (``/proc/net/udp``, last column)."""
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        f = line.split()
        host, p = f[1].split(":")
        if int(p, 16) == port and host in ("0100007F", "00000000"):  # loopback or any address
            return int(f[-1])
    raise AssertionError(f"no UDP socket on 127.0.0.1:{port}")


def _blast(ports: dict, junk: list[bytes], per_burst: int, pause: float, gcs=None) -> dict:
    """Send the hostile datagrams ``junk`` to each port; returns each port's kernel drops read right after
    (while the master still runs), so that ``rejected + dropped == len(junk)`` can be checked exactly."""
    n = len(junk)
    before = {k: _udp_drops(a[1]) for k, a in ports.items()}
    blaster = MavSocket(system_id=7)
    for start in range(0, n, per_burst):
        for addr in ports.values():
            for d in junk[start:start + per_burst]:
                blaster.send_bytes(d, addr)
        time.sleep(pause)
        if gcs is not None:
            gcs.receive()  # keep the ground station's own socket drained
    blaster.close()
    time.sleep(1.0)  # the master drains what is queued
    return {k: _udp_drops(a[1]) - before[k] for k, a in ports.items()}


def _fuzz_datagrams(n: int, seed: int) -> list[bytes]:
    """Random bytes and MAVLink frames with a broken CRC (none can parse)."""
    import random

    rng = random.Random(seed)
    hb = MavSocket(system_id=9)
    frame = hb.pack(mavlink.MAVLink_heartbeat_message(2, 0, 0, 0, 4, 3))
    hb.close()
    out = []
    for i in range(n):
        if i % 2:
            out.append(bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64))))
        else:
            b = bytearray(frame)
            b[-1] ^= 1 + rng.randrange(255)  # the CRC
            out.append(bytes(b))
    return out


def test_connect_to_running_vehicles_and_fuzz_the_master(tmp_path):
    """``--connect`` flies vehicles the master did not start (as it would real ones), and 100,000 hostile
    datagrams on its motion-capture port are rejected and counted while it flies, with no false failsafe."""
    from uavgames.flight.master import FlyOptions  # noqa: F401 - the option exists

    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        mocap_port = s.getsockname()[1]
    ports, vehicles = [], []
    hover_x = [0.0, 1.5, 3.0, 4.5]
    try:
        for sid, x in enumerate(hover_x, start=1):
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.bind(("127.0.0.1", 0))
                ports.append(s.getsockname()[1])
            vehicles.append(subprocess.Popen(
                [sys.executable, "-m", "uavgames.flight.vehicle", "--system-id", str(sid), "--port", str(ports[-1]),
                 "--mocap-to", f"127.0.0.1:{mocap_port}", "--start", str(x), "0", "0", "--time-scale", str(TIME_SCALE),
                 "--telemetry-rate", "10"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        # a 30 s path: the flood (made before the flight) must end, and its drops be read, while the master
        # runs -- on a loaded machine the blaster itself needs 10 s or more for it
        junk = _fuzz_datagrams(100_000, 5)
        args = _args(tmp_path, "--mocap-port", str(mocap_port), "--set", "sim.t_final=30")
        for p in ports:
            args += ["--connect", f"127.0.0.1:{p}"]
        master = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_for(tmp_path / "formation-directed-flight.mcap", "messages", 60)
        drops = _blast({"mocap": ("127.0.0.1", mocap_port)}, junk, 500, 0.025)  # 20,000 a second
        stdout, stderr = master.communicate(timeout=120)
        assert master.returncode == 0, stderr[-2000:]
    finally:
        for p in vehicles:
            p.terminate()
            p.wait(timeout=10)
    out = json.loads(stdout)
    # parsing 20,000 junk datagrams a second costs the master CPU: on a loaded 2-core machine the formation
    # error grows (follower 3's rms 0.5-1.1 m measured), so only the flight's course is asserted here
    check_nominal(out, None)
    # every datagram was rejected by the parser or, when the loaded master was behind, dropped by the kernel
    # at the full receive buffer (the kernel's count also holds the real poses dropped then); none was accepted
    rejected = out["master_sockets"]["mocap"]["rejected"]
    assert rejected <= 100_000 <= rejected + drops["mocap"], (rejected, drops)
    assert out["master_sockets"]["mocap"]["received"] == sum(v["link"]["mocap_received"] for v in out["vehicles"])


FUZZ_PER_PORT = 30_000


def test_fuzz_every_master_port_during_a_flight(tmp_path):
    """30,000 hostile datagrams on each of the master's three sockets (vehicle link, motion capture,
    ground station; 3,000 per port per second) while it flies: all rejected and counted, the flight lands
    normally.  (At 6,000 per port per second a loaded 2-core suite run once starved the master long enough
    for a vehicle's poses, queued behind the flood, to age past the 0.5 s motion-capture failsafe: a
    correct failsafe, but a property of that machine's load, not of the stack.)  (The 100,000-datagram
    fuzz of one port is ``test_connect_to_running_vehicles_...`` and, for a vehicle, ``test_fuzz.py``.)"""
    junk = _fuzz_datagrams(FUZZ_PER_PORT, 6)
    gcs = MavSocket(system_id=250)
    proc = subprocess.Popen(_args(tmp_path, "--gcs", f"udpout:127.0.0.1:{gcs.address[1]}", "--set",
                                  "sim.t_final=30"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()
        assert line.startswith("uavgames fly: master sockets"), line
        ports = {k: ("127.0.0.1", int(v.rsplit(":", 1)[1])) for k, v in (w.split("=") for w in line.split()[4:])}
        assert set(ports) == {"command", "mocap", "gcs"}
        _wait_for(tmp_path / "formation-directed-flight.mcap", "messages", 60)
        drops = _blast(ports, junk, 60, 0.02, gcs)  # 3,000 a second per port
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        gcs.close()
    assert proc.returncode == 0, stderr[-2000:]
    out = json.loads(stdout)
    check_nominal(out, None)  # the flood's CPU shows in the formation error (rms up to 5 m measured under load)
    for name in ("command", "mocap", "gcs"):
        rejected = out["master_sockets"][name]["rejected"]
        assert rejected <= FUZZ_PER_PORT <= rejected + drops[name], (name, rejected, drops)
    # and nothing but the vehicles' own datagrams was accepted on the vehicle link and the mocap port
    assert out["master_sockets"]["mocap"]["received"] == sum(v["link"]["mocap_received"] for v in out["vehicles"])
    assert out["master_sockets"]["command"]["received"] == sum(v["link"]["telemetry_received"] for v in out["vehicles"])
