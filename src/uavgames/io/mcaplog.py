"""MCAP logs of simulation results, readable by Foxglove and PlotJuggler.

One file holds, per agent ``N`` (topic prefix ``/uavN`` or ``/<name>``):

``/uavN/pose``
    ``foxglove.PoseInFrame`` (position and body-to-Earth orientation
    quaternion in frame ``"world"``).
``/uavN/attitude``
    Euler angles and desired Euler angles [rad].
``/uavN/command``
    Applied thrust, torques and rotor speeds, and the desired force.
``/uavN/error``
    Position error ``xi_d - xi``, its norm, and velocity error ``V_d - V``.

and one ``/run/summary`` message at the last sample time (exit reason,
message, metrics).  Messages are JSON (``message_encoding="json"``) with
JSON-schema channel schemas (``schema encoding "jsonschema"``).  Log and
publish times are integer nanoseconds of :attr:`SimResult.t`.  Non-finite
values (e.g. of a diverged run) are written as JSON ``null``.

Crash safety: :class:`McapStream` writes the log while the run proceeds; the
simulator hands it the samples at least once per second of wall time
(:mod:`uavgames.sim.guard`) and every block ends its chunk, so a killed run
loses at most the last second.  Such a log has no footer: read it with
:func:`iter_recovered` (the standard ``mcap.reader.NonSeekingReader``, stopped
at the last complete record) or ``read_mcap_summary``.  :func:`write_mcap`
writes a finished result through the same class, so the messages are defined
once.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import struct
from contextlib import contextmanager
from types import SimpleNamespace

import numpy as np
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import MCAP0_MAGIC, CompressionType, Writer

from uavgames import __version__
from uavgames.core.outputs import inside, safe_stem
from uavgames.errors import OutputError
from uavgames.models.layout import EULER, N_STATE, POS, VEL
from uavgames.models.rotations import euler_to_quat
from uavgames.sim.result import SimResult

__all__ = ["write_mcap", "McapStream", "iter_recovered", "read_mcap_summary", "agent_topic_prefixes", "log_path"]

try:  # what a chunk cut short raises when it is decompressed
    from zstandard import ZstdError as _ZstdError
except ImportError:  # pragma: no cover - depends on the environment
    _ZstdError = ValueError
try:
    from lz4.frame import LZ4FrameError as _LZ4Error  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - depends on the environment
    _LZ4Error = ValueError
_DECOMPRESSION_ERRORS = (_ZstdError, _LZ4Error)

#: a chunk is closed at the first sample boundary after this many message bytes, so that every chunk holds
#: whole samples (a kill mid-write then loses whole samples only, never some of one sample's topics)
CHUNK_BYTES = 2**20
_SCHEMA_ENCODING = "jsonschema"
_MESSAGE_ENCODING = "json"

_NUM = {"type": ["number", "null"]}


def _vec(n: int, desc: str) -> dict:
    return {"type": "array", "items": _NUM, "minItems": n, "maxItems": n, "description": desc}


def _num(desc: str) -> dict:
    return {**_NUM, "description": desc}


#: JSON schema of ``foxglove.PoseInFrame`` (as published by foxglove/schemas).
POSE_IN_FRAME_SCHEMA: dict = {
    "title": "foxglove.PoseInFrame",
    "description": "A timestamped pose for an object or reference frame in 3D space",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "title": "time",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
            },
            "description": "Timestamp of pose",
        },
        "frame_id": {
            "type": "string",
            "description": "Frame of reference for pose position and orientation",
        },
        "pose": {
            "title": "foxglove.Pose",
            "description": "Pose in 3D space",
            "type": "object",
            "properties": {
                "position": {
                    "title": "foxglove.Vector3",
                    "description": "Point denoting position in 3D space",
                    "type": "object",
                    "properties": {
                        "x": {"type": "number", "description": "x coordinate length"},
                        "y": {"type": "number", "description": "y coordinate length"},
                        "z": {"type": "number", "description": "z coordinate length"},
                    },
                },
                "orientation": {
                    "title": "foxglove.Quaternion",
                    "description": "Quaternion denoting orientation in 3D space",
                    "type": "object",
                    "properties": {
                        "x": {"type": "number", "description": "x value"},
                        "y": {"type": "number", "description": "y value"},
                        "z": {"type": "number", "description": "z value"},
                        "w": {"type": "number", "description": "w value"},
                    },
                },
            },
        },
    },
}

ATTITUDE_SCHEMA: dict = {
    "title": "uavgames.Attitude",
    "description": "Euler angles (ZYX 3-2-1) and desired Euler angles [rad]",
    "type": "object",
    "properties": {
        "timestamp_s": _num("Sample time [s]"),
        "phi": _num("Roll [rad]"),
        "theta": _num("Pitch [rad]"),
        "psi": _num("Yaw [rad]"),
        "phi_des": _num("Desired roll [rad]"),
        "theta_des": _num("Desired pitch [rad]"),
        "psi_des": _num("Desired yaw [rad]"),
    },
}

COMMAND_SCHEMA: dict = {
    "title": "uavgames.Command",
    "description": "Applied thrust, torques and rotor speeds; desired force",
    "type": "object",
    "properties": {
        "timestamp_s": _num("Sample time [s]"),
        "thrust_N": _num("Total thrust [N]"),
        "torque_N_m": _vec(3, "Body torques [N m]"),
        "rotor_speed_rad_s": _vec(4, "Rotor speeds [rad/s]"),
        "force_des_N": _vec(3, "Desired force, Earth frame [N]"),
    },
}

ERROR_SCHEMA: dict = {
    "title": "uavgames.TrackingError",
    "description": "Tracking errors (desired minus actual), Earth frame",
    "type": "object",
    "properties": {
        "timestamp_s": _num("Sample time [s]"),
        "position_error_m": _vec(3, "Position error xi_d - xi [m]"),
        "position_error_norm_m": _num("Norm of the position error [m]"),
        "velocity_error_m_s": _vec(3, "Velocity error V_d - V [m/s]"),
    },
}

SUMMARY_SCHEMA: dict = {
    "title": "uavgames.RunSummary",
    "description": "Outcome of a simulation run",
    "type": "object",
    "properties": {
        "scenario": {"type": "string"},
        "exit_reason": {"type": "string"},
        "message": {"type": "string"},
        "metrics": {"type": "object", "additionalProperties": {"anyOf": [
            _NUM, {"type": "array", "items": {"anyOf": [_NUM, {"type": "array", "items": _NUM}]}}]}},
    },
}


_SCHEMAS = (
    ("foxglove.PoseInFrame", POSE_IN_FRAME_SCHEMA),
    ("uavgames.Attitude", ATTITUDE_SCHEMA),
    ("uavgames.Command", COMMAND_SCHEMA),
    ("uavgames.TrackingError", ERROR_SCHEMA),
    ("uavgames.RunSummary", SUMMARY_SCHEMA),
)
#: each agent's topics (``/<prefix>/<topic>``) and their schemas, in the order of :func:`_messages`
_AGENT_TOPICS = (("pose", "foxglove.PoseInFrame"), ("attitude", "uavgames.Attitude"),
                 ("command", "uavgames.Command"), ("error", "uavgames.TrackingError"))


def agent_topic_prefixes(n_agents: int, agent_names: list[str] | None = None) -> list[str]:
    """Topic prefixes of the agents, e.g. ``["/uav0", "/uav1"]``.

    Parameters
    ----------
    n_agents : int
        Number of agents.
    agent_names : list of str, optional
        One name per agent (non-empty, unique, no ``/`` or whitespace);
        default ``uav0, uav1, ...``.

    Returns
    -------
    list of str
    """
    if agent_names is None:
        return [f"/uav{i}" for i in range(n_agents)]
    names = [str(a) for a in agent_names]
    if len(names) != n_agents:
        raise ValueError(f"agent_names has {len(names)} entries for {n_agents} agents")
    if len(set(names)) != len(names):
        raise ValueError(f"agent_names must be unique, got {names}")
    for a in names:
        if not a or "/" in a or any(c.isspace() for c in a) or a == "run":
            raise ValueError(f"invalid agent name {a!r} (empty, '/', whitespace or 'run')")
    return [f"/{a}" for a in names]


def _tolist(a: np.ndarray) -> list:
    """Nested lists of Python floats, non-finite entries as ``None``."""
    a = np.asarray(a, dtype=float)
    bad = ~np.isfinite(a)
    if not bad.any():
        return a.tolist()
    obj = a.astype(object)
    obj[bad] = None
    return obj.tolist()


def _metrics(metrics: dict) -> dict[str, float | None | list]:
    """Floats (or lists of floats, e.g. per-follower values); non-finite -> null."""
    def one(k, v):
        try:
            f = float(v)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"metric {k!r} is not a float or a list of floats: {v!r}") from exc
        return f if math.isfinite(f) else None

    out: dict[str, float | None | list] = {}
    for k, v in metrics.items():
        out[str(k)] = [one(k, x) for x in v] if isinstance(v, (list, tuple, np.ndarray)) else one(k, v)
    return out


def _compression() -> CompressionType:
    try:
        import zstandard  # noqa: F401

        return CompressionType.ZSTD
    except ImportError:  # pragma: no cover - depends on the environment
        try:
            import lz4  # noqa: F401

            return CompressionType.LZ4
        except ImportError:
            return CompressionType.NONE


def _check(result) -> tuple[int, int]:
    """(K, N) of a result or a block of samples whose arrays fit together, else ValueError."""
    t = np.asarray(result.t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"result.t must be 1-D, got shape {t.shape}")
    k = t.shape[0]
    states = np.asarray(result.states)
    if states.ndim != 3 or states.shape[0] != k:
        raise ValueError(f"result.states must be (K={k}, N, {N_STATE}), got {states.shape}")
    n = states.shape[1]
    expected = {
        "pos_ref": (k, n, 3),
        "vel_ref": (k, n, 3),
        "force_des": (k, n, 3),
        "euler_des": (k, n, 3),
        "thrust": (k, n),
        "torque": (k, n, 3),
        "rotor_speed": (k, n, 4),
    }
    for name, shape in expected.items():
        got = np.shape(getattr(result, name))
        if got != shape:
            raise ValueError(f"result.{name} must have shape {shape}, got {got}")
    if k and (not np.all(np.isfinite(t)) or t.min() < 0.0):
        raise ValueError("result.t must be finite and non-negative for MCAP timestamps")
    return k, n


#: the SimResult arrays a log is made of (a block of samples has the same attributes)
_SAMPLE_FIELDS = ("t", "states", "pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed")
#: samples per block when a finished result is written (bounds the memory of the JSON conversion)
_BLOCK = 5000

_dumps = json.JSONEncoder(allow_nan=False, separators=(",", ":")).encode


def log_path(out_dir: str | os.PathLike, scenario: str) -> pathlib.Path:
    """The log of scenario ``scenario`` in ``out_dir``: ``<out_dir>/<scenario>.mcap`` (a safe name, inside)."""
    return inside(out_dir, f"{safe_stem(scenario)}.mcap")


def _open_new(path: pathlib.Path):
    """Open ``path`` for writing, truncated, without following a symbolic link there."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0)
    return os.fdopen(os.open(path, flags, 0o644), "wb")


