"""Run a scenario into an output folder: checked, locked, streamed, interruptible, crash-safe.

:func:`run_to_folder` is what ``uavgames run`` calls.  In order:

1. **The folder** is created and proven writable (a probe file) and locked
   (``.uavgames.lock``, ``fcntl.flock(LOCK_EX | LOCK_NB)`` held for the whole run; the OS
   drops it when the process ends, so a killed run never leaves it stuck) -- all before
   anything is computed.  A file, a path under a file, a folder that cannot be created or
   written is an :class:`~uavgames.errors.OutputError`; a folder locked by another run is
   an :class:`~uavgames.errors.OutputInUseError`.
2. **SIGINT and SIGTERM** set a :class:`~uavgames.sim.guard.StopFlag` (handlers installed for
   the call, the old ones restored after).  The simulator checks it once per control period
   and ends the run as ``interrupted``; the log, figures and summary are still written.
3. **The kind runs** (``get_kind(scenario.kind).run``), given ``stop=`` and ``log=`` when its
   ``run`` accepts them.  A kind that simulates calls ``log(agent_names)`` and passes the sink
   to the simulator: the MCAP log is written while the run proceeds (chunks closed at least
   once a second), so a ``kill -9`` loses at most the last second.
4. **The previous run's files are superseded** only when this run produces its first output
   (the log's first write, or the figures of a kind without a log): the files listed in the
   previous ``run.json`` are deleted and a new ``run.json`` says ``running``.  A run refused
   before that (a budget or shape error) leaves the previous run's files untouched.
5. **The files** (figures, summary) are written by the kind's ``write`` into a staging folder
   (``.uavgames-staging``, each file itself written to a temporary name and renamed),
   ``run.json`` lists them, they are renamed into the folder, and ``run.json`` ends as
   ``complete`` or ``interrupted`` (``failed`` with the error if something went wrong after the
   first output).  ``run.json`` always lists every file the run may have left behind.

Exit codes (:attr:`RunOutputs.exit_code`): 0, or 128 + the signal number when a signal
arrived (130 for SIGINT, 143 for SIGTERM).  A kind that cannot stop midway (``hinf``: one
study of a few seconds) finishes its study and writes it in full; its exit code is still 130/143.
"""

from __future__ import annotations

import inspect
import os
import shutil
import signal
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from enum import Enum
from pathlib import Path, PurePosixPath
from typing import Any, Iterator

from uavgames import __version__
from uavgames.core.jsonio import loads_strict, write_json
from uavgames.core.outputs import TMP_SUFFIX, output_errors, safe_stem
from uavgames.core.registry import Progress, get_kind
from uavgames.errors import OutputError, OutputInUseError, UavgamesError
from uavgames.io.mcaplog import McapStream, log_path
from uavgames.sim.guard import StopFlag
from uavgames.sim.result import ExitReason

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None

__all__ = ["run_to_folder", "RunOutputs", "RunStatus", "LOCK_NAME", "MANIFEST_NAME", "STAGING_NAME",
           "STOP_SIGNALS"]

#: lock file of an output folder (held with flock while a run uses the folder; never deleted)
LOCK_NAME = ".uavgames.lock"
#: the folder's record of its current run: status and the files that belong to it
MANIFEST_NAME = "run.json"
#: where a run's figures and summary are written before they are renamed into the folder
STAGING_NAME = ".uavgames-staging"
#: signals that end a run cleanly (exit code 128 + signal number)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunStatus(str, Enum):
    """``status`` of ``run.json``."""

    RUNNING = "running"  #: the run is in progress, or its process died (kill -9, power loss)
    COMPLETE = "complete"  #: every file was written
    INTERRUPTED = "interrupted"  #: a signal ended the run early; what it computed is written
    FAILED = "failed"  #: an error ended the run after its first output; ``error`` says which


@dataclass(frozen=True)
class RunOutputs:
    """What :func:`run_to_folder` wrote.

    Attributes
    ----------
    folder : Path
    files : tuple of Path
        The run's files, in the kind's order (MCAP log first, summary last).
    manifest : Path
        ``run.json`` (not in ``files``).
    status : RunStatus
    signal : str or None
        Name of the signal that arrived during the run (``"SIGINT"``, ``"SIGTERM"``), if any.
    exit_code : int
        0, or 128 + the signal number.
    """

    folder: Path
    files: tuple[Path, ...]
    manifest: Path
    status: RunStatus
    signal: str | None
    exit_code: int


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _accepts(fn: Any, name: str) -> bool:
    params = inspect.signature(fn).parameters
    return name in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


