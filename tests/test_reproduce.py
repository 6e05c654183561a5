"""Rows of `uavgames reproduce` whose verdicts are computed, not copied."""

from uavgames.single.rows import row_lyapunov, row_step_region


def test_lyapunov_row_holds_under_assumption_1():
    row = row_lyapunov()
    assert row.verdict == "holds"
    assert "max simulated dV/dt = -" in row.ours


def test_step_region_row_shows_theorem_1_is_not_global_with_the_pid_loop():
    row = row_step_region()
    assert row.verdict == "differs"
    assert "16/16 steps converge" in row.check
    assert "converge up to 1.75 m; from 2.00 m" in row.ours
