"""What every nominal flight must show (tests/flight/test_flight.py and the reproduce row's flight in
tests/flight/test_kind.py): the planned FSM course, no failsafe, TRACK_PATH 10 s after take-off, live links,
and the followers' formation error within a bound.

Bounds are measured, not tuned (see FORMATION_RMS_BOUND).
"""

from __future__ import annotations

#: [m], followers' rms formation error along TRACK_PATH (measured at TIME_SCALE 1.5 on 2 cores: 0.07-0.15 /
#: 0.16-0.42 / 0.33-0.56 m for followers 1 / 2 / 3 from 0 % to 30 % loss with 50 ms jitter)
FORMATION_RMS_BOUND = 0.4
FORMATION_RMS_BOUND_HEAVY = 0.8
EXPECTED = ["TAKEOFF", "HOVER", "TRACK_PATH", "SAFE_LAND", "IDLE"]


def check_nominal(out: dict, bound: float | None = FORMATION_RMS_BOUND) -> None:
    """``out``: a flight report (``uavgames fly --json``); ``bound`` None skips the formation error."""
    # every vehicle's whole timeline and failsafes in the message: a failsafe of one vehicle shows in
    # the others' timelines (the formation policy holds them), so one vehicle alone does not say why
    story = [(v.get("name"), v["final_state"], v["failsafes"],
              [(round(tr["t_s"], 3), tr["to"], tr["reason"]) for tr in v["timeline"]]) for v in out["vehicles"]]
    assert out["exit_reason"] == "landed", (out["exit_reason"], story)
    for v in out["vehicles"]:
        assert v["final_state"] == "IDLE", story
        assert [tr["to"] for tr in v["timeline"]] == EXPECTED, story
        assert v["failsafes"] == [], story
        track = next(tr["t_s"] for tr in v["timeline"] if tr["to"] == "TRACK_PATH")
        start = next(tr["t_s"] for tr in v["timeline"] if tr["to"] == "TAKEOFF")
        # TRACK_PATH 10 s after take-off: at the first tick at or after it (a loaded machine skips ticks)
        assert 10.0 - 1e-9 <= track - start <= 10.25
        link = v["link"]
        assert link["setpoints_sent"] > 1000 and link["mocap_received"] > 500 and link["telemetry_received"] > 100
    followers = out["vehicles"][1:]
    assert bound is None or all(v["formation_rms_error_m"] < bound for v in followers), \
        [v["formation_rms_error_m"] for v in followers]
