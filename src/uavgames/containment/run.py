"""Kind ``containment``: design + simulate -> frozen :class:`ContainmentRun`; write its log, figures
and summary."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavgames.containment.certificate import GlobalLoop, global_loop
from uavgames.containment.figures import containment_figures
from uavgames.containment.hull import HullDistance
from uavgames.containment.log import write_containment_mcap
from uavgames.containment.schema import BuiltContainment
from uavgames.containment.simulate import ContainmentTrajectory, simulate
from uavgames.core.registry import Progress
from uavgames.core.result import RunResult, write_summary
from uavgames.sim.guard import StopSignal

__all__ = ["ContainmentRun", "run", "write", "HULL_SAMPLES"]

#: the hull distance is solved at about this many stored samples (and at the last one)
HULL_SAMPLES = 120


@dataclass(frozen=True, eq=False)
class ContainmentRun(RunResult):
    """One game: the design, the global closed loop and the simulated trajectory.

    Metrics: ``final_positions_m`` (N x 3), ``final_hull_distance_m`` (N, exact distance to the
    leaders' convex hull), ``initial_hull_distance_m`` (N), ``final_thrust_N`` (N, total rotor
    thrust; ``lti``: ``m g + u_mu``), ``hover_thrust_N`` (``m g``), ``max_abs_tilt_rad`` (largest
    roll or pitch reached), ``final_containment_error`` (largest ``|xi_i|`` entry at the end),
    ``global_max_real_eig`` and ``global_l2_gain`` (all followers, ``w -> xi``, as ``analyze``),
    ``global_max_real_eig_worst_case`` / ``global_l2_gain_worst_case`` (with the worst-case
    disturbance of ``disturbance.form`` closed on the well-informed followers; ``None`` without
    ``disturbance.worst_case``) and ``t_end_s``.
    """

    built: BuiltContainment | None = None
    loop: GlobalLoop | None = None
    trajectory: ContainmentTrajectory | None = None
    hull_t: np.ndarray | None = None  #: times of ``hull_distance`` (s)
    hull_distance: np.ndarray | None = None  #: (H, N) [m]


def _hull_series(b: BuiltContainment, tr: ContainmentTrajectory) -> tuple[np.ndarray, np.ndarray]:
    K = tr.t.size
    idx = np.unique(np.r_[np.linspace(0, K - 1, min(K, HULL_SAMPLES)).round().astype(int), K - 1])
    hd = HullDistance(b.leaders, b.followers.shape[0])
    return tr.t[idx], np.array([hd(tr.positions[k]) for k in idx])


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def run(scn, progress: Progress | None = None, *, stop: StopSignal | None = None) -> ContainmentRun:
    """Solve the followers' games, certify the whole loop, and fly the followers."""
    b = scn.to_domain()
    loop = global_loop(b.design)
    loop_wc = global_loop(b.design, worst_case=True, form=b.sim.worst_case_form) if b.sim.worst_case else None
    tr = simulate(b.design, b.leaders, b.followers, b.sim, b.params, stop=stop,
                  progress=None if progress is None else (lambda f: progress(0.95 * f)))
    hull_t, hull = _hull_series(b, tr)
    if progress is not None:
        progress(1.0)
    metrics = {
        "final_positions_m": tr.positions[-1].tolist(),
        "final_hull_distance_m": hull[-1].tolist(),
        "initial_hull_distance_m": hull[0].tolist(),
        "final_thrust_N": tr.thrust[-1].tolist(),
        "hover_thrust_N": b.params.weight,
        "max_abs_tilt_rad": float(np.max(np.abs(tr.euler[..., :2]))),
        "final_containment_error": float(np.max(np.abs(tr.xi[-1]))),
        "global_max_real_eig": loop.max_real_eig,
        "global_max_real_eig_worst_case": None if loop_wc is None else loop_wc.max_real_eig,
        "global_l2_gain": _finite(loop.l2_gain),
        "global_l2_gain_worst_case": None if loop_wc is None else _finite(loop_wc.l2_gain),
        "t_end_s": tr.t_end,
    }
    return ContainmentRun(scn, tr.exit_reason, tr.message, metrics, built=b, loop=loop, trajectory=tr,
                          hull_t=hull_t, hull_distance=hull)


def write(result: ContainmentRun, out_dir: Path) -> list[Path]:
    """MCAP log (``/follower<i>/pose``, ``/leader<j>/pose``, ``/follower<i>/containment``,
    ``/run/summary``), figures like Figs 28-33 and ``<name>-summary.json``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [write_containment_mcap(result, out_dir)]
    paths += containment_figures(result, out_dir)
    return paths + [write_summary(result, out_dir)]
