"""Gain parsing of (2.15)/(2.22) and the feasibility bound of (2.10)-(2.12): behaviour the mutation
run found unpinned (docs/mutation.md)."""

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID, AttitudeState
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.inversion import MIN_FZ_FRACTION, desired_attitude, feasible_force
from uavgames.errors import NotPositiveDefiniteError, ShapeError, SingularAttitudeError
from uavgames.models.quadrotor import QuadrotorParams

P = QuadrotorParams()


def test_zero_pid_gain_is_allowed_negative_is_not():
    pid = AttitudePID(I=(0.0, 0.0, 0.0))  # a PD loop: (2.15) with I = 0
    assert pid.I == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"^attitude PID gain D must be finite and >= 0"):
        AttitudePID(D=(1.0, -1.0, 1.0))
    with pytest.raises(ShapeError, match=r"^attitude PID gain I needs 3 entries"):
        AttitudePID(I=(1.0,))


def test_attitude_state_zeros_is_uninitialised_with_zero_arrays():
    s = AttitudeState.zeros((2,))
    assert s.initialized is False
    for a in (s.integral, s.eta_des_prev):
        assert isinstance(a, np.ndarray) and a.shape == (2, 3) and not a.any()
    assert s.integral is not s.eta_des_prev


def test_backstepping_gains_from_a_list_or_a_diagonal_matrix_become_float_tuples():
    for k1 in ([2, 2, 3], np.array([2, 2, 3]), np.diag([2, 2, 3]), [[2, 0, 0], [0, 2, 0], [0, 0, 3]]):
        g = BacksteppingGains(K1=k1, K2=np.diag([1.5, 1.5, 3.0]))
        assert g.K1 == (2.0, 2.0, 3.0) and type(g.K1) is tuple and all(type(v) is float for v in g.K1)
        assert g.K2 == (1.5, 1.5, 3.0) and type(g.K2) is tuple
        hash(g)  # a frozen dataclass of tuples is hashable


def test_backstepping_gain_must_be_strictly_positive():
    """K1, K2 > 0 (positive definite, seed 2.27/2.30): a zero entry is rejected, naming the gain."""
    with pytest.raises(NotPositiveDefiniteError, match=r"^K1 must be positive definite"):
        BacksteppingGains(K1=(1.0, 0.0, 1.0))
    with pytest.raises(NotPositiveDefiniteError, match=r"^K2 must be positive definite"):
        BacksteppingGains(K2=np.diag([1.0, 1.0, 0.0]))


def test_feasible_force_threshold_is_a_fraction_of_the_weight():
    thr = MIN_FZ_FRACTION * P.weight  # 1e-6 of the weight m g, about 4.6e-6 N
    assert P.weight == pytest.approx(P.mass * P.g, rel=1e-15)
    f = np.array([[0.0, 0.0, thr], [0.0, 0.0, thr * (1 + 1e-9)], [0.0, 0.0, 0.5 * thr], [1.0, 0.0, 2e-6]])
    np.testing.assert_array_equal(feasible_force(f, P), [False, True, False, False])


def test_singular_batch_reports_the_bad_entries():
    f = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, -1.0], [0.0, 0.0, 3.0], [1.0, 0.0, 0.0]])
    with pytest.raises(SingularAttitudeError, match=r"entries \[1, 3\], f_zd = \[-1.0, 0.0\] N"):
        desired_attitude(f, 0.0, P)
