"""The flight state machine (seed 2.4.2) and the NED boundary, as pure logic."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.flight.frames import euler_to_ned, quat_from_ned, quat_to_ned, vec_from_ned, vec_to_ned
from uavgames.flight.fsm import AIRBORNE, FlightState, FsmConfig, VehicleFsm
from uavgames.models.rotations import euler_to_quat, euler_to_rotation, quat_to_rotation

S = FlightState


def test_ned_round_trips_and_rotation():
    rng = np.random.default_rng(0)
    T = np.diag([1.0, -1.0, -1.0])
    for _ in range(20):
        v = rng.normal(size=3)
        np.testing.assert_array_equal(vec_from_ned(vec_to_ned(v)), v)
        assert vec_to_ned(v)[2] == -v[2]  # down = -up
        eta = rng.uniform([-1, -1, -np.pi], [1, 1, np.pi])
        q = euler_to_quat(eta)
        np.testing.assert_allclose(quat_from_ned(quat_to_ned(q)), q)
        # the NED quaternion is the body-to-Earth rotation seen from the NED axes: T R T
        np.testing.assert_allclose(quat_to_rotation(quat_to_ned(q)), T @ euler_to_rotation(eta) @ T, atol=1e-12)
        # and the Euler angles map (phi, theta, psi) -> (phi, -theta, -psi)
        np.testing.assert_allclose(euler_to_rotation(euler_to_ned(eta)), T @ euler_to_rotation(eta) @ T, atol=1e-12)


def _fsm(**kw):
    return VehicleFsm(FsmConfig(hover_height=1.0, track_after=10.0, track_until=30.0, **kw))


def _fly(f, t_end, height, dt=0.1, age=0.0):
    t = 0.0
    while t <= t_end + 1e-9:
        f.step(t, height(t), age)
        t += dt
    return f


def test_nominal_sequence_and_timeline():
    f = _fsm()
    assert f.command(0.0, "takeoff") and f.state is S.TAKEOFF

    def height(t):
        return min(1.0, t / 3.0) if t < 30.5 else max(0.0, 1.0 - (t - 30.5) / 3.0)

    _fly(f, 40.0, height)
    states = [tr.target for tr in f.timeline]
    assert states == [S.TAKEOFF, S.HOVER, S.TRACK_PATH, S.SAFE_LAND, S.IDLE]
    t_track = f.timeline[2].t
    assert t_track == pytest.approx(10.0, abs=0.11)  # TRACK_PATH 10 s after take-off
    assert f.timeline[3].t == pytest.approx(30.0, abs=0.11)
    assert f.timeline[4].reason.startswith("on the ground")


@pytest.mark.parametrize("at", [S.TAKEOFF, S.HOVER, S.TRACK_PATH, S.SAFE_LAND])
def test_emergency_from_every_airborne_state(at):
    f = _fsm()
    f.command(0.0, "takeoff")
    t = 0.0
    heights = {S.TAKEOFF: 0.5, S.HOVER: 1.0, S.TRACK_PATH: 1.0, S.SAFE_LAND: 0.8}
    for _ in range(400):
        if f.state is at:
            break
        if at is S.SAFE_LAND and f.state is S.HOVER:
            f.command(t, "land")
        t += 0.1
        f.step(t, heights[at] if f.state is not S.TAKEOFF or at is S.TAKEOFF else 1.0, 0.0)
    assert f.state is at
    assert f.command(t, "emergency") and f.state is S.EMERGENCY_LAND
    f.step(t + 0.1, 0.05, 0.0)
    assert f.state is S.IDLE


def test_mocap_silence_is_a_blind_safe_land():
    f = _fsm()
    f.command(0.0, "takeoff")
    f.step(1.0, 0.5, 0.4)
    assert f.state is S.TAKEOFF
    f.step(1.1, 0.5, 0.51)
    assert f.state is S.SAFE_LAND and f.blind and f.failsafes[0]["event"] == "mocap_silent"
    f.step(1.2, 0.05, 0.6)  # no poses: the height cannot end it
    assert f.state is S.SAFE_LAND
    f.landed_blind(3.0)
    assert f.state is S.IDLE


def test_hold_keeps_hover_until_the_path_ends():
    f = _fsm()
    f.command(0.0, "takeoff")
    _fly(f, 12.0, lambda t: 1.0)
    assert f.state is S.TRACK_PATH
    assert f.command(12.0, "hold") and f.state is S.HOVER and f.held
    f.step(20.0, 1.0, 0.0)
    assert f.state is S.HOVER
    f.step(30.0, 1.0, 0.0)
    assert f.state is S.SAFE_LAND


def test_commands_that_do_not_apply_change_nothing():
    f = _fsm()
    assert not f.command(0.0, "land") and not f.command(0.0, "emergency") and f.state is S.IDLE
    assert f.command(0.0, "takeoff") and not f.command(0.1, "takeoff")
    assert AIRBORNE >= {S.TAKEOFF, S.HOVER, S.TRACK_PATH, S.SAFE_LAND, S.EMERGENCY_LAND}
    with pytest.raises(ValueError):
        FsmConfig(hover_height=1.0, track_after=10.0, track_until=5.0)
