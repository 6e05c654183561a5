"""The MCAP log of a containment game: every follower's pose, attitude and containment state, the
leaders' poses and the run summary (JSON messages; opens in Foxglove and PlotJuggler)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap.writer import Writer

from uavgames.core.outputs import atomic_path
from uavgames.io.kindlog import finish_kind_log, pose_message
from uavgames.io.mcaplog import ATTITUDE_SCHEMA, POSE_IN_FRAME_SCHEMA, SUMMARY_SCHEMA, log_path
from uavgames.models.rotations import euler_to_quat

__all__ = ["write_containment_mcap", "CONTAINMENT_STATE_SCHEMA"]

_VEC = {"type": "array", "items": {"type": ["number", "null"]}}
CONTAINMENT_STATE_SCHEMA: dict = {
    "title": "uavgames.ContainmentState",
    "description": "Local containment error xi_i (5.4), outer-loop input u_i (5.55: theta, phi, psi, mu offsets), "
                   "disturbance w_i and total thrust",
    "type": "object",
    "properties": {"timestamp_s": {"type": "number"}, "xi": _VEC, "u": _VEC, "w": _VEC,
                   "thrust_N": {"type": "number"}},
}


def write_containment_mcap(result, out_dir: Path) -> Path:
    """Write ``<name>.mcap`` (to a temporary name, then renamed) and return its path."""
    tr, scn = result.trajectory, result.config
    path = log_path(out_dir, scn.name)
    ns = np.rint(tr.t * 1e9).astype(np.int64).tolist()
    quat = euler_to_quat(tr.euler)  # (K, N, 4) w, x, y, z
    N, M = tr.state.shape[1], tr.leaders.shape[0]
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="uavgames")

        def schema(name, body):
            return w.register_schema(name, "jsonschema", json.dumps(body).encode())

        s_pose, s_att = schema("foxglove.PoseInFrame", POSE_IN_FRAME_SCHEMA), schema("uavgames.Attitude", ATTITUDE_SCHEMA)
        s_state = schema("uavgames.ContainmentState", CONTAINMENT_STATE_SCHEMA)
        s_sum = schema("uavgames.RunSummary", SUMMARY_SCHEMA)
        fol = [(w.register_channel(f"/follower{i + 1}/pose", "json", s_pose),
                w.register_channel(f"/follower{i + 1}/attitude", "json", s_att),
                w.register_channel(f"/follower{i + 1}/containment", "json", s_state)) for i in range(N)]
        lead = [w.register_channel(f"/leader{j + 1}/pose", "json", s_pose) for j in range(M)]
        summary = w.register_channel("/run/summary", "json", s_sum)
        for k, t_ns in enumerate(ns):
            ts = float(tr.t[k])
            for i, (c_pose, c_att, c_state) in enumerate(fol):
                e, ed = tr.euler[k, i].tolist(), tr.euler_des[k, i].tolist()
                msgs = ((c_pose, pose_message(t_ns, tr.state[k, i, :3], quat[k, i])),
                        (c_att, {"timestamp_s": ts, "phi": e[0], "theta": e[1], "psi": e[2], "phi_des": ed[0],
                                 "theta_des": ed[1], "psi_des": ed[2]}),
                        (c_state, {"timestamp_s": ts, "xi": tr.xi[k, i].tolist(), "u": tr.u[k, i].tolist(),
                                   "w": tr.w[k, i].tolist(), "thrust_N": float(tr.thrust[k, i])}))
                for c, m in msgs:
                    w.add_message(c, log_time=t_ns, publish_time=t_ns, sequence=k, data=json.dumps(m).encode())
            for j, c in enumerate(lead):
                w.add_message(c, log_time=t_ns, publish_time=t_ns, sequence=k,
                              data=json.dumps(pose_message(t_ns, tr.leaders[j, :3])).encode())
        finish_kind_log(w, summary, result, ns[-1] if ns else 0)
    return path
