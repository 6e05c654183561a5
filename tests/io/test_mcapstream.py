"""The streaming MCAP writer: same messages as write_mcap, every block on disk at once, a log
without footer read back by the standard linear reader, and writing errors as OutputError."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest
from mcap.reader import make_reader
from test_mcaplog import METRICS, make_result

from uavgames.errors import OutputError
from uavgames.io import mcaplog
from uavgames.io.mcaplog import McapStream, iter_recovered, log_path, read_mcap_summary, write_mcap

FIELDS = ("t", "states", "pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed")


def _rows(res, k0, k1):
    return SimpleNamespace(**{f: getattr(res, f)[k0:k1] for f in FIELDS})


def _messages(path):
    with open(path, "rb") as f:
        return [(ch.topic, m.log_time, m.publish_time, m.sequence, m.data)
                for _s, ch, m in make_reader(f).iter_messages(log_time_order=False)]


def _stream(res, path, cuts, **kw):
    log = McapStream(path, scenario="demo", agent_names=kw.get("agent_names"))
    log.start(res.states.shape[1], res.dt, res.control_dt)
    for k0, k1 in zip(cuts[:-1], cuts[1:]):
        log.add(_rows(res, k0, k1))
    return log


def test_streamed_log_equals_write_mcap(tmp_path):
    res = make_result(k=120, n=3)
    whole = write_mcap(res, tmp_path / "whole.mcap", scenario="demo", metrics=METRICS)
    log = _stream(res, tmp_path / "streamed.mcap", [0, 1, 40, 40, 119, 120])
    log.finish(res.exit_reason, res.message, METRICS)
    assert _messages(whole) == _messages(log.path)
    assert read_mcap_summary(whole) == read_mcap_summary(log.path)
    with open(log.path, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["uavgames"]["n_samples"] == "120" and meta["uavgames"]["n_agents"] == "3"


def test_every_block_is_on_disk_when_add_returns(tmp_path):
    res = make_result(k=60, n=2)
    log = _stream(res, tmp_path / "live.mcap", [0, 20])
    first = list(iter_recovered(log.path))
    assert len(first) == 20 * 2 * 4
    log.add(_rows(res, 20, 35))
    assert len(list(iter_recovered(log.path))) == 35 * 2 * 4
    with pytest.raises(Exception):  # no footer yet: the seeking reader cannot open it
        with open(log.path, "rb") as f:
            list(make_reader(f).iter_messages())
    log.abort()  # e.g. the writer died: what was added stays readable
    assert read_mcap_summary(log.path) == {f"/uav{j}/{s}": 35 for j in range(2)
                                           for s in ("pose", "attitude", "command", "error")}


def test_a_log_cut_anywhere_reads_back_as_a_prefix(tmp_path):
    """kill -9 can stop the file at any byte: the standard linear reader gives a prefix of the messages."""
    res = make_result(k=40, n=2)
    log = _stream(res, tmp_path / "full.mcap", [0, 10, 20, 30, 40])
    log.finish(res.exit_reason, res.message, METRICS)
    data = log.path.read_bytes()
    full = [(ch.topic, m.log_time, m.data) for _s, ch, m in iter_recovered(log.path)]
    cut = tmp_path / "cut.mcap"
    seen = set()
    for n_bytes in range(8, len(data), max(1, len(data) // 97)):
        cut.write_bytes(data[:n_bytes])
        got = [(ch.topic, m.log_time, m.data) for _s, ch, m in iter_recovered(cut)]
        assert got == full[:len(got)]
        seen.add(len(got) // 8)
    assert len(seen) >= 4  # the cuts fell in different blocks, each complete block readable


def test_summary_message_and_nonfinite_metrics(tmp_path):
    res = make_result(k=5, n=1)
    log = _stream(res, tmp_path / "s.mcap", [0, 5])
    log.finish(res.exit_reason, "done", {"cost": float("nan"), "per": [1.0, float("inf")]})
    with open(log.path, "rb") as f:
        summ = [json.loads(m.data) for _s, ch, m in make_reader(f).iter_messages() if ch.topic == "/run/summary"]
    assert summ == [{"scenario": "demo", "exit_reason": "finished", "message": "done",
                     "metrics": {"cost": None, "per": [1.0, None]}}]


def test_misuse_is_named(tmp_path):
    res = make_result(k=5, n=2)
    log = McapStream(tmp_path / "m.mcap")
    with pytest.raises(RuntimeError, match="before start"):
        log.add(_rows(res, 0, 5))
    log.start(2, 0.001, 0.01)
    with pytest.raises(RuntimeError, match="already started"):
        log.start(2, 0.001, 0.01)
    with pytest.raises(ValueError, match="block of 1 agents for a log of 2"):
        log.add(SimpleNamespace(**{f: (getattr(res, f)[:, :1] if f != "t" else res.t) for f in FIELDS}))
    with pytest.raises(ValueError, match="agent_names has 1 entries for 2 agents"):
        McapStream(tmp_path / "n.mcap", agent_names=["a"]).start(2, 0.001, 0.01)
    assert not (tmp_path / "n.mcap").exists()  # names are checked before the file is created


def test_full_disk_is_an_output_error(tmp_path, monkeypatch):
    monkeypatch.setattr(mcaplog, "_open_new", lambda path: open("/dev/full", "wb", buffering=0))
    res = make_result(k=50, n=2)
    with pytest.raises(OutputError, match=r"cannot .* the MCAP log .*No space left on device") as err:
        write_mcap(res, tmp_path / "full.mcap")
    assert isinstance(err.value, OSError)
    assert not (tmp_path / "full.mcap").exists()


def test_a_symlink_at_the_log_path_is_not_followed(tmp_path):
    target = tmp_path / "elsewhere.txt"
    target.write_text("keep me")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "x.mcap").symlink_to(target)
    with pytest.raises(OutputError, match="x.mcap"):
        write_mcap(make_result(k=3, n=1), tmp_path / "out" / "x.mcap")
    assert target.read_text() == "keep me"


@pytest.mark.parametrize("name", ["../x", "/abs/x", "a/b", "a\x00b", "bell\x07", "..", ".hidden", ""])
def test_log_path_refuses_names_that_leave_the_folder(tmp_path, name):
    with pytest.raises(OutputError, match="cannot be used in an output file name"):
        log_path(tmp_path, name)


def test_log_path_is_inside(tmp_path):
    assert log_path(tmp_path, "run-1.b") == tmp_path / "run-1.b.mcap"
