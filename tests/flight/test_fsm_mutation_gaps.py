"""The flight state machine's record (every transition's time, source, target and reason), its
thresholds at their exact values, its configuration bounds, and the NED map of a position
(issue 13: mutation survivors of flight.fsm and flight.frames)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.flight.frames import T_NED, vec_from_ned, vec_to_ned
from uavgames.flight.fsm import FlightState, FsmConfig, Transition, VehicleFsm

S = FlightState


def test_position_to_ned_is_the_rotation_by_pi_about_x():
    rng = np.random.default_rng(4)
    v = rng.normal(size=(6, 3))
    np.testing.assert_array_equal(vec_to_ned(v), v @ T_NED.T)
    np.testing.assert_array_equal(vec_to_ned([1, 2, 3]), [1.0, -2.0, -3.0])  # north, west -> east, up -> down
    np.testing.assert_array_equal(vec_from_ned([1.0, -2.0, -3.0]), [1.0, 2.0, 3.0])
    assert np.linalg.det(T_NED) == 1.0


@pytest.mark.parametrize("kw, match", [
    ({"track_after": 10.0, "track_until": 10.0}, "the path must end after TRACK_PATH starts"),
    ({"track_after": 10.0, "track_until": 9.0}, "track_until = 9 s <= track_after = 10 s"),
    ({"hover_height": 0.1, "land_height": 0.1}, "hover height 0.1 m must be above the landing height 0.1 m"),
    ({"hover_height": 0.05, "land_height": 0.1}, "must be above the landing height"),
])
def test_config_rejects_equal_or_reversed_bounds(kw, match):
    kw = {"hover_height": 1.0, **kw}
    with pytest.raises(ValueError, match=match):
        FsmConfig(**kw)


def test_transition_record_as_a_dict():
    tr = Transition(2.5, S.HOVER, S.TRACK_PATH, "because")
    assert tr.to_dict() == {"t_s": 2.5, "from": "HOVER", "to": "TRACK_PATH", "reason": "because"}


def _records(f):
    return [(tr.t, tr.source, tr.target, tr.reason) for tr in f.timeline]


def test_every_threshold_fires_at_its_exact_value_and_is_recorded():
    cfg = FsmConfig(hover_height=1.0, takeoff_tolerance=0.25, track_after=10.0, track_until=30.0,
                    land_height=0.125, mocap_timeout=0.5)
    f = VehicleFsm(cfg)
    t0 = 2.0  # take-off at 2 s: the path times count from take-off, not from 0
    assert f.command(t0, "takeoff")
    assert f.step(3.0, 0.7, 0.5) is S.TAKEOFF  # below 1.0 - 0.25; mocap age exactly at the timeout is not silence
    assert f.step(4.0, 0.75, 0.0) is S.HOVER  # exactly hover_height - tolerance
    assert f.step(11.5, 1.0, 0.0) is S.HOVER  # 9.5 s after take-off
    assert f.step(t0 + 10.0, 1.0, 0.0) is S.TRACK_PATH  # exactly track_after after take-off
    assert f.step(31.5, 1.0, 0.0) is S.TRACK_PATH
    assert f.step(t0 + 30.0, 1.0, 0.0) is S.SAFE_LAND  # exactly track_until after take-off
    assert f.step(33.0, 0.126, 0.0) is S.SAFE_LAND
    assert f.step(34.0, 0.125, 0.0) is S.IDLE  # exactly land_height
    assert _records(f) == [
        (2.0, S.IDLE, S.TAKEOFF, "takeoff command"),
        (4.0, S.TAKEOFF, S.HOVER, "hover height reached"),
        (12.0, S.HOVER, S.TRACK_PATH, "10 s after take-off"),
        (32.0, S.TRACK_PATH, S.SAFE_LAND, "path finished"),
        (34.0, S.SAFE_LAND, S.IDLE, "on the ground: rotors stopped"),
    ]
    assert f.failsafes == [] and not f.blind


def test_mocap_silence_just_past_the_timeout_is_recorded():
    f = VehicleFsm(FsmConfig(hover_height=1.0, mocap_timeout=0.5))
    f.command(1.0, "takeoff")
    f.step(1.5, 0.2, 0.5)
    assert f.state is S.TAKEOFF
    f.step(1.75, 0.3, 0.625)
    assert f.state is S.SAFE_LAND and f.blind
    assert f.failsafes == [{"t_s": 1.75, "event": "mocap_silent", "age_s": 0.625, "state": "TAKEOFF"}]
    assert _records(f)[-1] == (1.75, S.TAKEOFF, S.SAFE_LAND, "failsafe: no motion capture for 0.625 s")
    f.step(2.0, 0.0, 0.625)  # blind: the master does not stop the rotors on a height it cannot see
    assert f.state is S.SAFE_LAND
    f.landed_blind(2.5)
    assert f.state is S.IDLE
    assert _records(f)[-1] == (2.5, S.SAFE_LAND, S.IDLE, "vehicle disarmed on the ground")


def test_commands_are_recorded_with_their_time_and_reason():
    f = VehicleFsm(FsmConfig(hover_height=1.0, track_after=5.0, track_until=20.0))
    f.command(0.5, "takeoff")
    f.step(1.0, 1.0, 0.0)
    f.step(6.0, 1.0, 0.0)
    assert f.state is S.TRACK_PATH
    assert f.command(7.25, "hold") and f.state is S.HOVER and f.held
    assert f.step(19.0, 1.0, 0.0) is S.HOVER  # held: no return to TRACK_PATH
    assert f.step(20.5, 1.0, 0.0) is S.SAFE_LAND  # exactly track_until after take-off, still held
    assert _records(f)[-2:] == [(7.25, S.TRACK_PATH, S.HOVER, "hold: a vehicle left the formation"),
                                (20.5, S.HOVER, S.SAFE_LAND, "path finished (held)")]
    assert f.command(21.0, "emergency") and f.state is S.EMERGENCY_LAND
    assert _records(f)[-1] == (21.0, S.SAFE_LAND, S.EMERGENCY_LAND, "emergency command")

    g = VehicleFsm(FsmConfig(hover_height=1.0))
    g.command(0.0, "takeoff")
    assert g.command(1.5, "land")
    assert _records(g)[-1] == (1.5, S.TAKEOFF, S.SAFE_LAND, "land command")
    assert g.command(2.0, "emergency") and g.state is S.EMERGENCY_LAND  # SAFE_LAND is airborne
    assert g.command(2.5, "emergency") is False and g.command(2.5, "land") is False  # nothing changes
    assert len(g.timeline) == 3


def test_steps_before_the_first_take_off_stay_idle():
    f = VehicleFsm(FsmConfig(hover_height=1.0))
    for t in (0.0, 0.5, 100.0):
        assert f.step(t, None, 0.0) is S.IDLE
        assert f.step(t, 0.0, 99.0) is S.IDLE  # no failsafe on the ground
    assert f.timeline == [] and f.failsafes == [] and f.t_takeoff is None