class McapStream:
    """An MCAP log written while a run proceeds (the :class:`~uavgames.sim.guard.SampleSink` of
    :func:`~uavgames.sim.quadsim.simulate`); :func:`write_mcap` writes a finished result with it.

    :meth:`start` writes the header, schemas and channels; each :meth:`add` writes a block of
    samples as messages and closes the chunk (``Writer.flush``), so everything added is in the
    file at once; :meth:`finish` adds the ``/run/summary`` message, the ``uavgames`` metadata,
    the summary section and the footer.  A log that was never finished (the process was killed)
    holds every block added before; :func:`iter_recovered` reads it.

    Writing errors (a full disk, a read-only file system) raise
    :class:`~uavgames.errors.OutputError` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        The log file (parent folders are created; a file there is replaced, a symbolic link is refused).
    scenario : str, optional
        Scenario name (``/run/summary`` message and metadata).
    agent_names : list of str, optional
        Topic prefix of each agent (see :func:`agent_topic_prefixes`).
    """

    def __init__(self, path: str | os.PathLike, *, scenario: str = "", agent_names: list[str] | None = None) -> None:
        self.path = pathlib.Path(path)
        self.scenario = scenario
        self._names = None if agent_names is None else list(agent_names)
        self._file = None
        self._writer: Writer | None = None
        self.n_samples = 0
        self._last_ns = 0
        self.started = False  #: True once :meth:`start` has created the file

    # -- SampleSink -------------------------------------------------------------------------
    def start(self, n_agents: int, dt: float, control_dt: float) -> None:
        """Create the file and write the header, schemas and channels of ``n_agents`` agents."""
        if self.started:
            raise RuntimeError(f"MCAP log {self.path} was already started")
        self._prefixes = agent_topic_prefixes(n_agents, self._names)  # checked before the file is touched
        self.n_agents, self.dt, self.control_dt = n_agents, float(dt), float(control_dt)
        with self._io("create"):
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = _open_new(self.path)
            writer = Writer(self._file, compression=_compression(), chunk_size=2**62)  # chunks: see add()
            writer.start(profile="", library=f"uavgames {__version__}")
            sid = {name: writer.register_schema(name=name, encoding=_SCHEMA_ENCODING, data=json.dumps(schema).encode())
                   for name, schema in _SCHEMAS}

            def channel(topic: str, schema: str) -> int:
                return writer.register_channel(topic=topic, message_encoding=_MESSAGE_ENCODING, schema_id=sid[schema])

            self._chans = [tuple(channel(f"{p}/{topic}", schema) for topic, schema in _AGENT_TOPICS)
                           for p in self._prefixes]
            self._summary_ch = channel("/run/summary", "uavgames.RunSummary")
            writer.flush()
            self._writer = writer
        self.started = True

    def add(self, samples) -> None:
        """Write a block of consecutive samples (the SimResult arrays, (m, N, ...)) and close its chunk."""
        if self._writer is None:
            raise RuntimeError(f"MCAP log {self.path}: add() before start()")
        k, n = _check(samples)
        if n != self.n_agents:
            raise ValueError(f"a block of {n} agents for a log of {self.n_agents} agents")
        if k == 0:
            return
        add, flush = self._writer.add_message, self._writer.flush
        with self._io("write"):
            pending, last = 0, None
            for c, ns, data, seq in _messages(samples, self._chans, self.n_samples):
                if seq != last and pending >= CHUNK_BYTES:  # chunks end between samples, never inside one
                    flush()
                    pending = 0
                add(c, ns, data, ns, seq)
                pending, last = pending + len(data), seq
            flush()
        self.n_samples += k
        self._last_ns = int(np.rint(float(samples.t[-1]) * 1e9))

    # -- end of the log ---------------------------------------------------------------------
    def finish(self, exit_reason, message: str, metrics: dict | None = None) -> pathlib.Path:
        """The ``/run/summary`` message (at the last sample time), the metadata and the footer."""
        if self._writer is None:
            raise RuntimeError(f"MCAP log {self.path}: finish() before start()")
        metrics = _metrics(dict(metrics or {}))
        reason = getattr(exit_reason, "value", str(exit_reason))
        summary = {"scenario": self.scenario, "exit_reason": reason, "message": str(message), "metrics": metrics}
        with self._io("finish"):
            t_end = self._last_ns
            self._writer.add_message(self._summary_ch, t_end, _dumps(summary).encode(), t_end, 0)
            self._writer.add_metadata("uavgames", {
                "version": __version__, "scenario": self.scenario, "n_agents": str(self.n_agents),
                "n_samples": str(self.n_samples), "dt": repr(self.dt), "control_dt": repr(self.control_dt),
                "exit_reason": reason, "agents": ",".join(p[1:] for p in self._prefixes)})
            self._writer.finish()
            self._file.close()
        self._writer = self._file = None
        return self.path

    def abort(self) -> None:
        """Close the file without a footer (what was added stays readable with :func:`iter_recovered`)."""
        f, self._file, self._writer = self._file, None, None
        if f is not None:
            try:
                f.close()
            except OSError:
                pass

    @contextmanager
    def _io(self, what: str):
        try:
            yield
        except OutputError:
            raise
        except OSError as exc:
            self.abort()
            raise OutputError(f"cannot {what} the MCAP log {self.path}: {exc.strerror or exc}; free disk space or "
                              "choose another --out") from exc


