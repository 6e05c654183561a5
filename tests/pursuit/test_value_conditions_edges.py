"""pursuit.value: Theorem 2's condition flags at their boundaries and their message, the named
delta error, and a zero relative position on an unequal-weight axis next to an equal-weight one
(issue 13: surviving mutants of _conditions, ExactValue._delta and ExactValue._abs_p)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.errors import ShapeError
from uavgames.pursuit import ExactValue
from uavgames.pursuit.value import theorem2_conditions


def test_equal_weights_meet_the_seeds_condition():
    # r_e >= r_p with equality: the seed's Theorem 2 applies (and the exact condition too, lam_p > lam_e)
    c = theorem2_conditions(2.0, 1.0, [1.0, 1.0], [0.5, 0.5], [0.5, 0.8])
    assert c.seed_weights.tolist() == [True, True] and c.seed_holds is True
    assert c.holds is True and c.message == ""


def test_a_smaller_evader_weight_fails_the_seeds_condition_only():
    # r_e = 0.6 < r_p = 1, but lam_p / r_p = 2 > lam_e / r_e = 1.67: the value exists, the seed's test says no
    c = theorem2_conditions(2.0, 1.0, [1.0], [1.0], [0.6])
    assert c.seed_weights.tolist() == [False] and c.seed_holds is False
    assert c.value_weights.tolist() == [True] and c.holds is True and c.message == ""


def test_every_failing_axis_is_named_in_one_message():
    # lam_p / r_p = 1 <= lam_e / r_e on axes 0 and 2 (1.0 / 0.5 = 2, 1.0 / 1.0 = 1), not on axis 1
    c = theorem2_conditions(2.0, 1.0, [1.0, 1.0, 1.0], [2.0, 0.2, 2.0], [0.5, 1.0, 1.0])
    assert c.value_weights.tolist() == [False, True, False] and c.holds is False
    assert c.message.startswith("Theorem 2 fails: axis 0: lambda_p/r_p = 1 <= lambda_e/r_e = 2, axis 2: ")
    assert "axis 1" not in c.message


@pytest.mark.parametrize("delta", [np.zeros(3), np.zeros((4, 1)), 0.0])
def test_a_delta_of_the_wrong_length_is_named(delta):
    v = ExactValue.of(2.0, 1.0, [1.0, 1.0], [1.0, 1.0], [0.6, 1.0])
    with pytest.raises(ShapeError) as e:
        v.value(delta)
    assert str(e.value).startswith("delta must have shape (..., 2)")


def test_a_zero_axis_beside_an_equal_weight_axis_adds_nothing():
    # the value is a sum over axes; axis 0 has r_p = r_e (closed form), axis 1 not (Newton): at delta_1 = 0
    # the value and the gradient are those of axis 0 alone (a one-axis game as the reference)
    two = ExactValue.of(2.0, 1.0, [1.0, 3.0], [1.0, 1.0], [1.0, 0.6])
    one = ExactValue.of(2.0, 1.0, [1.0], [1.0], [1.0])
    d = np.array([[0.7, 0.0], [-1.3, 0.0]])
    np.testing.assert_allclose(two.value(d), one.value(d[:, :1]), rtol=1e-14)
    np.testing.assert_allclose(two.axis_values(d)[:, 1], 0.0, atol=0)
    np.testing.assert_allclose(two.gradient(d)[:, 0], one.gradient(d[:, :1])[:, 0], rtol=1e-14)


def test_a_relative_position_whose_square_underflows_has_a_zero_gradient():
    # q delta^2 = 3e-400 underflows to 0 while sign(delta) = 1: the gradient there is 0 (the true one is
    # ~ 2 sqrt(q / (lam_p / r_p - lam_e / r_e)) delta ~ 1e-200), on both the closed-form and the Newton axis
    two = ExactValue.of(2.0, 1.0, [1.0, 3.0], [1.0, 1.0], [1.0, 0.6])
    g = two.gradient(np.array([1e-200, 1e-200]))
    assert np.all(np.abs(g) <= 1e-150)


def test_two_failing_conditions_are_joined_in_one_message():
    # lam_p = lam_e fails the speed condition, and lam_p / r_p = 1 <= lam_e / r_e = 2 fails axis 0
    c = theorem2_conditions(1.0, 1.0, [1.0], [1.0], [0.5])
    assert c.speed is False and c.holds is False and c.seed_holds is False
    first, second = c.message.split("; axis 0: ")
    assert first.startswith("Theorem 2 fails: lambda_p = 1 <= lambda_e = 1: the pursuer must be faster")
    assert second.startswith("lambda_p/r_p = 1 <= lambda_e/r_e = 2")


def test_the_value_keeps_its_conditions():
    v = ExactValue.of(2.0, 1.0, [1.0, 1.0], [1.0, 1.0], [0.6, 1.0])
    assert v.conditions.holds is True and v.conditions.seed_weights.tolist() == [False, True]
    assert v.conditions.seed_holds is False and v.conditions.value_weights.tolist() == [True, True]
