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
"""

from __future__ import annotations

import json
import math
import os
import pathlib

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from uavgames import __version__
from uavgames.models.layout import EULER, N_STATE, POS, VEL
from uavgames.models.rotations import euler_to_quat
from uavgames.sim.result import SimResult

__all__ = ["write_mcap", "read_mcap_summary", "agent_topic_prefixes"]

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
        "metrics": {"type": "object", "additionalProperties": {"anyOf": [_NUM, {"type": "array", "items": _NUM}]}},
    },
}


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


def _check(result: SimResult) -> tuple[int, int]:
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


def write_mcap(
    result: SimResult,
    path: str | os.PathLike,
    *,
    scenario: str = "",
    agent_names: list[str] | None = None,
    metrics: dict | None = None,
) -> pathlib.Path:
    """Write a simulation result as an MCAP log (JSON messages).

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

    Notes
    -----
    Messages are written in time order, all agents' topics at each sample.
    The pose orientation is the body-to-Earth quaternion
    :func:`uavgames.models.rotations.euler_to_quat` of the Euler angles.
    """
    k, n = _check(result)
    prefixes = agent_topic_prefixes(n, agent_names)
    metrics = _metrics(dict(metrics or {}))
    exit_reason = getattr(result.exit_reason, "value", str(result.exit_reason))
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    t = np.asarray(result.t, dtype=float)
    t_ns = np.rint(t * 1e9).astype(np.int64).tolist()
    t_s = t.tolist()
    states = np.asarray(result.states, dtype=float)
    pos = states[:, :, POS]
    vel = states[:, :, VEL]
    eta = states[:, :, EULER]
    quat = euler_to_quat(eta)  # (K, N, 4) [w, x, y, z]
    with np.errstate(invalid="ignore", over="ignore"):
        pos_err = np.asarray(result.pos_ref, dtype=float) - pos
        vel_err = np.asarray(result.vel_ref, dtype=float) - vel
        pos_err_norm = np.linalg.norm(pos_err, axis=-1)

    pos_l = _tolist(pos)
    quat_l = _tolist(quat)
    eta_l = _tolist(eta)
    eta_des_l = _tolist(result.euler_des)
    thrust_l = _tolist(result.thrust)
    torque_l = _tolist(result.torque)
    rotor_l = _tolist(result.rotor_speed)
    fdes_l = _tolist(result.force_des)
    perr_l = _tolist(pos_err)
    perr_n_l = _tolist(pos_err_norm)
    verr_l = _tolist(vel_err)

    dumps = json.JSONEncoder(allow_nan=False, separators=(",", ":")).encode

    try:
        with open(path, "wb") as stream:
            writer = Writer(stream, compression=_compression())
            writer.start(profile="", library=f"uavgames {__version__}")
            sid = {
                name: writer.register_schema(
                    name=name,
                    encoding=_SCHEMA_ENCODING,
                    data=json.dumps(schema).encode(),
                )
                for name, schema in (
                    ("foxglove.PoseInFrame", POSE_IN_FRAME_SCHEMA),
                    ("uavgames.Attitude", ATTITUDE_SCHEMA),
                    ("uavgames.Command", COMMAND_SCHEMA),
                    ("uavgames.TrackingError", ERROR_SCHEMA),
                    ("uavgames.RunSummary", SUMMARY_SCHEMA),
                )
            }

            def channel(topic: str, schema: str) -> int:
                return writer.register_channel(
                    topic=topic, message_encoding=_MESSAGE_ENCODING, schema_id=sid[schema]
                )

            chans = [
                (
                    channel(f"{p}/pose", "foxglove.PoseInFrame"),
                    channel(f"{p}/attitude", "uavgames.Attitude"),
                    channel(f"{p}/command", "uavgames.Command"),
                    channel(f"{p}/error", "uavgames.TrackingError"),
                )
                for p in prefixes
            ]
            summary_ch = channel("/run/summary", "uavgames.RunSummary")

            add = writer.add_message
            for i in range(k):
                ns = t_ns[i]
                ts = t_s[i]
                stamp = {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
                for j, (c_pose, c_att, c_cmd, c_err) in enumerate(chans):
                    p = pos_l[i][j]
                    q = quat_l[i][j]
                    e = eta_l[i][j]
                    ed = eta_des_l[i][j]
                    pose = {
                        "timestamp": stamp,
                        "frame_id": "world",
                        "pose": {
                            "position": {"x": p[0], "y": p[1], "z": p[2]},
                            "orientation": {"x": q[1], "y": q[2], "z": q[3], "w": q[0]},
                        },
                    }
                    att = {
                        "timestamp_s": ts,
                        "phi": e[0],
                        "theta": e[1],
                        "psi": e[2],
                        "phi_des": ed[0],
                        "theta_des": ed[1],
                        "psi_des": ed[2],
                    }
                    cmd = {
                        "timestamp_s": ts,
                        "thrust_N": thrust_l[i][j],
                        "torque_N_m": torque_l[i][j],
                        "rotor_speed_rad_s": rotor_l[i][j],
                        "force_des_N": fdes_l[i][j],
                    }
                    err = {
                        "timestamp_s": ts,
                        "position_error_m": perr_l[i][j],
                        "position_error_norm_m": perr_n_l[i][j],
                        "velocity_error_m_s": verr_l[i][j],
                    }
                    add(c_pose, ns, dumps(pose).encode(), ns, i)
                    add(c_att, ns, dumps(att).encode(), ns, i)
                    add(c_cmd, ns, dumps(cmd).encode(), ns, i)
                    add(c_err, ns, dumps(err).encode(), ns, i)

            summary = {
                "scenario": scenario,
                "exit_reason": exit_reason,
                "message": str(result.message),
                "metrics": metrics,
            }
            t_end = t_ns[-1] if k else 0
            add(summary_ch, t_end, dumps(summary).encode(), t_end, 0)
            writer.add_metadata(
                "uavgames",
                {
                    "version": __version__,
                    "scenario": scenario,
                    "n_agents": str(n),
                    "n_samples": str(k),
                    "dt": repr(float(result.dt)),
                    "control_dt": repr(float(result.control_dt)),
                    "exit_reason": exit_reason,
                    "agents": ",".join(p[1:] for p in prefixes),
                },
            )
            writer.finish()
    except BaseException:
        path.unlink(missing_ok=True)
        raise
    return path


def read_mcap_summary(path: str | os.PathLike) -> dict[str, int]:
    """Message count per topic of an MCAP file.

    Parameters
    ----------
    path : str or os.PathLike
        MCAP file.

    Returns
    -------
    dict of str to int
        ``{topic: message_count}`` for every channel (0 for channels without
        messages).  Uses the file's statistics record when present, otherwise
        counts the messages.
    """
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        if summary is not None and summary.statistics is not None:
            counts = summary.statistics.channel_message_counts
            return {
                ch.topic: int(counts.get(cid, 0))
                for cid, ch in sorted(summary.channels.items())
            }
        out: dict[str, int] = {}
        stream.seek(0)
        for _schema, channel, _message in make_reader(stream).iter_messages():
            out[channel.topic] = out.get(channel.topic, 0) + 1
        return out

