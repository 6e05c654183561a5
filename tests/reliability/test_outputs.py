"""Outputs of `uavgames run` (issue 8): the folder is checked and locked before any compute, file
names never leave it, a full disk is a named error, the MCAP log is written while the run proceeds
(kill -9 loses at most the last second), SIGINT / SIGTERM end the run cleanly, a second run on the
same folder is refused, a rerun supersedes the previous run's files, and a problem over budget is
refused before it is computed.

Every failing case asserts: the named error, exit code 2, no traceback, no file outside the output
folder and nothing lost.  The signal, kill and concurrency cases run real subprocesses with bounded
waits."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from mcap.reader import make_reader
from typer.testing import CliRunner

from uavgames import cli
from uavgames.core import result as core_result
from uavgames.core.jsonio import loads_strict
from uavgames.core.registry import load_scenario
from uavgames.core.runner import LOCK_NAME, MANIFEST_NAME, STAGING_NAME, run_to_folder
from uavgames.errors import OutputError
from uavgames.io import mcaplog
from uavgames.io.mcaplog import iter_recovered, read_mcap_summary
from uavgames.sim import guard
from uavgames.single import run as single_run

runner = CliRunner()
SHORT = ["--set", "sim.t_final=0.4"]
LONG = ["--set", "sim.t_final=200.0"]  # ~30 s of wall time: always stopped by the test
TOPICS = ("pose", "attitude", "command", "error")
WAIT_S = 60.0  # bound of every wait on a subprocess


# ------------------------------------------------------------------ helpers

def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _outside(root: Path, before: set[str], out: Path) -> set[str]:
    """Paths under ``root`` that appeared during the test and are not in the output folder."""
    return {p for p in _tree(root) - before if not (root / p).resolve().is_relative_to(out.resolve())}


def _fails(args, error: str, match: str | None = None) -> str:
    """Run ``uavgames run ARGS --json`` in-process: the named error, exit code 2, no traceback."""
    res = runner.invoke(cli.app, ["run", *args, "--json"])
    assert res.exit_code == 2, (args, res.exit_code, res.stdout, res.stderr, res.exception)
    assert "Traceback" not in res.stdout + res.stderr
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stdout
    out = loads_strict(lines[0])
    assert out["error"] == error, out
    if match is not None:
        assert match in out["message"], out["message"]
    return out["message"]


def _ok(args) -> dict:
    res = runner.invoke(cli.app, ["run", *args, "--json"])
    assert res.exit_code == 0, (res.stdout, res.stderr, res.exception)
    return loads_strict(res.stdout)


@pytest.fixture
def no_compute(monkeypatch):
    """The folder checks come before any compute: simulating fails the test."""
    def refuse(*a, **k):
        raise AssertionError("the simulation ran before the output folder was checked")

    monkeypatch.setattr(single_run, "simulate_engine", refuse)


def _manifest(out: Path) -> dict:
    return loads_strict((out / MANIFEST_NAME).read_text())


def _snapshot(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != LOCK_NAME}


def _start(args, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "uavgames.cli", "run", *args, "--quiet"], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_until(pred, proc: subprocess.Popen, what: str, timeout: float = WAIT_S) -> None:
    end = time.monotonic() + timeout
    while not pred():
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (rc {proc.returncode}) before {what}: {proc.stderr.read()}")
        if time.monotonic() > end:
            proc.kill()
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return -1


def _samples(path: Path) -> list[int]:
    """Log times [ns] of the first agent's pose messages of a (possibly unfinished) log."""
    return [m.log_time for _s, ch, m in iter_recovered(path) if ch.topic == "/uav0/pose"]


def _chunk_ends(data: bytes) -> list[tuple[int, int]]:
    """``(end offset, last /uav0/pose log time)`` of each chunk with a pose in a log's bytes, in file order, in one
    pass (mcap's StreamReader; a killed log ends at its first cut record).  A prefix of ``size`` bytes holds
    the chunks that end at or before ``size``: what :func:`iter_recovered` reads from it (checked below on
    two prefixes), without decoding the file once per prefix."""
    import io
    import struct

    from mcap.exceptions import EndOfFile, McapError
    from mcap.records import Channel, Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    bio, pose_ids, out = io.BytesIO(data), set(), []
    try:
        for rec in StreamReader(bio, emit_chunks=True).records:
            if isinstance(rec, Channel) and rec.topic == "/uav0/pose":
                pose_ids.add(rec.id)
            elif isinstance(rec, Chunk):
                end, last = bio.tell(), None
                for r in breakup_chunk(rec, validate_crc=True):
                    if isinstance(r, Channel) and r.topic == "/uav0/pose":
                        pose_ids.add(r.id)
                    elif isinstance(r, Message) and r.channel_id in pose_ids:
                        last = r.log_time
                if last is not None:
                    out.append((end, last))
    except (EndOfFile, McapError, struct.error, ValueError, *mcaplog._DECOMPRESSION_ERRORS):  # iter_recovered's
        pass  # stops: the record the writer was writing when it was killed
    return out


