"""Reference trajectories (seed section 2.4.3 and take-off) against hand values and their own
derivatives taken by finite differences (the returned velocity and acceleration are exact
derivatives, so a central difference of the position must match them away from the kinks)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.control.trajectory import Hover, SeedPath, Takeoff
from uavgames.errors import ParameterError


def _fd(traj, t, h=1e-5):
    """Central differences of position (-> velocity) and velocity (-> acceleration)."""
    p_plus, v_plus, _ = traj(t + h)
    p_minus, v_minus, _ = traj(t - h)
    return (p_plus - p_minus) / (2 * h), (v_plus - v_minus) / (2 * h)


# --------------------------------------------------------------------------- Hover


def test_hover_is_constant_with_zero_derivatives_and_its_own_buffers():
    h = Hover(position=(1.0, -2.0, 3.0), yaw=0.7)
    t = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])
    pos, vel, acc = h(t)
    assert pos.shape == vel.shape == acc.shape == (2, 3, 3)
    np.testing.assert_array_equal(pos, np.broadcast_to([1.0, -2.0, 3.0], (2, 3, 3)))
    assert not vel.any() and not acc.any()
    assert h.t_end == 0.0 and h.yaw == 0.7
    pos[0, 0, 0] = 99.0  # a caller may write into the result; the next call is unaffected
    assert h(0.0)[0][0] == 1.0
    assert Hover().position == (0.0, 0.0, 1.0) and Hover().yaw == 0.0
    p0, _, _ = Hover()(2.5)
    assert p0.shape == (3,) and p0.dtype == np.float64
    pi, vi, ai = Hover(position=(1, 2, 3))(np.arange(3))  # integers in, floats out
    assert pi.dtype == vi.dtype == ai.dtype == np.float64
    np.testing.assert_array_equal(pi, [[1.0, 2.0, 3.0]] * 3)


# --------------------------------------------------------------------------- Takeoff


def test_takeoff_quintic_by_hand():
    tk = Takeoff(z0=0.5, z1=2.5, duration=4.0, t0=1.0, xy=(0.3, -0.4), yaw=0.2)
    assert tk.t_end == 5.0
    # s = 1/2 at t = 3: 10/8 - 15/16 + 6/32 = 0.5 of the climb; velocity (30/4 - 60/8 + 30/16) h / T
    pos, vel, acc = tk(np.array([0.0, 1.0, 3.0, 5.0, 9.0]))
    np.testing.assert_allclose(pos[:, 0], 0.3)
    np.testing.assert_allclose(pos[:, 1], -0.4)
    np.testing.assert_allclose(pos[:, 2], [0.5, 0.5, 1.5, 2.5, 2.5], rtol=0, atol=1e-15)
    h = 2.0
    np.testing.assert_allclose(vel[2, 2], h * (30 / 4 - 60 / 8 + 30 / 16) / 4.0, rtol=1e-15)
    assert acc[2, 2] == pytest.approx(h * (60 * 0.5 - 180 * 0.25 + 120 * 0.125) / 16.0, abs=1e-15)
    # zero velocity and acceleration outside (t0, t0 + T) and at the ends
    np.testing.assert_array_equal(vel[[0, 1, 3, 4]], 0.0)
    np.testing.assert_array_equal(acc[[0, 1, 3, 4]], 0.0)
    assert not vel[:, :2].any() and not acc[:, :2].any()
    # s = 1/4 at t = 2: acceleration is positive, at s = 3/4 negative, symmetric
    _, _, a = tk(np.array([2.0, 4.0]))
    assert a[0, 2] == pytest.approx(h * (15 - 11.25 + 1.875) / 16.0, rel=1e-14)
    assert a[1, 2] == pytest.approx(-a[0, 2], rel=1e-12)


def test_takeoff_derivatives_are_exact():
    tk = Takeoff(z0=0.2, z1=1.7, duration=3.0, t0=0.5)
    t = np.linspace(0.6, 3.4, 29)
    _, vel, acc = tk(t)
    v_fd, a_fd = _fd(tk, t)
    np.testing.assert_allclose(vel, v_fd, atol=1e-8)
    np.testing.assert_allclose(acc, a_fd, atol=1e-6)


def test_takeoff_defaults_and_validation():
    short = Takeoff(duration=0.5)  # any positive duration
    assert short.t_end == 0.5 and short(0.25)[0][2] == pytest.approx(0.5, abs=1e-15)
    for t in (0.3, np.zeros((2, 5))):
        for a in short(t):
            assert a.shape == np.shape(t) + (3,)
    tk = Takeoff()
    assert (tk.z0, tk.z1, tk.duration, tk.t0, tk.xy, tk.yaw) == (0.0, 1.0, 4.0, 0.0, (0.0, 0.0), 0.0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ParameterError, match="take-off duration must be > 0 s"):
            Takeoff(duration=bad)


# --------------------------------------------------------------------------- SeedPath


def test_seed_path_defaults_are_the_seeds():
    p = SeedPath()
    assert (p.shape, p.radius, p.omega, p.z, p.ramp_start, p.track_start, p.loops, p.center, p.yaw) == (
        "circle", 1.0, 0.5, 1.0, 10.0, 15.0, 1.0, (0.0, 0.0), 0.0)
    assert p.period == pytest.approx(4 * np.pi, rel=1e-15)
    assert p.t_end == pytest.approx(15.0 + 4 * np.pi, rel=1e-15)


@pytest.mark.parametrize("shape", ["circle", "figure8"])
def test_seed_path_pieces_by_hand(shape):
    r, w, cx, cy, z = 2.0, 0.25, 0.5, -1.5, 1.2
    p = SeedPath(shape=shape, radius=r, omega=w, z=z, ramp_start=4.0, track_start=6.0, loops=1.5,
                 center=(cx, cy))
    wy = 2 * w if shape == "figure8" else w
    assert p.t_end == pytest.approx(6.0 + 1.5 * 2 * np.pi / w, rel=1e-15)
    tau = 3.0
    t = np.array([0.0, 3.99, 4.0, 5.0, 6.0, 6.0 + tau, p.t_end, p.t_end + 7.0])
    pos, vel, acc = p(t)
    rate = r / 2.0
    x = [0.0, 0.0, 0.0, rate * 1.0, r, r * np.cos(w * tau)] + [r * np.cos(w * 1.5 * 2 * np.pi / w)] * 2
    y = [0.0] * 5 + [r * np.sin(wy * tau)] + [r * np.sin(wy * 1.5 * 2 * np.pi / w)] * 2
    np.testing.assert_allclose(pos[:, 0], cx + np.array(x), atol=1e-12)
    np.testing.assert_allclose(pos[:, 1], cy + np.array(y), atol=1e-12)
    np.testing.assert_array_equal(pos[:, 2], z)
    # velocity: 0 hovering, the ramp rate on the ramp (right-continuous at 4 s), the circle's after 6 s
    np.testing.assert_allclose(vel[:, 0], [0, 0, rate, rate, 0.0, -r * w * np.sin(w * tau), 0, 0], atol=1e-12)
    np.testing.assert_allclose(vel[:, 1], [0, 0, 0, 0, r * wy, r * wy * np.cos(wy * tau), 0, 0], atol=1e-12)
    np.testing.assert_allclose(acc[:, 0], [0, 0, 0, 0, -r * w**2, -r * w**2 * np.cos(w * tau), 0, 0], atol=1e-12)
    np.testing.assert_allclose(acc[:, 1], [0, 0, 0, 0, 0.0, -r * wy**2 * np.sin(wy * tau), 0, 0], atol=1e-12)
    assert not vel[:, 2].any() and not acc[:, 2].any()


@pytest.mark.parametrize("shape", ["circle", "figure8"])
def test_seed_path_derivatives_are_exact_on_every_piece(shape):
    p = SeedPath(shape=shape, radius=1.3, omega=0.7, ramp_start=2.0, track_start=5.0, loops=2.0)
    # points inside each smooth piece (not on the kinks at 2, 5 and t_end)
    t = np.concatenate([np.linspace(0.1, 1.9, 5), np.linspace(2.1, 4.9, 7),
                        np.linspace(5.1, p.t_end - 0.1, 41), p.t_end + np.array([0.1, 3.0])])
    _, vel, acc = p(t)
    v_fd, a_fd = _fd(p, t)
    np.testing.assert_allclose(vel, v_fd, atol=1e-8)
    np.testing.assert_allclose(acc, a_fd, atol=1e-6)


def test_seed_path_is_continuous_in_position_at_its_joins():
    p = SeedPath(radius=1.0, omega=0.5, loops=0.3)
    for tj in (p.ramp_start, p.track_start, p.t_end):
        before, _, _ = p(tj - 1e-9)
        at, _, _ = p(tj)
        np.testing.assert_allclose(before, at, atol=1e-8)


def test_figure8_doubles_the_y_frequency_only():
    c = SeedPath(shape="circle")
    e = SeedPath(shape="figure8")
    t = np.linspace(15.0, c.t_end - 0.01, 50)
    pc, _, _ = c(t)
    pe, _, _ = e(t)
    np.testing.assert_allclose(pc[:, 0], pe[:, 0], atol=1e-15)
    np.testing.assert_allclose(pe[:, 1], np.sin(2 * 0.5 * (t - 15.0)), atol=1e-12)
    np.testing.assert_allclose(pc[:, 1], np.sin(0.5 * (t - 15.0)), atol=1e-12)


def test_seed_path_batches_any_shape():
    p = SeedPath(shape="figure8")
    t = np.linspace(0, 40, 24).reshape(2, 3, 4)
    pos, vel, acc = p(t)
    assert pos.shape == vel.shape == acc.shape == (2, 3, 4, 3)
    flat = p(t.ravel())
    for a, b in zip((pos, vel, acc), flat):
        np.testing.assert_array_equal(a.reshape(-1, 3), b)


@pytest.mark.parametrize("kwargs, match", [
    ({"shape": "square"}, "shape must be 'circle' or 'figure8', got 'square'"),
    ({"radius": 0.0}, "radius, omega and loops must be > 0"),
    ({"omega": -0.5}, "radius, omega and loops must be > 0"),
    ({"omega": 0.0}, "radius, omega and loops must be > 0"),
    ({"loops": 0.0}, "radius, omega and loops must be > 0"),
    ({"radius": float("nan")}, "radius, omega and loops must be > 0"),
    ({"ramp_start": 5.0, "track_start": 5.0}, r"track_start \(5.0\) must be later than ramp_start \(5.0\)"),
    ({"ramp_start": 6.0, "track_start": 5.0}, "must be later than ramp_start"),
])
def test_seed_path_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        SeedPath(**kwargs)


def test_seed_path_accepts_the_smallest_valid_values():
    p = SeedPath(radius=1e-9, omega=1e-9, loops=1e-9, ramp_start=0.0, track_start=1e-9)
    assert np.isfinite(p.t_end)


@pytest.mark.parametrize("traj", [Takeoff(z0=0.1, z1=1.3, duration=2.5, t0=0.7), SeedPath(shape="figure8", omega=0.9),
                                  SeedPath(ramp_start=1.0, track_start=2.0)])
def test_times_of_any_dtype_are_taken_in_double_precision(traj):
    """float32 or integer times (a logged clock) give the double-precision reference."""
    t32 = np.linspace(0.0, 30.0, 301, dtype=np.float32)
    for got, ref in zip(traj(t32), traj(t32.astype(np.float64))):
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, ref)
    for got, ref in zip(traj(np.arange(31)), traj(np.arange(31.0))):
        np.testing.assert_array_equal(got, ref)
