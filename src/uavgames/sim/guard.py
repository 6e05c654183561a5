"""What the simulator checks before it computes, and how it is asked to stop.

Problem-size budget
    :func:`check_budget` is called with the number of stored samples K, the batch
    shape and the number of integration steps before anything is allocated.  It
    refuses with :class:`~uavgames.errors.BudgetError` (estimate, budget, fix) a run

    * whose stored arrays (the :class:`~uavgames.sim.result.SimResult` time series,
      :data:`BYTES_PER_AGENT_SAMPLE` bytes per agent and sample) would need more than
      :func:`memory_budget` bytes: :data:`MEMORY_BUDGET_CAP` (4 GiB) or half the
      machine's memory, whichever is smaller;
    * that needs more than :data:`STEP_BUDGET` agent-steps (integration steps x agents;
      5e7: e.g. one agent for 40 s at dt = 0.8 us, or 1000 agents for 100 s at 2 ms).

    Every built-in scenario needs at most 4 x 30 001 agent-steps and a few MB; the
    README's 1000-agent Monte-Carlo example (30 s at 500 Hz) needs 1.5e7 agent-steps
    and 3.6 GiB.  The two numbers are module constants, defined here only.

Stop flag
    :class:`StopFlag` is set (from a signal handler, by :mod:`uavgames.core.runner`)
    and checked by the simulator once per control period: the run then ends with
    ``ExitReason.INTERRUPTED`` at the last completed sample; nothing is raised from
    inside a numpy call.

Streaming
    :data:`FLUSH_SECONDS` and :data:`FLUSH_SAMPLES`: a sink given to the simulator
    receives the stored samples in blocks, at least once per second of wall time and
    at most :data:`FLUSH_SAMPLES` samples at a time.
"""

from __future__ import annotations

import math
import os
from typing import Callable, Protocol, Sequence

from uavgames.errors import BudgetError
from uavgames.models.layout import N_STATE

__all__ = ["MEMORY_BUDGET_CAP", "STEP_BUDGET", "FAST_STEP_BUDGET", "BYTES_PER_AGENT_SAMPLE", "FLUSH_SECONDS",
           "FLUSH_SAMPLES", "memory_budget", "check_budget", "StopFlag", "StopSignal", "SampleSink", "LogFactory"]

#: largest memory for the stored samples of one run [bytes] (the budget is the smaller of this and half the RAM)
MEMORY_BUDGET_CAP = 4 * 2**30
#: largest number of agent-steps (integration steps x agents) of one run
STEP_BUDGET = 50_000_000
#: largest number of agent-steps of one run on the compiled fast path (about 3 minutes on 2 cores)
FAST_STEP_BUDGET = 1_000_000_000
#: float64 values stored per agent and sample: state, pos_ref, vel_ref, force_des, euler_des, thrust,
#: torque, rotor_speed (the SimResult arrays), 8 bytes each
BYTES_PER_AGENT_SAMPLE = 8 * (N_STATE + 3 + 3 + 3 + 3 + 1 + 3 + 4)
#: a streaming sink receives the samples at least this often [s of wall time]
FLUSH_SECONDS = 1.0
#: ... and at most this many samples at a time
FLUSH_SAMPLES = 5000

_GIB = 2**30


def _machine_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # pragma: no cover - platform without sysconf
        return None


def memory_budget() -> int:
    """Budget for the stored samples of one run [bytes]: 4 GiB or half the machine's memory."""
    total = _machine_memory()
    return MEMORY_BUDGET_CAP if total is None else min(MEMORY_BUDGET_CAP, total // 2)


def check_budget(n_samples: int, batch: tuple[int, ...], n_steps: int, control_dt: float, dt: float, *,
                 step_budget: int | None = None, extra_bytes: int = 0) -> None:
    """Refuse a run larger than the budgets (module doc) with :class:`BudgetError`.

    Parameters
    ----------
    n_samples : int
        Stored samples K (control periods + 1).
    batch : tuple of int
        Batch shape of the agents (``(N,)``).
    n_steps : int
        Integration steps of the run (control periods x substeps).
    control_dt, dt : float
        Control period and integration step [s] (for the message).
    step_budget : int, optional
        Agent-step budget of the engine (default :data:`STEP_BUDGET`, the numpy reference's;
        :data:`FAST_STEP_BUDGET` for the compiled fast path).
    extra_bytes : int
        Memory the run needs besides the stored samples (link histories, loss masks) [bytes].
    """
    agents = math.prod(batch)
    need = n_samples * agents * BYTES_PER_AGENT_SAMPLE + 8 * n_samples + int(extra_bytes)
    budget = memory_budget()
    if need > budget:
        raise BudgetError(
            f"the run would need {need / _GIB:.3g} GiB ({n_samples} stored samples x {agents} agent(s) of time "
            f"series{f' and {extra_bytes / _GIB:.3g} GiB of link state' if extra_bytes else ''}), over the memory "
            f"budget of {budget / _GIB:.3g} GiB (4 GiB or half this machine's memory, whichever is smaller); "
            f"store fewer samples (a larger sim.sample_dt, or sim.sample_dt: none for metrics only), use a "
            f"shorter sim.t_final, a larger sim.control_dt (now {control_dt:g} s) or fewer agents")
    agent_steps = n_steps * agents
    limit = STEP_BUDGET if step_budget is None else step_budget
    if agent_steps > limit:
        raise BudgetError(
            f"the run needs {n_steps} integration steps x {agents} agent(s) = {agent_steps:.3g} agent-steps, "
            f"over the step budget of {limit:.3g}; use a larger sim.dt (now {dt:g} s), a shorter "
            f"sim.t_final or fewer agents" + ("" if step_budget is not None else
                                              ", or the compiled fast path (sim.engine: auto or fast)"))


class StopSignal(Protocol):
    """What the simulator asks once per control period."""

    def is_set(self) -> bool: ...

    @property
    def reason(self) -> str: ...


class StopFlag:
    """A stop request: :meth:`set` (safe in a signal handler: it only stores a string), :meth:`is_set`."""

    def __init__(self) -> None:
        self._reason: str | None = None

    def set(self, reason: str = "a stop request") -> None:
        if self._reason is None:
            self._reason = reason

    def is_set(self) -> bool:
        return self._reason is not None

    @property
    def reason(self) -> str:
        return self._reason or ""


class SampleSink(Protocol):
    """Receives a run's stored samples while it proceeds (e.g. :class:`uavgames.io.mcaplog.McapStream`).

    ``start`` is called once, after the checks and before the first step; ``add`` with
    consecutive blocks of samples in time order: an object with the
    :class:`~uavgames.sim.result.SimResult` arrays ``t`` (m,), ``states`` (m, N, 12),
    ``pos_ref``, ``vel_ref``, ``force_des``, ``euler_des``, ``torque`` (m, N, 3),
    ``thrust`` (m, N) and ``rotor_speed`` (m, N, 4), valid only during the call.
    """

    def start(self, n_agents: int, dt: float, control_dt: float) -> None: ...

    def add(self, samples) -> None: ...


#: what a kind's ``run(..., log=...)`` is given: called once with the agents' topic names (None: uav0, uav1, ...),
#: it returns the sink the simulator streams the samples into
LogFactory = Callable[[Sequence[str] | None], SampleSink]