def _check_contiguous(times: list[int], control_dt: float = 0.002) -> None:
    k = np.arange(len(times))
    np.testing.assert_array_equal(np.asarray(times), np.rint(k * control_dt * 1e9).astype(np.int64))


# ------------------------------------------------------------------ the folder, checked before compute

def test_out_is_an_existing_file(tmp_path, no_compute):
    f = tmp_path / "results.txt"
    f.write_text("precious")
    before = _tree(tmp_path)
    _fails(["single-circle", "--out", str(f)], "OutputError", "exists and is not a folder")
    assert f.read_text() == "precious" and _tree(tmp_path) == before


def test_out_under_a_file(tmp_path, no_compute):
    f = tmp_path / "results.txt"
    f.write_text("precious")
    before = _tree(tmp_path)
    msg = _fails(["single-circle", "--out", str(f / "sub" / "dir")], "OutputError", "cannot create the output folder")
    assert f"{f} is a file" in msg
    assert f.read_text() == "precious" and _tree(tmp_path) == before


def test_out_cannot_be_created(no_compute):
    _fails(["single-circle", "--out", "/proc/uavgames-no-such-out"], "OutputError", "cannot create the output folder")


def test_out_exists_but_is_not_writable(no_compute):
    # /proc/self is a folder that no process, root included, can create files in (a chmod-ed folder
    # would not do: root writes into it anyway, and the suite runs as root in CI)
    _fails(["single-circle", "--out", "/proc/self"], "OutputError", "is not writable")


def test_output_error_is_an_oserror():
    assert issubclass(OutputError, OSError)


# ------------------------------------------------------------------ file names stay inside the folder

@pytest.mark.parametrize("name", ["../../escape", "<abs>", "a/b", "nul\x00x", "esc\x1b[31m", "..", ".hid"])
def test_unsafe_names_never_leave_the_folder(tmp_path, name, monkeypatch):
    """The schema refuses such names (ScenarioError); the writers refuse them again (OutputError)
    for a scenario that skipped validation."""
    name = name.replace("<abs>", str(tmp_path / "abs-escape"))  # an absolute name
    out = tmp_path / "deep" / "out"
    before = _tree(tmp_path)
    scn_file = tmp_path / "bad.yaml"
    scn_file.write_text(json.dumps({"name": name, "kind": "single", "sim": {"t_final": 0.2}}))
    _fails([str(scn_file), "--out", str(out)], "ScenarioError", "field 'name'")
    good = load_scenario("single-circle", ["sim.t_final=0.2"])
    bypassed = good.model_construct(**{**dict(good), "name": name})
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputError, match="cannot be used in an output file name"):
        run_to_folder(bypassed, out)
    assert _outside(tmp_path, before | {"bad.yaml"}, out) == set()


def test_writers_guard_their_names(tmp_path):
    res = run_to_folder(load_scenario("single-circle", ["sim.t_final=0.2"]), tmp_path / "ok")[0]
    from uavgames.report.figures import tracking_figures

    with pytest.raises(OutputError):
        tracking_figures(res.sim, tmp_path / "ok", prefix="../escape-")
    with pytest.raises(OutputError):
        core_result.write_summary(
            type(res)(res.config.model_construct(**{**dict(res.config), "name": "../x"}), res.exit_reason,
                      res.message, res.metrics, sim=res.sim), tmp_path / "ok")
    assert not list(tmp_path.glob("escape-*")) and not (tmp_path / "x-summary.json").exists()


# ------------------------------------------------------------------ a full disk

def test_full_disk_while_streaming_the_log(tmp_path, monkeypatch):
    monkeypatch.setattr(mcaplog, "_open_new", lambda path: open("/dev/full", "wb", buffering=0))
    out = tmp_path / "out"
    _fails(["single-circle", "--out", str(out), *SHORT], "OutputError", "No space left on device")
    m = _manifest(out)
    assert m["status"] == "failed" and "OutputError" in m["error"]
    assert not (out / STAGING_NAME).exists()


def test_full_disk_while_writing_a_figure(tmp_path, monkeypatch):
    def full(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full)
    out = tmp_path / "out"
    _fails(["single-circle", "--out", str(out), *SHORT], "OutputError", "path3d.png")
    assert _manifest(out)["status"] == "failed"
    assert not list(out.rglob("*.tmp")) and not (out / STAGING_NAME).exists()


def test_full_disk_while_writing_the_summary(tmp_path, monkeypatch):
    def full(path, v):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(core_result, "write_json", full)
    out = tmp_path / "out"
    _fails(["single-circle", "--out", str(out), *SHORT], "OutputError", "single-circle-summary.json")
    assert _manifest(out)["status"] == "failed"


