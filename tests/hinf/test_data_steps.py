"""A hand-built StateData / OutputData is checked as collect_data checks its own: Simpson's rule of
Algorithms 3-4 needs an even number of samples per interval and a positive period."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.errors import ShapeError
from uavgames.hinf.data import OutputData, StateData


@pytest.mark.parametrize("cls, key", [(StateData, "x"), (OutputData, "y")])
@pytest.mark.parametrize("steps", [3, 1, 0, -2, 2.0, True])
def test_odd_or_non_integer_steps_are_rejected(cls, key, steps):
    z = np.zeros((40, 2))
    with pytest.raises(ShapeError, match="steps must be an even integer >= 2"):
        cls(dt=0.01, steps=steps, starts=np.array([0, 10]), **{key: z}, u=z, d=z[:, :1])


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf")])
def test_bad_period_is_rejected(dt):
    z = np.zeros((40, 2))
    with pytest.raises(ShapeError, match="dt must be a positive finite sampling period"):
        StateData(dt=dt, steps=4, starts=np.array([0, 10]), x=z, u=z, d=z[:, :1])


def test_even_steps_of_any_integer_type_are_accepted():
    z = np.zeros((40, 2))
    for steps in (2, 4, np.int64(10)):
        data = StateData(dt=0.01, steps=steps, starts=np.array([0, 10]), x=z, u=z, d=z[:, :1])
        assert data.T == pytest.approx(0.01 * steps) and data.n_groups == 2
