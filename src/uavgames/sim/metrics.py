"""Scalar metrics computed from a :class:`~uavgames.sim.result.SimResult`."""

from __future__ import annotations

import numpy as np

from uavgames.errors import ParameterError
from uavgames.sim.result import ExitReason, RunningMetrics, SimResult

#: default of ``hover_window`` [s]: the seed scenarios hover at their end point for the last 2 s
HOVER_WINDOW = 2.0


def _per_agent(err: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RMS, max and last value over each agent's own samples; err, valid (K, N) -> three (N,)."""
    n_valid = np.maximum(valid.sum(axis=0), 1)
    rms = np.sqrt(np.sum(np.where(valid, err**2, 0.0), axis=0) / n_valid)
    mx = np.max(np.where(valid, err, 0.0), axis=0)
    final = err[n_valid - 1, np.arange(err.shape[1])]
    return rms, mx, final


def running_from_samples(result: SimResult, *, hover_window: float = HOVER_WINDOW,
                         t_mark: float | None = None) -> RunningMetrics:
    """The :class:`RunningMetrics` of a result that stores every control period (the reference's way to
    report what the compiled kernel accumulates; used before decimating)."""
    if result.sample_every != 1:
        raise ParameterError("running_from_samples needs every control period stored (sample_every 1)")
    err = np.linalg.norm(result.position_error, axis=-1)
    valid = result.valid
    t = result.t
    tilt = np.maximum(np.abs(result.euler[..., 0]), np.abs(result.euler[..., 1]))
    window = (t >= t[-1] - hover_window)[:, None] & valid
    mark = np.full(err.shape[1], np.nan)
    if t_mark is not None and t[-1] >= t_mark:
        mark = err[int(np.searchsorted(t, t_mark))]
    return RunningMetrics(
        sum_sq_err=np.sum(np.where(valid, err**2, 0.0), axis=0), max_err=np.max(np.where(valid, err, 0.0), axis=0),
        last_err=_per_agent(err, valid)[2], max_tilt=np.max(np.where(valid, tilt, 0.0), axis=0),
        window_thrust=np.sum(np.where(window, result.thrust, 0.0), axis=0),
        window_count=np.sum(window, axis=0).astype(float), err_at_mark=mark, count=valid.sum(axis=0).astype(float),
        hover_window=float(hover_window), t_mark=t_mark)


def _running(result: SimResult, hover_window: float, t_mark: float | None) -> RunningMetrics:
    r = result.running
    if r.hover_window != hover_window or (t_mark is not None and r.t_mark != t_mark):
        raise ParameterError(f"this run kept its running metrics for hover_window {r.hover_window} s and t_mark "
                             f"{r.t_mark}; asked for {hover_window} and {t_mark}: rerun with those in SimConfig, "
                             "or store every sample (sim.sample_dt = control_dt)")
    return r


def _tracking_from_running(result: SimResult, r: RunningMetrics, weight, t_traj_end) -> dict:
    rms = np.sqrt(r.sum_sq_err / np.maximum(r.count, 1))
    finished = result.agent_exit == ExitReason.FINISHED.value
    out = {
        "rms_position_error_m": float(np.max(rms)),
        "max_position_error_m": float(np.max(r.max_err)),
        "final_position_error_m": float(np.max(r.last_err)),
        "t_end_s": float(result.t_last),
        "n_agents": int(rms.size),
        "n_finished": int(np.sum(finished)),
    }
    use = finished if finished.any() else np.ones(rms.size, dtype=bool)
    if np.sum(r.window_count[use]) > 0:
        out["hover_thrust_N"] = float(np.sum(r.window_thrust[use]) / np.sum(r.window_count[use]))
    out["max_tilt_deg"] = float(np.degrees(np.max(r.max_tilt)))
    if weight is not None:
        out["weight_N"] = float(weight)
    if t_traj_end is not None and result.t_last >= t_traj_end and np.all(np.isfinite(r.err_at_mark)):
        out["position_error_at_trajectory_end_m"] = float(np.max(r.err_at_mark))
    return out


def tracking_metrics(result: SimResult, *, t_traj_end: float | None = None, weight: float | None = None,
                     hover_window: float = HOVER_WINDOW) -> dict[str, float]:
    """Tracking metrics of a run (worst agent where there are several).

    Only each agent's own samples count (``result.valid``): an agent frozen
    after failing under ``stop_on='all'`` does not contribute its frozen tail.

    Parameters
    ----------
    result : SimResult
    t_traj_end : float, optional
        Time at which the reference stops moving (e.g. ``SeedPath.t_end``); adds
        ``position_error_at_trajectory_end_m``.
    weight : float, optional
        m g [N]; adds ``weight_N`` for comparison with ``hover_thrust_N``.
    hover_window : float
        ``hover_thrust_N`` is the mean applied thrust over the last
        ``hover_window`` seconds of the run (the vehicle hovers at the end
        point there in the seed scenarios).

    Returns
    -------
    dict
        ``rms_position_error_m`` (RMS over time of the Euclidean error),
        ``max_position_error_m``, ``final_position_error_m``,
        ``hover_thrust_N`` (finished agents, omitted if none has samples in the
        window), ``max_tilt_deg``, ``t_end_s``, ``n_agents``, ``n_finished``, and
        the optional keys.
    """
    if result.sample_every != 1:  # decimated or no samples: the running metrics over every control period
        return _tracking_from_running(result, _running(result, hover_window, t_traj_end), weight, t_traj_end)
    err = np.linalg.norm(result.position_error, axis=-1)  # (K, N)
    t = result.t
    valid = result.valid  # samples of each agent's own run (frozen agents excluded)
    rms, mx, final = _per_agent(err, valid)
    finished = result.agent_exit == ExitReason.FINISHED.value
    out = {
        "rms_position_error_m": float(np.max(rms)),
        "max_position_error_m": float(np.max(mx)),
        "final_position_error_m": float(np.max(final)),
        "t_end_s": float(t[-1]),
        "n_agents": int(err.shape[1]),
        "n_finished": int(np.sum(finished)),
    }
    window = (t >= t[-1] - hover_window)[:, None] & valid & (finished if finished.any() else True)
    if window.any():  # omitted (not NaN) when no agent has samples in the window
        out["hover_thrust_N"] = float(np.mean(result.thrust[window]))
    tilt = np.maximum(np.abs(result.euler[..., 0]), np.abs(result.euler[..., 1]))
    out["max_tilt_deg"] = float(np.degrees(np.max(np.where(valid, tilt, 0.0))))
    if weight is not None:
        out["weight_N"] = float(weight)
    if t_traj_end is not None and t[-1] >= t_traj_end:
        k = int(np.searchsorted(t, t_traj_end))
        out["position_error_at_trajectory_end_m"] = float(np.max(err[k]))
    return out


def formation_metrics(result: SimResult) -> dict:
    """Per-follower formation errors of a formation run (rows: leader, followers).

    The formation error of follower ``i`` is ``|xi_0 + Delta_i - xi_i|`` with the
    leader's *actual* position (offset-corrected); it is what
    :class:`~uavgames.formation.law.FormationLaw` logs as ``pos_ref - pos``.

    Returns
    -------
    dict
        ``rms_formation_error_m``, ``max_formation_error_m``,
        ``final_formation_error_m`` (lists, one per follower),
        ``worst_rms_formation_error_m``, ``worst_final_formation_error_m`` and
        ``leader_rms_tracking_error_m``.
    """
    if result.sample_every != 1:
        r = result.running
        rms, mx, final = np.sqrt(r.sum_sq_err / np.maximum(r.count, 1)), r.max_err, r.last_err
    else:
        err = np.linalg.norm(result.position_error, axis=-1)  # (K, N+1)
        rms, mx, final = _per_agent(err, result.valid)
    return {
        "rms_formation_error_m": rms[1:].tolist(),
        "max_formation_error_m": mx[1:].tolist(),
        "final_formation_error_m": final[1:].tolist(),
        "worst_rms_formation_error_m": float(np.max(rms[1:])),
        "worst_final_formation_error_m": float(np.max(final[1:])),
        "leader_rms_tracking_error_m": float(rms[0]),
    }