# ------------------------------------------------------------------ budgets, refused before compute

@pytest.mark.parametrize("overrides, match", [
    (["sim.dt=1.0e-8"], "over the step budget"),  # 4e9 agent-steps: over the fast path's 1e9 too
    (["sim.dt=1.0e-6", "sim.control_dt=1.0e-6"], "over the memory budget"),
])
def test_budget_refused_and_the_previous_run_kept(tmp_path, overrides, match):
    out = tmp_path / "out"
    _ok(["single-circle", "--out", str(out), *SHORT])
    kept = _snapshot(out)
    t0 = time.monotonic()
    msg = _fails(["single-circle", "--out", str(out), *[a for o in overrides for a in ("--set", o)]],
                 "BudgetError", match)
    assert time.monotonic() - t0 < 5.0
    assert "sim.t_final" in msg and "agents" in msg
    assert _snapshot(out) == kept  # nothing lost: the refused run never superseded the previous one
    assert guard.STEP_BUDGET == 50_000_000 and guard.MEMORY_BUDGET_CAP == 4 * 2**30
    assert guard.FAST_STEP_BUDGET == 1_000_000_000


# ------------------------------------------------------------------ reruns, run.json

def test_a_rerun_supersedes_the_previous_files(tmp_path):
    out = tmp_path / "out"
    first = _ok(["single-circle", "--out", str(out), *SHORT])
    assert _manifest(out)["files"] == [Path(p).name for p in first["outputs"]]
    second = _ok(["formation-directed", "--out", str(out), *SHORT])
    names = [Path(p).name for p in second["outputs"]]
    m = _manifest(out)
    assert m["status"] == "complete" and m["files"] == names and m["scenario"] == "formation-directed"
    assert {p.name for p in out.iterdir()} == set(names) | {MANIFEST_NAME, LOCK_NAME}
    assert not any(n.startswith("single-circle") for n in os.listdir(out))


def test_hinf_writes_atomic_files_without_a_log(tmp_path):
    out = tmp_path / "out"
    for _ in range(2):
        res = _ok(["hinf-f16", "--out", str(out)])
        names = [Path(p).name for p in res["outputs"]]
        assert {p.name for p in out.iterdir()} == set(names) | {MANIFEST_NAME, LOCK_NAME}
    assert not any(n.endswith(".mcap") for n in names) and len(names) == 7
    assert _manifest(out)["status"] == "complete"


def test_streamed_log_matches_the_result(tmp_path):
    out = tmp_path / "out"
    scn = load_scenario("formation-directed", ["sim.t_final=0.6"])
    res, written = run_to_folder(scn, out)
    assert written.exit_code == 0 and written.files[0] == out / "formation-directed.mcap"
    again = mcaplog.write_mcap(res.sim, tmp_path / "again.mcap", scenario=scn.name, agent_names=list(res.names),
                               metrics=res.metrics)
    with open(written.files[0], "rb") as a, open(again, "rb") as b:
        ma = [(c.topic, m.log_time, m.data) for _s, c, m in make_reader(a).iter_messages(log_time_order=False)]
        mb = [(c.topic, m.log_time, m.data) for _s, c, m in make_reader(b).iter_messages(log_time_order=False)]
    assert ma == mb and len(ma) == 4 * 4 * 301 + 1


# ------------------------------------------------------------------ kill -9, SIGINT, SIGTERM, a second run

