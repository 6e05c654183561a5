"""Run a sweep on Dask distributed: an embedded ``LocalCluster`` or an existing scheduler.

Steps, in order (everything that can be wrong with the input is found before the first run):

1. the spec is built and every point validated (:func:`uavgames.sweep.spec.build_spec`, by the caller);
2. the output folder is created, proven writable and locked; a folder of another sweep is refused;
3. the cluster: ``LocalCluster(n_workers, threads_per_worker=1, processes=True)``, or ``Client(address)``
   with a :data:`SCHEDULER_TIMEOUT_S` connect timeout and at least one worker;
4. the missing rows are cut into batches (one task each, ``retries=RETRIES``); each finished task's rows are
   written as one part file at once, so a kill loses at most the tasks in flight.  A worker that dies has
   its tasks run again elsewhere (the scheduler reschedules them; ``retries`` covers tasks that raised).
"""

from __future__ import annotations

import logging
import math
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import pyarrow as pa
from distributed import Client, KilledWorker, LocalCluster, as_completed

from uavgames.errors import ParameterError, SchedulerError
from uavgames.sweep.spec import Point, SweepSpec
from uavgames.sweep.store import SweepStore
from uavgames.sweep.tasks import ERROR_EXIT, run_batch

__all__ = ["run_sweep", "connect", "local_cluster", "SweepOutcome", "RETRIES", "SCHEDULER_TIMEOUT_S", "batches",
           "MAX_AUTO_BATCH"]

#: times a task that raised is tried again (a task on a worker that died is rescheduled by the scheduler)
RETRIES = 3
#: seconds to reach a scheduler given with --scheduler (and to find a worker on it)
SCHEDULER_TIMEOUT_S = 5.0
#: automatic batch size: about this many tasks per worker thread ...
TASKS_PER_THREAD = 4
#: ... and at most this many points per task
MAX_AUTO_BATCH = 64