def _relative(entry: object) -> PurePosixPath | None:
    """A manifest entry as a relative path inside the folder, or None when it is not one."""
    if not isinstance(entry, str):
        return None
    rel = PurePosixPath(entry)
    if rel.is_absolute() or not rel.parts:
        return None
    try:
        for part in rel.parts:
            safe_stem(part)
    except OutputError:
        return None
    return rel


def _make_folder(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"output folder {folder} exists and is not a folder; choose another --out")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        blocker = next((p for p in [folder, *folder.parents] if p.exists() and not p.is_dir()), None)
        where = f": {blocker} is a file" if blocker is not None else ""
        raise OutputError(f"cannot create the output folder {folder}{where}; choose another --out") from exc
    except OSError as exc:
        raise OutputError(f"cannot create the output folder {folder}: {exc.strerror or exc}; choose a writable "
                          "--out") from exc


def _probe(folder: Path) -> None:
    """Prove the folder writable: create, write and remove a small file."""
    try:
        fd, name = tempfile.mkstemp(prefix=".uavgames-probe-", dir=folder)
        try:
            os.write(fd, b"uavgames")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(name)
    except OSError as exc:
        raise OutputError(f"output folder {folder} is not writable: {exc.strerror or exc}; fix its permissions "
                          "or choose another --out") from exc


def _lock(folder: Path) -> int:
    """Open and lock ``folder/.uavgames.lock`` (kept open: the lock lasts until the fd is closed)."""
    path = folder / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError as exc:
        raise OutputError(f"cannot open the lock file {path}: {exc.strerror or exc}; choose another --out") from exc
    if fcntl is None:  # pragma: no cover
        return fd
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
        os.close(fd)
        raise OutputInUseError(f"output folder {folder} is in use by another uavgames run (pid {holder}, lock "
                               f"{path}); wait for it to end or choose another --out") from exc
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd


class _Folder:
    """An output folder held by this run: the lock, ``run.json``, superseding, staging."""

    def __init__(self, path: Path, scenario, kind: str) -> None:
        self.path, self.scenario, self.kind = path, scenario, kind
        self.manifest_path = path / MANIFEST_NAME
        self.staging = path / STAGING_NAME
        self.started = _now()
        self.files: list[Path] = []
        self.superseded = False
        self._fd: int | None = None

    @classmethod
    def open(cls, out_dir, scenario, kind: str) -> "_Folder":
        folder = cls(Path(out_dir), scenario, kind)
        _make_folder(folder.path)
        _probe(folder.path)
        folder._fd = _lock(folder.path)
        return folder

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def record(self, status: RunStatus, *, exit_reason: str | None = None, signal_name: str | None = None,
               error: str | None = None) -> None:
        """Write ``run.json`` (atomically)."""
        names = [p.relative_to(self.path).as_posix() for p in self.files]
        payload = {"status": status, "scenario": self.scenario.name, "kind": self.kind, "uavgames": __version__,
                   "pid": os.getpid(), "started": self.started, "updated": _now(), "files": names,
                   "exit_reason": exit_reason, "signal": signal_name, "error": error}
        with output_errors(self.manifest_path):
            write_json(self.manifest_path, payload)

    def _previous_files(self) -> list[PurePosixPath]:
        try:
            entries = loads_strict(self.manifest_path.read_text()).get("files", [])
        except (OSError, ValueError, AttributeError):
            return []  # no (readable) record of a previous run: nothing of it is known to delete
        return [rel for rel in map(_relative, entries if isinstance(entries, list) else []) if rel is not None]

    def supersede(self, first_files: list[Path]) -> None:
        """Delete the previous run's files (those its ``run.json`` lists) and record this run as running."""
        if self.superseded:
            return
        with output_errors(self.path):
            for rel in self._previous_files():
                for p in (self.path / rel, self.path / (str(rel) + TMP_SUFFIX)):
                    if p.is_file() or p.is_symlink():
                        p.unlink()
            if self.staging.exists():
                shutil.rmtree(self.staging)
        self.files = list(first_files)
        self.record(RunStatus.RUNNING)
        self.superseded = True

    def publish(self, staged: list[Path]) -> list[Path]:
        """Rename the staged files into the folder (``run.json`` lists them first); returns their final paths."""
        finals = []
        for p in staged:
            try:
                finals.append(self.path / Path(p).resolve().relative_to(self.staging.resolve()))
            except ValueError:
                raise OutputError(f"the kind wrote {p} outside its output folder {self.staging}") from None
        self.files += [f for f in finals if f not in self.files]
        self.record(RunStatus.RUNNING)
        with output_errors(self.path):
            for src, dst in zip(staged, finals):
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
            shutil.rmtree(self.staging, ignore_errors=True)
        return finals


