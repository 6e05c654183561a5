"""A worker process killed mid-sweep: its tasks run again and the table ends complete."""

from __future__ import annotations

import logging
import os
import signal
import threading
import time

import dask
import psutil
import pytest
from distributed import Client

from sweep.fakekind import RegisterFakeKinds, fake_source
from uavgames.errors import SchedulerError
from uavgames.sweep.run import local_cluster, run_sweep
from uavgames.sweep.spec import build_spec

N_POINTS = 16
DELAY_S = 0.5


def _wait(cond, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        time.sleep(0.02)


def test_killed_worker_tasks_are_retried_and_the_table_completes(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path, delay_s=DELAY_S), [f"x={','.join(str(i) for i in range(N_POINTS))}"])
    out = tmp_path / "o"
    with local_cluster(2, silence_logs=logging.CRITICAL) as cluster, Client(cluster, set_as_default=False) as client:
        client.register_plugin(RegisterFakeKinds())
        pids = client.run(os.getpid)  # worker address -> pid
        result: dict = {}

        def sweep() -> None:
            try:
                result["outcome"] = run_sweep(spec, out, client=client, batch_size=1)
            except BaseException as exc:  # reported by the main thread
                result["error"] = exc

        thread = threading.Thread(target=sweep)
        thread.start()
        _wait(lambda: len(list((out / "table").glob("part-*.parquet"))) >= 2, 30, "the first finished tasks")
        busy = {}
        _wait(lambda: busy.update(client.processing()) or any(busy.get(a) for a in pids), 10, "a busy worker")
        victim_addr = next(a for a in pids if busy.get(a))
        victim = pids[victim_addr]
        in_flight = [int(str(k).rsplit("-", 1)[1]) for k in busy[victim_addr]]  # task i runs point i (batch 1)
        os.kill(victim, signal.SIGKILL)  # mid-task: a 0.5 s task is in flight on it
        thread.join(120)
        assert not thread.is_alive(), "the sweep did not finish after a worker was killed"
        assert "error" not in result, result.get("error")
        assert not psutil.pid_exists(victim) or psutil.Process(victim).status() == psutil.STATUS_ZOMBIE
    outcome = result["outcome"]
    table = outcome.table
    assert (outcome.total, outcome.ran, len(table)) == (N_POINTS, N_POINTS, N_POINTS)
    assert sorted(table.column("row_key").to_pylist()) == sorted(p.key for p in spec.points)
    assert table.column("metrics.y").to_pylist() == [float(i * i) for i in range(N_POINTS)]
    assert set(table.column("exit_reason").to_pylist()) == {"done"}
    by = table.column("worker_pid").to_pylist()
    assert any(by[i] != victim for i in in_flight)  # the task killed with its worker ran again elsewhere


def test_a_task_that_keeps_killing_workers_is_a_named_error(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path), ["crash=false,true"])
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            local_cluster(1, silence_logs=logging.CRITICAL) as cluster, Client(cluster, set_as_default=False) as client:
        client.register_plugin(RegisterFakeKinds())
        with pytest.raises(SchedulerError, match="died too often.*rerun the same command"):
            run_sweep(spec, tmp_path / "o", client=client, batch_size=1)
    from uavgames.sweep.store import SweepStore

    with SweepStore(tmp_path / "o") as store:  # the row that finished is kept
        assert store.done_keys() <= {spec.points[0].key}
