"""Suite-wide: the real-time flights (``@pytest.mark.cpu_exclusive``) run alone on the machine.

A flight is a master and four virtual vehicles (and, with loss, two relays) in real time at 1.5 x wall time:
about two cores of work on a 2-core machine.  Beside another pytest-xdist worker the master was starved
(951 set points in an 18 s flight instead of 2,300-3,600, formation errors over their bounds, flights that
ran out of time), so every test takes a lock for its whole run protocol (set-up of its fixtures included):
shared for ordinary tests, exclusive for a flight.  A writer-preferring pair of ``flock`` files: a flight
first closes the turnstile (new tests wait there), then waits for the tests in progress to end.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from pathlib import Path

import pytest


def _lock_dir(config) -> Path:
    run = getattr(config, "workerinput", {}).get("testrunuid", f"solo-{os.getpid()}")
    d = Path(tempfile.gettempdir()) / f"uavgames-tests-{os.getuid()}-{run}"
    d.mkdir(exist_ok=True)
    return d


@contextlib.contextmanager
def _cpu_share(exclusive: bool, config):
    d = _lock_dir(config)
    with open(d / "turnstile", "a") as gate, open(d / "cpu", "a") as cpu:
        if exclusive:
            fcntl.flock(gate, fcntl.LOCK_EX)  # no new test starts ...
            fcntl.flock(cpu, fcntl.LOCK_EX)  # ... and the running ones finish
        else:
            fcntl.flock(gate, fcntl.LOCK_SH)  # waits while a flight holds the turnstile
            fcntl.flock(gate, fcntl.LOCK_UN)
            fcntl.flock(cpu, fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(cpu, fcntl.LOCK_UN)
            fcntl.flock(gate, fcntl.LOCK_UN)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    with _cpu_share(item.get_closest_marker("cpu_exclusive") is not None, item.config):
        yield
