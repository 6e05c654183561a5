"""A task's batch (run_many when the kind has one) and the Parquet part-file store, without a cluster."""

from __future__ import annotations

import json
import math

import pyarrow.parquet as pq
import pytest

from sweep.fakekind import fake_source
from uavgames.errors import OutputError, SweepMismatchError
from uavgames.sweep.spec import build_spec
from uavgames.sweep.store import SPEC_NAME, SweepStore
from uavgames.sweep.tasks import ERROR_EXIT, flatten_metrics, run_batch


def _items(spec):
    return [p.task_item(spec.where) for p in spec.points]


def test_flatten_metrics_rule():
    flat = flatten_metrics({"a": 1, "b": True, "c": float("nan"), "d": [1.0, 2.0], "e": {"f": 2, "g": [1]},
                            "h": "text", "i": None})
    assert flat == {"a": 1.0, "b": 1.0, "c": None, "d": "[1.0, 2.0]", "e.f": 2.0, "e.g": "[1]", "h": "text",
                    "i": None}


def test_run_batch_uses_run_many_when_the_kind_has_one(tmp_path, fake_kinds):
    batched = build_spec(fake_source(tmp_path, "fakebatch"), ["x=1,2,3"])
    recs = run_batch(_items(batched))
    assert [r["batched"] for r in recs] == [True] * 3
    assert [r["metrics"]["batch_n"] for r in recs] == [3.0] * 3
    assert [r["message"] for r in recs] == ["batched"] * 3
    plain = build_spec(fake_source(tmp_path, "fake"), ["x=1,2,3"])
    recs = run_batch(_items(plain))
    assert [r["batched"] for r in recs] == [False] * 3 and "batch_n" not in recs[0]["metrics"]
    assert [r["metrics"]["y"] for r in recs] == [1.0, 4.0, 9.0]
    assert [r["key"] for r in recs] == [p.key for p in plain.points]


def test_a_named_error_marks_its_point_only(tmp_path, fake_kinds):
    for kind in ("fake", "fakebatch"):  # run_many raising: the batch runs point by point
        spec = build_spec(fake_source(tmp_path, kind), ["fail=false,true"])
        ok, bad = run_batch(_items(spec))
        assert ok["exit_reason"] == "done" and ok["error"] is None
        assert bad["exit_reason"] == ERROR_EXIT and bad["error"].startswith("ParameterError: fake failure")
        assert not ok["batched"] and bad["metrics"] == {}


def _finished(spec, points):
    return run_batch([p.task_item(spec.where) for p in points])


def test_store_parts_rerun_keys_and_table(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path), ["x=1,2,3", "label=a,b"], samples=2)
    out = tmp_path / "out"
    with SweepStore(out) as store:
        assert store.check(spec) is False
        store.record(spec)
        pts = list(spec.points)
        p1 = store.write_part(spec, pts[:5], _finished(spec, pts[:5]))
        store.write_part(spec, pts[5:], _finished(spec, pts[5:]))
        assert not list(store.table_dir.glob(".*"))  # no temporary file left
        assert store.done_keys() == {p.key for p in pts}
        table = store.read_table()
    assert pq.read_table(p1).num_rows == 5
    assert table.num_rows == 12 and table.column("row_key").to_pylist() == [p.key for p in pts]
    assert table.column("x").type == "int64" and table.column("label").to_pylist()[:2] == ["a", "a"]
    assert table.column("seed").to_pylist() == [p.seed for p in pts]
    assert table.column("metrics.vec").to_pylist()[0] == "[1.0, 2.0]"
    assert table.column("metrics.nested.a").to_pylist()[0] == 1.0
    assert table.column("metrics.inf").to_pylist()[0] is None  # non-finite -> null
    doc = json.loads((out / SPEC_NAME).read_text())
    assert doc["spec_hash"] == spec.spec_hash and doc["rows"] == 12


def test_error_rows_and_missing_metrics_unify(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path), ["fail=true,false"])
    with SweepStore(tmp_path / "o") as store:
        store.record(spec)
        store.write_part(spec, [spec.points[0]], _finished(spec, [spec.points[0]]))  # error only: no metrics
        store.write_part(spec, [spec.points[1]], _finished(spec, [spec.points[1]]))
        t = store.read_table()
    assert t.column("exit_reason").to_pylist() == ["error", "done"]
    y = t.column("metrics.y").to_pylist()
    assert y[0] is None and math.isclose(y[1], 0.0)


def test_another_sweep_in_the_folder_is_refused(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path), ["x=1,2"])
    with SweepStore(tmp_path / "o") as store:
        store.record(spec)
        (store.table_dir / ".part-x.parquet.tmp").write_text("half")
    with SweepStore(tmp_path / "o") as store:
        assert store.check(spec) is True
        assert not (store.table_dir / ".part-x.parquet.tmp").exists()  # a killed sweep's leftovers go
    other = build_spec(fake_source(tmp_path), ["x=1,2,3"])
    with SweepStore(tmp_path / "o") as store, pytest.raises(SweepMismatchError, match="choose a new --out"):
        store.check(other)


def test_out_that_is_a_file(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        SweepStore(f)