class _StreamedLog:
    """The ``log`` factory given to a kind's ``run`` and the sink it returns: the MCAP log of the run,
    whose first write supersedes the previous run's files."""

    def __init__(self, folder: _Folder) -> None:
        self.folder = folder
        self.stream: McapStream | None = None

    def __call__(self, agent_names=None) -> "_StreamedLog":
        if self.stream is not None:
            raise RuntimeError("a run asked for its log twice")
        name = self.folder.scenario.name
        self.stream = McapStream(log_path(self.folder.path, name), scenario=name, agent_names=agent_names)
        return self

    @property
    def started(self) -> bool:
        return self.stream is not None and self.stream.started

    def start(self, n_agents: int, dt: float, control_dt: float) -> None:
        self.folder.supersede([self.stream.path])
        self.stream.start(n_agents, dt, control_dt)

    def add(self, samples) -> None:
        self.stream.add(samples)

    def abort(self) -> None:
        if self.stream is not None:
            self.stream.abort()


@contextmanager
def _stop_on_signals() -> Iterator[tuple[StopFlag, list[int]]]:
    """A stop flag set by SIGINT/SIGTERM while the block runs (main thread only; else never set)."""
    flag, received = StopFlag(), []
    if threading.current_thread() is not threading.main_thread():
        yield flag, received
        return

    def handler(signum, _frame) -> None:
        received.append(signum)
        flag.set(signal.Signals(signum).name)

    old = {}
    try:
        for s in STOP_SIGNALS:
            old[s] = signal.signal(s, handler)
        yield flag, received
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _write_files(kind, result, folder: _Folder, log: _StreamedLog) -> list[Path]:
    """Finish the streamed log, then the kind's other files via the staging folder."""
    streamed = log.started
    if streamed:
        log.stream.finish(result.exit_reason, result.message, dict(result.metrics))
    else:
        folder.supersede([])
    with output_errors(folder.staging):
        folder.staging.mkdir()
    kwargs = {"with_log": False} if streamed and _accepts(kind.write, "with_log") else {}
    staged = [Path(p) for p in kind.write(result, folder.staging, **kwargs)]
    finals = folder.publish(staged)
    if not streamed:
        return finals
    return [log.stream.path] + [p for p in finals if p != log.stream.path]  # a kind that rewrote it: listed once


def run_to_folder(scenario, out_dir, *, progress: Progress | None = None):
    """Run a validated scenario of any kind and write its files into ``out_dir`` (module doc).

    Parameters
    ----------
    scenario : a validated scenario (``core.registry.load_scenario``)
    out_dir : str or os.PathLike
        The output folder (created).
    progress : callable, optional
        ``progress(fraction)``, passed to the kind's ``run``.

    Returns
    -------
    (RunResult, RunOutputs)
        The kind's result and what was written (files, ``run.json``, status, signal, exit code).

    Raises
    ------
    OutputError
        ``out_dir`` is a file, lies under a file, cannot be created or written, a file name would
        leave it, or writing failed (a full disk).  Raised before any compute for the folder checks.
    OutputInUseError
        Another run holds the folder's lock.
    UavgamesError
        Whatever the kind raises (``BudgetError``, ``ShapeError``, ...), before or during the run.
    """
    kind = get_kind(scenario.kind)
    safe_stem(scenario.name)
    folder = _Folder.open(out_dir, scenario, kind.name)
    log = _StreamedLog(folder)
    try:
        with _stop_on_signals() as (stop, received):
            kwargs: dict[str, Any] = {}
            if _accepts(kind.run, "stop"):
                kwargs["stop"] = stop
            if _accepts(kind.run, "log"):
                kwargs["log"] = log
            result = kind.run(scenario, progress=progress, **kwargs)
            files = _write_files(kind, result, folder, log)
            interrupted = result.exit_reason is ExitReason.INTERRUPTED
            status = RunStatus.INTERRUPTED if interrupted else RunStatus.COMPLETE
            sig = signal.Signals(received[0]) if received else None
            folder.record(status, exit_reason=result.exit_reason.value, signal_name=sig.name if sig else None)
        outputs = RunOutputs(folder.path, tuple(files), folder.manifest_path, status, sig.name if sig else None,
                             128 + int(sig) if sig else 0)
        return result, outputs
    except BaseException as exc:
        log.abort()
        shutil.rmtree(folder.staging, ignore_errors=True)
        if folder.superseded:  # our run.json is the folder's record: say how it ended
            what = f"{type(exc).__name__}: {exc}" if isinstance(exc, (UavgamesError, OSError)) else type(exc).__name__
            try:
                folder.record(RunStatus.FAILED, error=what)
            except OSError:
                pass  # e.g. the disk is full: the record stays "running", which is also true of a dead run
        raise
    finally:
        folder.release()