Update = Callable[..., None]


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did: row counts, the table, timings [s]."""

    folder: Path
    table_path: Path
    total: int
    skipped: int
    ran: int
    error_rows: int
    tasks: int
    batch_size: int
    threads: int
    scheduler: str
    resumed: bool
    table: pa.Table
    timings: dict = field(default_factory=dict)


def local_cluster(workers: int, silence_logs: int = logging.ERROR) -> LocalCluster:
    """The embedded cluster: ``workers`` processes of one thread, no dashboard; the scheduler's small HTTP
    server (health checks) on a free port of 127.0.0.1, so two clusters never compete for port 8787."""
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, silence_logs=silence_logs)


@contextmanager
def connect(scheduler: str | None = None, workers: int = 2) -> Iterator[Client]:
    """A client of an embedded ``LocalCluster`` (``scheduler=None``) or of the scheduler at ``scheduler``."""
    if scheduler is None:
        if workers < 1:
            raise ParameterError(f"--workers must be at least 1, got {workers}")
        try:
            cluster = local_cluster(workers)
        except (RuntimeError, OSError, TimeoutError) as exc:  # e.g. "Nanny failed to start"
            raise SchedulerError(f"the embedded Dask cluster did not start ({type(exc).__name__}: {exc}); its "
                                 "worker processes import uavgames: check that `python -c 'import uavgames.cli'` "
                                 "works in this environment, and that processes can be started") from None
        try:
            with Client(cluster, set_as_default=False) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler!r} within {SCHEDULER_TIMEOUT_S:g} s "
                             f"({type(exc).__name__}: {exc}); check that `dask scheduler` runs there, the address "
                             "(tcp://host:port) and port, and any firewall, or leave out --scheduler to use an "
                             "embedded cluster") from None
    try:
        try:
            client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT_S)
        except (TimeoutError, OSError) as exc:
            raise SchedulerError(f"the Dask scheduler at {scheduler!r} has no workers after "
                                 f"{SCHEDULER_TIMEOUT_S:g} s ({exc}); start some with `dask worker {scheduler}` "
                                 "(uavgames must be installed where they run)") from None
        yield client
    finally:
        client.close()


def batches(points: list[Point], size: int) -> list[list[Point]]:
    return [points[i:i + size] for i in range(0, len(points), size)]


def _auto_batch(n: int, threads: int) -> int:
    return max(1, min(MAX_AUTO_BATCH, math.ceil(n / max(1, threads * TASKS_PER_THREAD))))


def _run_tasks(client: Client, spec: SweepSpec, store: SweepStore, todo: list[list[Point]],
               update: Update | None, done0: int) -> int:
    """Submit every batch, write each finished one; returns the rows with ``exit_reason: error``."""
    token = uuid.uuid4().hex[:8]
    futures = {}
    for i, batch in enumerate(todo):
        fut = client.submit(run_batch, [p.task_item(spec.where) for p in batch], retries=RETRIES, pure=False,
                            key=f"uavgames-sweep-{spec.spec_hash[:8]}-{token}-{i}")
        futures[fut] = batch
    total, done, errors = len(spec.points), done0, 0
    try:
        for fut in as_completed(list(futures), loop=client.loop):
            try:
                records = fut.result()  # a task that failed after its retries raises its exception here
            except KilledWorker as exc:
                raise SchedulerError(f"a sweep task was on workers that died too often ({exc}); "
                                     "is a run out of memory or crashing its process? The finished rows are kept: "
                                     "rerun the same command to resume") from None
            batch = futures.pop(fut)
            store.write_part(spec, batch, records)
            done += len(batch)
            errors += sum(r["exit_reason"] == ERROR_EXIT for r in records)
            if update is not None:
                update(done / total, f"{spec.name}: {done}/{total} runs")
    finally:
        if futures:
            client.cancel(list(futures))
    return errors


def run_sweep(spec: SweepSpec, out_dir: str | Path, *, client: Client | None = None, scheduler: str | None = None,
              workers: int = 2, batch_size: int | None = None, progress: Update | None = None) -> SweepOutcome:
    """Run the rows of ``spec`` that ``out_dir`` does not hold yet, on ``client`` (given: used as is), the
    scheduler at ``scheduler`` or an embedded cluster of ``workers`` processes; returns the whole table."""
    if batch_size is not None and batch_size < 1:
        raise ParameterError(f"--batch-size must be at least 1, got {batch_size}")
    t0 = time.perf_counter()
    with SweepStore(out_dir) as store:
        resumed = store.check(spec)
        done = store.done_keys() if resumed else set()
        todo = [p for p in spec.points if p.key not in done]
        skipped = len(spec.points) - len(todo)
        timings = {"validate_and_check_s": time.perf_counter() - t0}
        errors, n_tasks, size, threads, where = 0, 0, batch_size or 1, 0, scheduler or "embedded LocalCluster"
        if todo:
            t1 = time.perf_counter()
            with _client(client, scheduler, workers) as cl:
                timings["cluster_start_s"] = time.perf_counter() - t1
                store.record(spec)
                threads = sum(cl.nthreads().values())
                size = batch_size or _auto_batch(len(todo), threads)
                work = batches(todo, size)
                n_tasks = len(work)
                if progress is not None:
                    progress(skipped / len(spec.points), f"{spec.name}: {skipped}/{len(spec.points)} runs")
                t2 = time.perf_counter()
                errors = _run_tasks(cl, spec, store, work, progress, skipped)
                timings["run_s"] = time.perf_counter() - t2
        table = store.read_table()
    timings["total_s"] = time.perf_counter() - t0
    return SweepOutcome(store.folder, store.table_dir, len(spec.points), skipped, len(todo), errors, n_tasks, size,
                        threads, where if client is None else "given client", resumed, table, timings)


@contextmanager
def _client(client: Client | None, scheduler: str | None, workers: int) -> Iterator[Client]:
    if client is not None:
        yield client
        return
    with connect(scheduler, workers) as cl:
        yield cl
