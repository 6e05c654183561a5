"""Sampling separate from stepping: the reference's decimation of a finished run and a decimating sink.

:func:`decimate` keeps every ``SimConfig.sample_every``-th sample of a :class:`~uavgames.sim.result.SimResult`
that stores every control period (none without ``keep_samples``), with the running metrics computed from all
of them first (:func:`uavgames.sim.metrics.running_from_samples`); :class:`Decimated` hands a sink every
``sample_every``-th sample of the blocks it is given.  The compiled fast path decimates inside its kernel.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from uavgames.sim.metrics import running_from_samples
from uavgames.sim.result import SimResult

if TYPE_CHECKING:
    from uavgames.sim.guard import SampleSink
    from uavgames.sim.quadsim import SimConfig

__all__ = ["SAMPLE_ARRAYS", "decimate", "Decimated"]

#: the time series of a SimResult (one entry per stored sample), in the order a sink's blocks carry them
SAMPLE_ARRAYS = ("t", "states", "pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed")


def decimate(result: SimResult, cfg: SimConfig) -> SimResult:
    """``result`` with only every ``cfg.sample_every``-th sample kept (none without ``keep_samples``) and its
    running metrics computed from all of them; unchanged when every sample is to be kept.  ``result`` stores
    every control period, or is already decimated by ``cfg.sample_every`` (then only dropping is left)."""
    every = cfg.sample_every if cfg.keep_samples else 0
    if every == 1 or (result.sample_every == every):
        return result
    if result.sample_every != 1:  # already decimated: keep its running metrics, drop the samples
        empty = {f: getattr(result, f)[:0] for f in SAMPLE_ARRAYS}
        return dataclasses.replace(result, **empty, sample_every=0)
    running = running_from_samples(result, hover_window=cfg.hover_window, t_mark=cfg.t_mark)
    if float(result.t[-1]) < cfg.n_control * cfg.control_dt - 1e-9:  # ended early: the hover window is the
        running = dataclasses.replace(running, window_thrust=0.0 * running.window_thrust,  # planned run's
                                      window_count=0.0 * running.window_count)  # last seconds, never reached
    keep = slice(0, 0) if every == 0 else slice(0, None, every)
    arrays = {f: getattr(result, f)[keep] for f in SAMPLE_ARRAYS}
    return dataclasses.replace(result, **arrays, sample_every=every, running=running, t_last=float(result.t[-1]))


class Decimated:
    """A sink that receives every ``every``-th sample of the blocks it is given (none for ``every`` 0)."""

    def __init__(self, sink: SampleSink, every: int) -> None:
        self.sink, self.every, self.seen = sink, every, 0

    def start(self, *args) -> None:
        self.sink.start(*args)

    def add(self, samples) -> None:
        m = samples.t.shape[0]
        if self.every:
            first = (-self.seen) % self.every
            if first < m:
                keep = slice(first, None, self.every)
                self.sink.add(type(samples)(*(getattr(samples, f)[keep] for f in samples.__dataclass_fields__)))
        self.seen += m
