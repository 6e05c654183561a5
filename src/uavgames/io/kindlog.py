"""What the scenario kinds that write their own MCAP logs (pursuit, containment, the flight master) share:
a ``foxglove.PoseInFrame`` message, the summary's metrics, and the end of the log."""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["pose_message", "summary_metrics", "finish_kind_log"]


def pose_message(ns: int, p, q_wxyz=(1.0, 0.0, 0.0, 0.0)) -> dict:
    """A ``foxglove.PoseInFrame`` message in the world frame at ``ns`` nanoseconds (``sec`` / ``nsec`` split)."""
    return {"timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}, "frame_id": "world",
            "pose": {"position": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
                     "orientation": {"x": float(q_wxyz[1]), "y": float(q_wxyz[2]), "z": float(q_wxyz[3]),
                                     "w": float(q_wxyz[0])}}}


def summary_metrics(metrics) -> dict:
    """Metrics for the ``/run/summary`` message of a kind's own log: numbers and lists of numbers (a bool
    is 1.0 / 0.0, a missing or non-finite value ``null``; nested lists, e.g. N x 3 positions, allowed)."""
    def one(v):
        if v is None:
            return None
        if isinstance(v, (list, tuple, np.ndarray)):
            return [one(x) for x in v]
        f = float(v)
        return f if math.isfinite(f) else None

    return {str(k): one(v) for k, v in dict(metrics).items()}


def finish_kind_log(writer, channel: int, result, end_ns: int) -> None:
    """End a kind's own log: the ``/run/summary`` message (scenario, exit reason, message, metrics) at
    ``end_ns``, the ``uavgames`` metadata record, and the footer."""
    scn = result.config
    body = {"scenario": scn.name, "exit_reason": result.exit_reason.value, "message": result.message,
            "metrics": summary_metrics(result.metrics)}
    writer.add_message(channel, log_time=end_ns, publish_time=end_ns, sequence=0,
                       data=json.dumps(body, allow_nan=False).encode())
    writer.add_metadata("uavgames", {"scenario": scn.name, "kind": scn.kind})
    writer.finish()
