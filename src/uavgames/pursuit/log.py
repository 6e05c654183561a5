"""The MCAP log of a pursuit game: both players' poses, the game state and the run summary
(JSON messages; opens in Foxglove and PlotJuggler like the quadrotor logs)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap.writer import Writer

from uavgames.core.outputs import atomic_path
from uavgames.io.kindlog import finish_kind_log, pose_message
from uavgames.io.mcaplog import POSE_IN_FRAME_SCHEMA, SUMMARY_SCHEMA, log_path

__all__ = ["write_pursuit_mcap", "GAME_STATE_SCHEMA", "PLAYERS"]

PLAYERS = ("pursuer", "evader")

_VEC = {"type": "array", "items": {"type": ["number", "null"]}}
GAME_STATE_SCHEMA: dict = {
    "title": "uavgames.PursuitState",
    "description": "Relative position delta = xi_p - xi_e (3.10), its norm and both players' velocities",
    "type": "object",
    "properties": {"timestamp_s": {"type": "number"}, "delta_m": _VEC, "distance_m": {"type": "number"},
                   "v_pursuer_m_s": _VEC, "v_evader_m_s": _VEC},
}


def write_pursuit_mcap(result, out_dir: Path) -> Path:
    """Write ``<name>.mcap`` (to a temporary name, then renamed) and return its path."""
    g, scn = result.game, result.config
    path = log_path(out_dir, scn.name)
    ns = np.round(g.t * 1e9).astype(np.int64)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="uavgames")
        pose_schema = w.register_schema("foxglove.PoseInFrame", "jsonschema", json.dumps(POSE_IN_FRAME_SCHEMA).encode())
        state_schema = w.register_schema("uavgames.PursuitState", "jsonschema", json.dumps(GAME_STATE_SCHEMA).encode())
        sum_schema = w.register_schema("uavgames.RunSummary", "jsonschema", json.dumps(SUMMARY_SCHEMA).encode())
        chans = [w.register_channel(f"/{p}/pose", "json", pose_schema) for p in PLAYERS]
        state = w.register_channel("/game/state", "json", state_schema)
        summary = w.register_channel("/run/summary", "json", sum_schema)
        delta = g.delta[:, 0]
        for i, t_ns in enumerate(ns.tolist()):
            for c, xi in zip(chans, (g.xi_p[i, 0], g.xi_e[i, 0])):
                w.add_message(c, log_time=t_ns, publish_time=t_ns, sequence=i, data=json.dumps(pose_message(t_ns, xi)).encode())
            msg = {"timestamp_s": float(g.t[i]), "delta_m": delta[i].tolist(),
                   "distance_m": float(np.linalg.norm(delta[i])), "v_pursuer_m_s": g.v_p[i, 0].tolist(),
                   "v_evader_m_s": g.v_e[i, 0].tolist()}
            w.add_message(state, log_time=t_ns, publish_time=t_ns, sequence=i, data=json.dumps(msg).encode())
        finish_kind_log(w, summary, result, int(ns[-1]) if ns.size else 0)
    return path