def _messages(samples, chans: list[tuple[int, int, int, int]], first: int):
    """(channel, log time [ns], JSON bytes, sequence) of every message of a block, in time order."""
    t = np.asarray(samples.t, dtype=float)
    t_ns = np.rint(t * 1e9).astype(np.int64).tolist()
    t_s = t.tolist()
    states = np.asarray(samples.states, dtype=float)
    pos, vel, eta = states[:, :, POS], states[:, :, VEL], states[:, :, EULER]
    quat = euler_to_quat(eta)  # (K, N, 4) [w, x, y, z]
    with np.errstate(invalid="ignore", over="ignore"):
        pos_err = np.asarray(samples.pos_ref, dtype=float) - pos
        vel_err = np.asarray(samples.vel_ref, dtype=float) - vel
        pos_err_norm = np.linalg.norm(pos_err, axis=-1)
    pos_l, quat_l, eta_l, eta_des_l = _tolist(pos), _tolist(quat), _tolist(eta), _tolist(samples.euler_des)
    thrust_l, torque_l, rotor_l = _tolist(samples.thrust), _tolist(samples.torque), _tolist(samples.rotor_speed)
    fdes_l, perr_l, verr_l = _tolist(samples.force_des), _tolist(pos_err), _tolist(vel_err)
    perr_n_l = _tolist(pos_err_norm)
    for i, (ns, ts) in enumerate(zip(t_ns, t_s)):
        seq = first + i
        stamp = {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
        for j, (c_pose, c_att, c_cmd, c_err) in enumerate(chans):
            p, q, e, ed = pos_l[i][j], quat_l[i][j], eta_l[i][j], eta_des_l[i][j]
            pose = {"timestamp": stamp, "frame_id": "world",
                    "pose": {"position": {"x": p[0], "y": p[1], "z": p[2]},
                             "orientation": {"x": q[1], "y": q[2], "z": q[3], "w": q[0]}}}
            att = {"timestamp_s": ts, "phi": e[0], "theta": e[1], "psi": e[2],
                   "phi_des": ed[0], "theta_des": ed[1], "psi_des": ed[2]}
            cmd = {"timestamp_s": ts, "thrust_N": thrust_l[i][j], "torque_N_m": torque_l[i][j],
                   "rotor_speed_rad_s": rotor_l[i][j], "force_des_N": fdes_l[i][j]}
            err = {"timestamp_s": ts, "position_error_m": perr_l[i][j], "position_error_norm_m": perr_n_l[i][j],
                   "velocity_error_m_s": verr_l[i][j]}
            yield c_pose, ns, _dumps(pose).encode(), seq
            yield c_att, ns, _dumps(att).encode(), seq
            yield c_cmd, ns, _dumps(cmd).encode(), seq
            yield c_err, ns, _dumps(err).encode(), seq


def write_mcap(
    result: SimResult,
    path: str | os.PathLike,
    *,
    scenario: str = "",
    agent_names: list[str] | None = None,
    metrics: dict | None = None,
) -> pathlib.Path:
    """Write a finished simulation result as an MCAP log (JSON messages), with :class:`McapStream`.

    Parameters
    ----------
    result : SimResult
        Simulation trajectory (K samples, N agents).
    path : str or os.PathLike
        Output file; parent directories are created.  Overwritten if present.
    scenario : str, optional
        Scenario name, stored in the ``/run/summary`` message and in the
        ``uavgames`` metadata record.
    metrics : mapping, optional
        The run's metrics, stored in the ``/run/summary`` message.
    agent_names : list of str, optional
        Topic prefix of each agent (``/<name>/pose``...); default
        ``uav0, uav1, ...``.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    ValueError
        If array shapes are inconsistent, ``result.t`` is negative or
        non-finite, or ``agent_names`` is invalid.
    TypeError
        If a metric is not convertible to float.
    OutputError
        If the file cannot be written (an ``OSError``); no partial file is left.

    Notes
    -----
    Messages are written in time order, all agents' topics at each sample.
    The pose orientation is the body-to-Earth quaternion
    :func:`uavgames.models.rotations.euler_to_quat` of the Euler angles.
    """
    k, n = _check(result)
    agent_topic_prefixes(n, agent_names)  # names and metrics are checked before the file is touched
    _metrics(dict(metrics or {}))
    path = pathlib.Path(path)
    log = McapStream(path, scenario=scenario, agent_names=agent_names)
    try:
        log.start(n, result.dt, result.control_dt)
        for k0 in range(0, k, _BLOCK):
            log.add(SimpleNamespace(**{f: getattr(result, f)[k0:k0 + _BLOCK] for f in _SAMPLE_FIELDS}))
        log.finish(result.exit_reason, result.message, metrics)
    except BaseException:
        log.abort()
        path.unlink(missing_ok=True)
        raise
    return path


def _finished(path: str | os.PathLike) -> bool:
    """Whether the file ends with the MCAP magic (a footer was written)."""
    with open(path, "rb") as f:
        if f.seek(0, os.SEEK_END) < 2 * len(MCAP0_MAGIC):
            return False
        f.seek(-len(MCAP0_MAGIC), os.SEEK_END)
        return f.read() == MCAP0_MAGIC


def iter_recovered(path: str | os.PathLike):
    """``(schema, channel, message)`` of every complete chunk of a log, finished or not.

    A log whose writer was killed has no summary or footer, so ``make_reader(f).iter_messages()``
    cannot open it; the standard linear reader (:class:`mcap.reader.NonSeekingReader`, chunk CRCs
    checked) reads it record by record.  This generator stops quietly at the first record that
    cannot be read -- the one the writer was writing when it died: a cut inside a record shows
    up as an end of file, a short read or a chunk that does not decompress or fails its CRC.
    Messages come in file order (time order for uavgames logs).
    """
    with open(path, "rb") as f:
        try:
            yield from NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False)
        except (EndOfFile, McapError, struct.error, ValueError, *_DECOMPRESSION_ERRORS):
            return


def read_mcap_summary(path: str | os.PathLike) -> dict[str, int]:
    """Message count per topic of an MCAP file.

    Parameters
    ----------
    path : str or os.PathLike
        MCAP file (a log that was never finished is counted up to its last complete chunk).

    Returns
    -------
    dict of str to int
        ``{topic: message_count}`` for every channel (0 for channels without
        messages).  Uses the file's statistics record when present, otherwise
        counts the messages.
    """
    out: dict[str, int] = {}
    if _finished(path):
        with open(path, "rb") as stream:
            summary = make_reader(stream).get_summary()
        if summary is not None and summary.statistics is not None:
            counts = summary.statistics.channel_message_counts
            return {ch.topic: int(counts.get(cid, 0)) for cid, ch in sorted(summary.channels.items())}
    for _schema, channel, _message in iter_recovered(path):
        out[channel.topic] = out.get(channel.topic, 0) + 1
    return out