def test_kill_9_loses_at_most_the_last_second(tmp_path, capsys):
    out = tmp_path / "out"
    log = out / "single-circle.mcap"
    proc = _start(["single-circle", "--out", str(out), *LONG], tmp_path)
    try:
        _wait_until(lambda: log.exists() and len(_samples(log)) > 0, proc, "the first block of the log")
        sizes, t_end = [(time.monotonic(), _size(log))], time.monotonic() + 3.3
        while time.monotonic() < t_end:  # watch the log grow (cheap: sizes only)
            if _size(log) != sizes[-1][1]:
                sizes.append((time.monotonic(), _size(log)))
            time.sleep(0.01)
        t_kill = time.monotonic()
        proc.kill()
        assert proc.wait(timeout=WAIT_S) == -signal.SIGKILL
    finally:
        if proc.poll() is None:
            proc.kill()
    data = log.read_bytes()
    with open(log, "rb") as f, pytest.raises(Exception):  # no footer: only the linear reader opens it
        make_reader(f).get_summary()
    times = _samples(log)
    _check_contiguous(times)  # every sample from t = 0 on, none missing
    counts = read_mcap_summary(log)
    assert set(counts.values()) == {len(times)} and "/run/summary" not in counts
    # what was on disk at each observed size (the file only grows): a flush at least once a second
    chunks = _chunk_ends(data)
    assert chunks[-1][1] == times[-1]

    def last_at(size: int) -> int | None:
        return next((t for end, t in reversed(chunks) if end <= size), None)

    for wall, size in (sizes[0], sizes[-1]):  # the chunk map is what the recovering reader gets from a prefix
        (tmp_path / "prefix.mcap").write_bytes(data[:size])
        assert (_samples(tmp_path / "prefix.mcap") or [None])[-1] == last_at(size), size
    seen = []
    for wall, size in sizes:
        last = last_at(size)
        if last is not None and (not seen or last > seen[-1][1]):
            seen.append((wall, last))
    walls = np.array([w for w, _ in seen] + [t_kill])
    assert len(seen) >= 3 and np.max(np.diff(walls)) < guard.FLUSH_SECONDS + 0.6, np.diff(walls)
    assert times[-1] >= seen[-1][1]
    rate = (seen[-1][1] - seen[0][1]) / 1e9 / (seen[-1][0] - seen[0][0])  # simulated s per wall s
    lost_wall = t_kill - next(w for w, last in seen + [(t_kill, times[-1])] if last >= times[-1])
    with capsys.disabled():
        print(f"\n[kill -9] last message t = {times[-1] / 1e9:.3f} s; run at ~{rate:.2f} sim-s/s; killed "
              f"{lost_wall:.2f} s of wall time (~{lost_wall * rate:.2f} sim-s) after the last complete block")
    assert lost_wall < guard.FLUSH_SECONDS + 0.6
    assert _manifest(out)["status"] == "running"  # the record says the run never ended
    # the OS dropped the lock with the process: a rerun takes the folder and supersedes the partial log
    _ok(["single-circle", "--out", str(out), *SHORT])
    assert read_mcap_summary(log)["/run/summary"] == 1 and _manifest(out)["status"] == "complete"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_ends_the_run_cleanly(tmp_path, sig, code):
    out = tmp_path / "out"
    log = out / "single-circle.mcap"
    proc = _start(["single-circle", "--out", str(out), *LONG, "--json"], tmp_path)
    try:
        _wait_until(lambda: _size(log) > 0 and len(_samples(log)) > 0, proc, "the first block of the log")
        first = _size(log)
        _wait_until(lambda: _size(log) > first, proc, "a second block of the log")
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=WAIT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, stderr
    assert "Traceback" not in stdout + stderr
    printed = loads_strict(stdout)
    assert printed["exit_reason"] == "interrupted" and sig.name in printed["message"]
    summary = loads_strict((out / "single-circle-summary.json").read_text())
    assert summary["exit_reason"] == "interrupted"
    m = _manifest(out)
    assert m["status"] == "interrupted" and m["signal"] == sig.name and m["exit_reason"] == "interrupted"
    assert {p.name for p in out.iterdir()} == set(m["files"]) | {MANIFEST_NAME, LOCK_NAME}
    assert len(m["files"]) == 6 and all((out / f).stat().st_size > 0 for f in m["files"])
    with open(log, "rb") as f:  # the footer is written: the seeking reader opens it, counts agree
        reader = make_reader(f, validate_crcs=True)
        stats = reader.get_summary().statistics
        msgs = [(c.topic, json.loads(x.data)) for _s, c, x in reader.iter_messages() if c.topic == "/run/summary"]
    k = len(_samples(log))
    _check_contiguous(_samples(log))
    assert stats.message_count == 4 * k + 1 and msgs[0][1]["exit_reason"] == "interrupted"
    assert summary["metrics"]["t_end_s"] == pytest.approx((k - 1) * 0.002)


def test_a_folder_in_use_is_refused(tmp_path):
    out = tmp_path / "out"
    log = out / "single-circle.mcap"
    first = _start(["single-circle", "--out", str(out), *LONG], tmp_path)
    try:
        _wait_until(lambda: _size(log) > 0, first, "the first run's log")
        second = subprocess.run([sys.executable, "-m", "uavgames.cli", "run", "formation-directed", "--out", str(out),
                                 *SHORT, "--json"], cwd=tmp_path, capture_output=True, text=True, timeout=WAIT_S)
        assert second.returncode == 2, second.stderr
        assert "Traceback" not in second.stdout + second.stderr
        err = loads_strict(second.stdout)
        assert err["error"] == "OutputInUseError" and f"pid {first.pid}" in err["message"]
        assert not any(p.name.startswith("formation-directed") for p in out.iterdir())
        grown = _size(log)
        _wait_until(lambda: _size(log) > grown, first, "the first run to go on")
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=WAIT_S)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 143
    assert _manifest(out)["status"] == "interrupted"
    _ok(["formation-directed", "--out", str(out), *SHORT])  # free again once the first run ended
