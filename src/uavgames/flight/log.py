"""The master's crash-safe MCAP log: poses, set points, FSM transitions, link statistics and
failsafe events (JSON messages), with the open chunk closed at least once a second, so a master
killed with SIGKILL leaves a log that :func:`uavgames.io.mcaplog.iter_recovered` reads up to its last
second."""

from __future__ import annotations

import json
import time
from pathlib import Path

from mcap.writer import CompressionType, Writer

from uavgames.io.kindlog import pose_message
from uavgames.io.mcaplog import POSE_IN_FRAME_SCHEMA

__all__ = ["FlightLog", "FLUSH_PERIOD_S"]

#: the open chunk is written out at least this often [s of wall time]
FLUSH_PERIOD_S = 0.5

_OBJ = {"type": "object"}


class FlightLog:
    """``FlightLog(path, vehicle_names)``; ``pose``, ``setpoint``, ``event`` add messages; ``tick()``
    closes the chunk when :data:`FLUSH_PERIOD_S` has passed; ``close()`` writes the footer."""

    def __init__(self, path: Path, names: list[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "wb")
        w = Writer(self._f, compression=CompressionType.NONE)
        w.start(profile="", library="uavgames flight")
        pose = w.register_schema("foxglove.PoseInFrame", "jsonschema", json.dumps(POSE_IN_FRAME_SCHEMA).encode())
        obj = w.register_schema("uavgames.FlightEvent", "jsonschema", json.dumps(_OBJ).encode())
        self._pose = {n: w.register_channel(f"/{n}/pose", "json", pose) for n in names}
        self._sp = {n: w.register_channel(f"/{n}/setpoint", "json", obj) for n in names}
        self._ch = {topic: w.register_channel(f"/{topic}", "json", obj)
                    for topic in ("fsm/transition", "link/stats", "failsafe", "run/summary")}
        self._w = w
        self._seq = 0
        self._last_flush = time.monotonic()
        w.flush()
        self._f.flush()

    def _add(self, channel: int, t: float, body: dict) -> None:
        ns = max(0, int(round(t * 1e9)))
        self._seq += 1
        self._w.add_message(channel, ns, json.dumps(body, allow_nan=False).encode(), ns, self._seq)

    def pose(self, name: str, t: float, pos, quat_wxyz) -> None:
        self._add(self._pose[name], t, pose_message(max(0, int(round(t * 1e9))), pos, quat_wxyz))

    def setpoint(self, name: str, t: float, body: dict) -> None:
        self._add(self._sp[name], t, body)

    def event(self, topic: str, t: float, body: dict) -> None:
        self._add(self._ch[topic], t, body)

    def tick(self) -> None:
        now = time.monotonic()
        if now - self._last_flush >= FLUSH_PERIOD_S:
            self._w.flush()  # closes the open chunk
            self._f.flush()
            self._last_flush = now

    def close(self, summary: dict | None = None, t: float = 0.0) -> Path:
        if summary is not None:
            self.event("run/summary", t, summary)
        self._w.finish()
        self._f.close()
        return self.path
