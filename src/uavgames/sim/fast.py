"""The compiled fast path: :func:`simulate_fast` (trackers), :func:`simulate_law_fast` (any supported outer
loop) and :func:`simulate_many_fast` (a batch of independent formations in one kernel).

Each takes the inputs of its numpy reference (:func:`uavgames.sim.quadsim.simulate`,
:func:`~uavgames.sim.quadsim.simulate_law`) and returns the same :class:`~uavgames.sim.result.SimResult`, to
about 1e-12 in every array (the tests check it), running :mod:`uavgames.sim.network`'s kernel in chunks of
control steps.  Between chunks the driver does what the reference does once per step: it streams the
finished samples into the ``sink`` (at least once per second of wall time), reports ``progress`` and checks
the ``stop`` flag (the run then ends ``interrupted`` at the last finished step, as the reference does).

Supported: ``integrator="rk4"``, either inner loop (``"pid"``, or ``"ideal"``: Assumption 1 literally); outer
loops: a
:class:`~uavgames.sim.laws.TrackingLaw` on a reference with ``sample(times)`` (an
:class:`~uavgames.sim.laws.OffsetReference`) and the
:class:`~uavgames.formation.law.FormationLaw` (constant, per-link and sinusoid delays; Bernoulli and
Gilbert-Elliott loss; any packet period).  :func:`check_supported` raises
:class:`~uavgames.errors.UnsupportedError` (a ``NotImplementedError``) for anything else.

Failures: when a node fails (its group is one system), the driver redoes the run with the numpy reference
from the start (a copy of the law taken before the run, so the same random draws), whose exit handling
(exit reasons, messages, retired agents) is then the answer; the samples already streamed are not sent twice.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from dataclasses import dataclass

import numba
import numpy as np

from uavgames.errors import UnsupportedError
from uavgames.models.layout import N_STATE
from uavgames.sim.compiled import constants, pid_gains
from uavgames.sim.guard import BYTES_PER_AGENT_SAMPLE, FAST_STEP_BUDGET, FLUSH_SAMPLES, FLUSH_SECONDS, check_budget
from uavgames.sim.laws import OffsetReference, TrackingLaw
from uavgames.sim.network import (FAIL_COMMAND, FAIL_FORCE, FAIL_INFEASIBLE, FAIL_STATE, FOLLOWER, LEADER, MET_COUNT,
                                  MET_LAST, MET_MARK, MET_MAX, MET_SUM_SQ, MET_THRUST, MET_TILT, MET_WINDOW, N_MET,
                                  REFERENCE, max_lookback, net_steps, net_steps_serial)
from uavgames.sim.quadsim import (SimConfig, _bad_state, _Buffers, _check_offsets, _final_exit, _initial_states,
                                  _state_bounds, simulate_law)
from uavgames.sim.sampling import SAMPLE_ARRAYS, decimate
from uavgames.sim.result import ExitReason, RunningMetrics, SimResult

__all__ = ["check_supported", "compile_kernel", "simulate_fast", "simulate_law_fast", "simulate_many_fast",
           "simulate_engine", "ENGINES", "SERIAL_BELOW"]

#: networks with fewer nodes than this run the serial kernel (a parallel region per step costs more there)
SERIAL_BELOW = 64
#: at most this many samples, and this many bytes of them, are held in memory when they only stream out
#: (``SimConfig.keep_samples`` False)
STREAM_ROWS = 1000
STREAM_BYTES = 256 * 2**20
#: wall time of one chunk of steps the driver aims at [s] (progress, streaming and the stop flag between)
CHUNK_SECONDS = 0.25
_ARRAYS = SAMPLE_ARRAYS[1:]  # the time series but t
_TAILS = {"states": (N_STATE,), "pos_ref": (3,), "vel_ref": (3,), "force_des": (3,), "euler_des": (3,),
          "thrust": (), "torque": (3,), "rotor_speed": (4,)}


def check_supported(law, cfg: SimConfig) -> None:
    """Raise :class:`~uavgames.errors.UnsupportedError` for what the fast path does not do."""
    from uavgames.formation.law import FormationLaw

    if cfg.integrator != "rk4":
        raise UnsupportedError(f"the fast path integrates with rk4 only, not {cfg.integrator!r}; "
                               "use sim.engine: reference (uavgames.sim.quadsim)")
    if type(law) is FormationLaw:
        return
    if type(law) is TrackingLaw and hasattr(law.reference, "sample") and not hasattr(law.reference, "start"):
        return
    what = type(law.reference).__name__ if type(law) is TrackingLaw else type(law).__name__
    raise UnsupportedError(f"the fast path runs the tracking law on a reference with sample(times) (an "
                           f"OffsetReference) and the formation law, not {what}; use sim.engine: reference")


@dataclass
class _Net:
    """Flat arrays of M nodes in G groups, as the kernel reads them (see uavgames.sim.network)."""

    kind: np.ndarray
    col: np.ndarray
    off: np.ndarray
    accm: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    group: np.ndarray
    lead_slot: np.ndarray
    rp: np.ndarray
    esrc: np.ndarray
    ew: np.ndarray
    eoff: np.ndarray
    etau: np.ndarray
    eamp: np.ndarray
    ephase: np.ndarray
    period: float
    sinus: bool
    interp: np.ndarray
    delivered: np.ndarray
    deg: np.ndarray
    every: int
    Tp: float
    depth: int
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    yaw: np.ndarray


def _no_links(m: int):
    """Edge arrays of m nodes without links."""
    z = np.zeros(0)
    return dict(rp=np.zeros(m + 1, dtype=np.int64), esrc=np.zeros(0, dtype=np.int64), ew=z, eoff=np.zeros((0, 3)),
                etau=z, eamp=z, ephase=z, period=1.0, sinus=False, interp=np.zeros(0, dtype=np.bool_),
                delivered=np.ones((1, 0), dtype=np.bool_), deg=np.zeros(m), every=1, Tp=1.0, depth=1)


def _held(cfg: SimConfig, agents: int = 1) -> int:
    """Samples a fast-path run of ``agents`` holds in memory at once."""
    if cfg.keep_samples:
        return cfg.n_samples
    return min(cfg.n_samples, STREAM_ROWS, max(1, STREAM_BYTES // (agents * BYTES_PER_AGENT_SAMPLE)))


def _tracking_net(law: TrackingLaw, times: np.ndarray, na: int) -> _Net | None:
    """The trackers of ``law`` as one group; None when the reference's shapes do not fit ``na`` agents."""
    reference = law.reference
    if type(reference) is OffsetReference:
        cols = tuple(np.ascontiguousarray(np.asarray(a, dtype=float))[:, None, :] for a in reference.traj(times))
        yaw = np.full((times.shape[0], 1), float(getattr(reference.traj, "yaw", 0.0)))
        off = np.ascontiguousarray(reference.offsets, dtype=float)
    else:
        *cols, yaw = (np.ascontiguousarray(np.asarray(a, dtype=float)) for a in reference.sample(times))
        off = np.zeros((na, 3))
    pos, vel, acc = cols
    k = times.shape[0]
    if pos.shape != (k, pos.shape[1], 3) or pos.shape[1] not in (1, na) or yaw.shape != (k, pos.shape[1]) \
            or vel.shape != pos.shape or acc.shape != pos.shape or off.shape != (na, 3):
        return None
    col = np.arange(na, dtype=np.int64) if pos.shape[1] > 1 else np.zeros(na, dtype=np.int64)
    gains = law.gains
    return _Net(kind=np.full(na, REFERENCE, dtype=np.int64), col=col, off=off, accm=np.ones(na),
                kp=np.tile(gains.kp, (na, 1)), kd=np.tile(gains.kd, (na, 1)), group=np.zeros(na, dtype=np.int64),
                lead_slot=np.full(1, -1, dtype=np.int64), pos=pos, vel=vel, acc=acc, yaw=yaw, **_no_links(na))


def _formation_net(laws: list, times: np.ndarray, n_steps: int) -> _Net:
    """B formations (law b: nodes of group b, leader first) as one network; draws each law's losses and
    delay phases from its generator exactly as :meth:`FormationLaw.start` does."""
    from uavgames.formation.links import link_delays
    from uavgames.sim.integrate import whole_multiple

    dt = float(times[1] - times[0]) if times.size > 1 else 1.0
    Tps = {float(law.packet_period or dt) for law in laws}
    periods = {float(law.delay.period) for law in laws if law.delay.kind == "sinusoid"}
    if len(Tps) > 1 or len(periods) > 1:
        raise UnsupportedError("formations batched in one kernel need one packet period and one delay period; "
                               f"got {sorted(Tps)} and {sorted(periods)}")
    Tp = Tps.pop()
    every = whole_multiple(Tp, dt, "packet_period", "control_dt") if times.size > 1 else 1
    n_packets = n_steps // max(1, int(round(Tp / dt))) + 2
    parts = {k: [] for k in ("kind", "col", "off", "accm", "kp", "kd", "group", "deg", "esrc", "edst", "ew", "eoff",
                             "etau", "eamp", "ephase", "interp", "delivered")}
    cols, base, lookback = [], 0, 0
    for b, law in enumerate(laws):
        form, edges, nn = law.formation, law.edges, law.formation.n + 1
        delivered = law.loss.sample(n_packets, edges.size, law.rng)  # the order of FormationLaw.start
        delays = link_delays(law.delay, edges.dst, edges.src, law.rng)
        law.delivered = delivered  # as start() leaves it: the run's delivery mask, for its readers
        cols.append(law.leader_traj(times))
        g = law.formation.gains
        parts["kind"].append(np.r_[LEADER, np.full(nn - 1, FOLLOWER)])
        parts["col"].append(np.full(nn, b))
        parts["off"].append(form.node_offsets)
        parts["accm"].append(np.r_[1.0, law.leader_accel_mask])
        parts["kp"].append(np.tile(g.kp, (nn, 1)))
        parts["kd"].append(np.tile(g.kd, (nn, 1)))
        parts["group"].append(np.full(nn, b))
        parts["deg"].append(law.in_degree)
        parts["esrc"].append(base + edges.src)
        parts["edst"].append(base + edges.dst)
        parts["ew"].append(edges.w)
        parts["eoff"].append(form.node_offsets[edges.src])
        parts["etau"].append(np.broadcast_to(delays.tau0, (edges.size,)))
        parts["eamp"].append(np.full(edges.size, delays.amplitude if delays.phase is not None else 0.0))
        parts["ephase"].append(delays.phase if delays.phase is not None else np.zeros(edges.size))
        parts["interp"].append(np.full(edges.size, law.loss.kind == "none"))
        parts["delivered"].append(delivered)
        tau_max = law.delay.max_delay
        lost = int(max_lookback(delivered)) if law.loss.kind != "none" else 0
        lookback = max(lookback, int(np.ceil(tau_max / Tp + 1e-9)) + 1 + lost)
        base += nn
    a = {k: np.ascontiguousarray(np.concatenate(v)) for k, v in parts.items() if k != "delivered"}
    order = np.argsort(a["edst"], kind="stable")  # CSR by receiver; each law's edges are already in dst order
    rp = np.zeros(base + 1, dtype=np.int64)
    np.cumsum(np.bincount(a["edst"], minlength=base), out=rp[1:])
    pos, vel, acc = (np.ascontiguousarray(np.stack([c[j] for c in cols], axis=1), dtype=float) for j in range(3))
    yaw = np.ascontiguousarray(np.stack([np.full(times.size, float(getattr(law.leader_traj, "yaw", 0.0)))
                                         for law in laws], axis=1))
    e = {k: np.ascontiguousarray(a[k][order]) for k in ("esrc", "ew", "eoff", "etau", "eamp", "ephase", "interp")}
    return _Net(kind=a["kind"].astype(np.int64), col=a["col"].astype(np.int64), off=a["off"], accm=a["accm"],
                kp=a["kp"], kd=a["kd"], group=a["group"].astype(np.int64),
                lead_slot=np.arange(len(laws), dtype=np.int64), rp=rp, esrc=e["esrc"].astype(np.int64),
                ew=e["ew"], eoff=e["eoff"], etau=e["etau"], eamp=e["eamp"], ephase=e["ephase"],
                period=periods.pop() if periods else 1.0, sinus=any(law.delay.kind == "sinusoid" for law in laws),
                interp=e["interp"].astype(np.bool_),
                delivered=np.ascontiguousarray(np.concatenate(parts["delivered"], axis=1)[:, order]),
                deg=a["deg"], every=every, Tp=Tp, depth=lookback + 2, pos=pos, vel=vel, acc=acc, yaw=yaw)


class _Run:
    """Outputs and state of one kernel run; :meth:`advance` runs chunks of steps."""

    def __init__(self, net: _Net, params, pid, x0: np.ndarray, cfg: SimConfig) -> None:
        n, m = cfg.n_control, x0.shape[0]
        self.net, self.cfg, self.n = net, cfg, n
        link_bytes = net.depth * m * 6 * 8 + net.delivered.nbytes + m * (N_MET + 6 + N_STATE) * 8
        check_budget(_held(cfg, m), (m,), n * cfg.substeps, cfg.control_dt, cfg.dt, step_budget=FAST_STEP_BUDGET,
                     extra_bytes=link_bytes)
        self.every = cfg.sample_every
        self.keep = cfg.keep_samples
        self.cap = _held(cfg, m)  # rows held in memory
        self.row0 = 0  # sample index of buffer row 0 (moves on as a buffer of streamed samples is reused)
        self.out = {name: np.empty((self.cap, m) + _TAILS[name]) for name in _ARRAYS}
        self.mets = np.zeros((m, N_MET))
        times = np.arange(n + 1) * cfg.control_dt
        self.k_window = int(np.argmax(times >= times[-1] - cfg.hover_window))  # first step of the hover window
        self.k_mark = int(np.searchsorted(times, cfg.t_mark)) if cfg.t_mark is not None and times[-1] >= cfg.t_mark \
            else -1
        self.x = np.array(x0, dtype=float)
        self.mem = np.zeros((m, 6))
        self.hist = np.zeros((net.depth, m, 6))
        self.hist[0] = self.x[:, :6]  # packet 0: the initial states
        n_groups = int(net.group.max()) + 1
        self.lead_state = np.zeros((2, max(1, net.lead_slot.size), 6))
        for g, slot in enumerate(net.lead_slot):
            if slot >= 0:
                leaders = np.flatnonzero((net.group == g) & (net.kind == LEADER))
                self.lead_state[0, slot] = self.x[leaders[0], :6]
        self.gfail = np.zeros(n_groups, dtype=np.int64)
        self.gpend = np.zeros(n_groups, dtype=np.int64)
        self.fail_step = np.full(m, -1, dtype=np.int64)
        self.fail_code = np.zeros(m, dtype=np.int64)
        self.kernel = net_steps_serial if m < SERIAL_BELOW or numba.get_num_threads() == 1 else net_steps
        self.consts = (constants(params), *pid_gains(pid), _state_bounds(cfg))

    def steps(self, k0: int, k1: int) -> None:
        net, cfg, o = self.net, self.cfg, self.out
        c, P, D, Ig, bounds = self.consts
        self.kernel(k0, k1, self.n, self.x, self.mem, net.kind, net.col, net.off, net.accm, net.kp, net.kd,
                    net.group, net.lead_slot, net.rp, net.esrc, net.ew, net.eoff, net.etau, net.eamp, net.ephase,
                    net.period, net.sinus, net.interp, net.delivered, net.deg, self.hist, self.lead_state, net.every,
                    net.Tp, net.pos, net.vel, net.acc, net.yaw, c, P, D, Ig, cfg.inner_loop == "ideal", bounds,
                    float(cfg.control_dt), float(cfg.dt), int(cfg.substeps), self.every, self.row0, self.mets,
                    self.k_window,
                    self.k_mark, self.gfail, self.gpend, self.fail_step, self.fail_code,
                    o["states"], o["pos_ref"], o["vel_ref"], o["force_des"], o["euler_des"], o["thrust"],
                    o["torque"], o["rotor_speed"])

    def advance(self, progress=None, sink=None, stop=None, stop_on_failure: bool = True):
        """Run steps 0..n in chunks; returns ``(k_last, interrupted)``: the last stored sample and whether
        the stop flag ended the run.  Streams finished samples into ``sink`` (``sink.add`` of a view with
        the SimResult arrays as attributes) between chunks."""
        k, chunk, sent, last_flush = 0, 8, 0, time.monotonic()
        while k <= self.n:
            k1 = min(self.n + 1, k + chunk)
            if not self.keep and self.every:  # no more samples than the buffer holds
                k1 = min(k1, (self.row0 + self.cap) * self.every)
            t0 = time.perf_counter()
            self.steps(k, k1)
            took = time.perf_counter() - t0
            chunk = max(1, min(FLUSH_SAMPLES, int(chunk * min(4.0, max(0.25, CHUNK_SECONDS / max(took, 1e-6))))))
            k = k1
            if stop_on_failure and self.gpend.any():
                return k, False
            done = self.stored(k)
            if sink is not None and done > sent and (done - sent >= FLUSH_SAMPLES or k > self.n or not self.keep
                                                     or time.monotonic() - last_flush >= FLUSH_SECONDS):
                sink.add(self.rows(sent, done))
                sent, last_flush = done, time.monotonic()
            if not self.keep:  # the buffer's samples are out (or nobody wanted them): reuse it
                self.row0 = done
            if progress is not None:
                progress(min(1.0, k / max(self.n, 1)))
            if k <= self.n and stop is not None and stop.is_set():
                if sink is not None and done > sent:
                    sink.add(self.rows(sent, done))
                return k - 1, True
        return self.n, False

    def stored(self, k: int) -> int:
        """Stored samples among the control steps before ``k``."""
        return (k + self.every - 1) // self.every if self.every else 0

    def rows(self, r0: int, r1: int, nodes=slice(None)):
        """Stored samples ``r0 <= r < r1`` (of steps ``r * sample_every``), from the buffer."""
        times = np.arange(r0, r1) * (self.every * self.cfg.control_dt)
        b0, b1 = r0 - self.row0, r1 - self.row0
        return _Buffers(times, **{name: self.out[name][b0:b1, nodes] for name in _ARRAYS})

    def running(self, nodes=slice(None)) -> RunningMetrics:
        m = self.mets[nodes]
        mark = m[:, MET_MARK] if self.k_mark >= 0 else np.full(m.shape[0], np.nan)
        return RunningMetrics(sum_sq_err=m[:, MET_SUM_SQ].copy(), max_err=m[:, MET_MAX].copy(),
                              last_err=m[:, MET_LAST].copy(), max_tilt=m[:, MET_TILT].copy(),
                              window_thrust=m[:, MET_THRUST].copy(), window_count=m[:, MET_WINDOW].copy(),
                              err_at_mark=mark.copy(), count=m[:, MET_COUNT].copy(),
                              hover_window=float(self.cfg.hover_window), t_mark=self.cfg.t_mark)


class _Resumed:
    """A sink for the reference's redo of a run whose first ``sent`` samples were already streamed: it drops
    them (and the second ``start``)."""

    def __init__(self, sink, sent: int) -> None:
        self.sink, self.skip = sink, sent

    def start(self, *args) -> None:
        pass

    def add(self, samples) -> None:
        m = samples.t.shape[0]
        if m <= self.skip:
            self.skip -= m
            return
        k0, self.skip = self.skip, 0
        self.sink.add(type(samples)(*(getattr(samples, f)[k0:] for f in samples.__dataclass_fields__)))


class _Counting:
    """Wraps a sink and counts the samples it was given."""

    def __init__(self, sink) -> None:
        self.sink, self.sent = sink, 0

    def add(self, samples) -> None:
        self.sink.add(samples)
        self.sent += samples.t.shape[0]


def _result(run: _Run, k_last: int, nodes, exit_reason: ExitReason, message: str, independent: bool) -> SimResult:
    cfg = run.cfg
    rows = run.rows(0, run.stored(k_last + 1), nodes) if run.keep else run.rows(run.row0, run.row0, nodes)
    na = rows.states.shape[1]
    agent_exit = np.full(na, ExitReason.FINISHED.value, dtype=object)
    agent_t_end = np.full(na, float(run.n * cfg.control_dt))
    exit_reason, message = _final_exit(exit_reason, message, None, independent, agent_exit, agent_t_end,
                                       float(k_last * cfg.control_dt), np.ones(na, dtype=bool))
    running = run.running(nodes)
    if k_last < run.n:  # ended early (interrupted): the planned run's hover window was never reached
        running = dataclasses.replace(running, window_thrust=0.0 * running.window_thrust,
                                      window_count=0.0 * running.window_count)
    return SimResult(**vars(rows), exit_reason=exit_reason, message=message, dt=cfg.dt, control_dt=cfg.control_dt,
                     agent_exit=agent_exit.astype(str), agent_t_end=agent_t_end,
                     sample_every=run.every if run.keep else 0, running=running, t_last=float(k_last * cfg.control_dt))


def _interrupted_message(stop, t: float) -> str:
    return f"interrupted by {stop.reason or 'a stop request'} at t = {t:.4g} s"


def simulate_law_fast(params, pid, law, x0: np.ndarray, config: SimConfig | None = None, progress=None, *,
                      sink=None, stop=None) -> SimResult:
    """Compiled equivalent of :func:`uavgames.sim.quadsim.simulate_law` (module doc for what is supported)."""
    cfg = config or SimConfig()
    check_supported(law, cfg)
    x0 = _initial_states(x0)
    n, na = cfg.n_control, x0.shape[0]
    check_budget(_held(cfg, na), (na,), n * cfg.substeps, cfg.control_dt, cfg.dt, step_budget=FAST_STEP_BUDGET)
    times = np.arange(n + 1) * cfg.control_dt
    spare = copy.deepcopy(law)  # the reference's redo draws the same losses and phases
    if type(law) is TrackingLaw:
        _check_offsets(law.reference, x0, "the reference")
        net = _tracking_net(law, times, na)
        if net is None:  # the reference names the shape error
            return simulate_law(params, pid, spare, x0, cfg, progress, sink=sink, stop=stop)
    else:
        if x0.shape[0] != law.formation.n + 1:
            return simulate_law(params, pid, spare, x0, cfg, progress, sink=sink, stop=stop)  # names the error
        net = _formation_net([law], times, n)
    if sink is not None:
        sink.start(na, cfg.dt, cfg.control_dt)
    counted = _Counting(sink) if sink is not None else None
    run = _Run(net, params, pid, x0, cfg)
    k_last, interrupted = run.advance(progress, counted, stop)
    if run.gpend.any() and cfg.stop_on == "any" and type(law) is not TrackingLaw:
        # a failed formation: ended the reference's way, its samples (at sample_dt) streamed from where they stopped
        res = _replay_failed(params, pid, spare, x0, dataclasses.replace(cfg, keep_samples=True))
        if sink is not None:
            _Resumed(sink, counted.sent).add(_Buffers(*(getattr(res, f) for f in _Buffers.__dataclass_fields__)))
        if progress is not None:
            progress(1.0)
        return res if cfg.keep_samples else decimate(res, cfg)
    if run.gpend.any():  # a node failed: the reference's exit handling decides the result
        done = [0.0]

        def monotone(f):  # the progress bar does not go back while the reference catches up
            done[0] = max(done[0], f)
            progress(done[0])

        return simulate_law(params, pid, spare, x0, cfg, monotone if progress is not None else None,
                            sink=_Resumed(sink, counted.sent) if sink is not None else None, stop=stop)
    if interrupted:
        return _result(run, k_last, slice(None), ExitReason.INTERRUPTED,
                       _interrupted_message(stop, k_last * cfg.control_dt), cfg.stop_on == "all")
    return _result(run, k_last, slice(None), ExitReason.FINISHED, f"reached t_final = {cfg.t_final} s",
                   cfg.stop_on == "all")


def simulate_fast(params, gains, pid, reference, x0: np.ndarray, config: SimConfig | None = None, progress=None, *,
                  sink=None, stop=None) -> SimResult:
    """Compiled equivalent of :func:`uavgames.sim.quadsim.simulate` (trackers on ``reference``)."""
    cfg = config or SimConfig()
    law = TrackingLaw(reference, gains, params)
    check_supported(law, cfg)
    x0 = _initial_states(x0)
    _check_offsets(reference, x0, "the reference")
    return simulate_law_fast(params, pid, law, x0, cfg, progress, sink=sink, stop=stop)


def simulate_many_fast(params, pid, laws: list, x0s: list, config: SimConfig) -> list[SimResult]:
    """Independent formations (one :class:`FormationLaw` and (N_b + 1, 12) initial state each) in one kernel;
    a formation that fails is redone by the numpy reference.  Returns one SimResult per formation, each equal
    to ``simulate_law(params, pid, law, x0, config)``."""
    cfg = config
    for law in laws:
        check_supported(law, cfg)
    x0s = [_initial_states(x) for x in x0s]
    n = cfg.n_control
    sizes = [x.shape[0] for x in x0s]
    check_budget(_held(cfg, sum(sizes)), (sum(sizes),), n * cfg.substeps, cfg.control_dt, cfg.dt,
                 step_budget=FAST_STEP_BUDGET)
    spares = [copy.deepcopy(law) for law in laws]
    for law, x in zip(laws, x0s):
        if x.shape[0] != law.formation.n + 1:
            raise UnsupportedError(f"formation of {law.formation.n} followers needs {law.formation.n + 1} initial "
                                   f"states (leader first); got {x.shape[0]}")
    times = np.arange(n + 1) * cfg.control_dt
    run = _Run(_formation_net(laws, times, n), params, pid, np.concatenate(x0s), cfg)
    run.advance(stop_on_failure=False)
    out, base = [], 0
    for b, m in enumerate(sizes):
        if run.gpend[b]:
            out.append(_replay_failed(params, pid, spares[b], x0s[b], cfg))
        else:
            out.append(_result(run, n, slice(base, base + m), ExitReason.FINISHED,
                               f"reached t_final = {cfg.t_final} s", cfg.stop_on == "all"))
        base += m
    return out


ENGINES = ("auto", "fast", "reference")


def simulate_engine(engine: str, params, pid, law, x0: np.ndarray, config: SimConfig | None = None, progress=None,
                    *, sink=None, stop=None) -> SimResult:
    """:func:`simulate_law_fast` or the numpy :func:`~uavgames.sim.quadsim.simulate_law`, by ``engine``:
    ``"fast"`` (unsupported: :class:`UnsupportedError`), ``"reference"``, or ``"auto"`` (fast where
    :func:`check_supported` passes, else the reference)."""
    cfg = config or SimConfig()
    if engine not in ENGINES:
        raise UnsupportedError(f"engine must be one of {', '.join(ENGINES)}; got {engine!r}")
    if type(law) is TrackingLaw:
        _check_offsets(law.reference, _initial_states(x0), "the reference")
    if engine != "reference":
        try:
            check_supported(law, cfg)
        except UnsupportedError:
            if engine == "fast":
                raise
        else:
            return simulate_law_fast(params, pid, law, x0, cfg, progress, sink=sink, stop=stop)
    return simulate_law(params, pid, law, x0, cfg, progress, sink=sink, stop=stop)


def _replay_failed(params, pid, law, x0: np.ndarray, cfg: SimConfig) -> SimResult:
    """A formation (stop_on ``"any"``) that failed in a batch, run again alone on the kernel with every sample
    stored, its exit decided the way :func:`~uavgames.sim.quadsim.simulate_law` decides it (the first failing
    step, the checks in the reference's order, the same messages and stored samples), then decimated as the
    reference decimates.  A failure at step 0 (the reference raises) or ``stop_on="all"`` is left to the
    reference itself."""
    full = dataclasses.replace(cfg, sample_dt=None, keep_samples=True)
    spare = copy.deepcopy(law)
    times = np.arange(cfg.n_control + 1) * cfg.control_dt
    run = _Run(_formation_net([law], times, cfg.n_control), params, pid, x0, full)
    run.advance()
    code, step = run.fail_code, run.fail_step
    k = int(step[code > 0].min()) if (code > 0).any() else -1
    if k <= 0 or cfg.stop_on != "any":
        return simulate_law(params, pid, spare, x0, cfg)
    na, t = x0.shape[0], times[k]
    agent_exit = np.full(na, ExitReason.FINISHED.value, dtype=object)
    agent_t_end = np.full(na, float(cfg.n_control * cfg.control_dt))
    at = (step == k)

    def bad(c):
        return np.flatnonzero(at & (code == c)).tolist()

    rows = run.rows(0, k + 1)
    if bad(FAIL_FORCE) or bad(FAIL_INFEASIBLE) or bad(FAIL_COMMAND):
        if bad(FAIL_FORCE):
            who, reason = bad(FAIL_FORCE), ExitReason.DIVERGED
            message = (f"desired force of agent(s) {who} is not finite at t = {t:.4g} s (the outer loop overflowed)"
                       "; the run stops at the last finite sample")
        elif bad(FAIL_INFEASIBLE):
            who, reason = bad(FAIL_INFEASIBLE), ExitReason.SINGULAR_ATTITUDE
            message = (f"desired force of agent(s) {who} has f_zd <= 0 at t = {t:.4g} s (no attitude realises it, "
                       "seed 2.10-2.12); the run stops at the last feasible sample")
        else:
            who, reason = bad(FAIL_COMMAND), ExitReason.DIVERGED
            message = (f"commands of agent(s) {who} are not finite at t = {t:.4g} s (the inversion or inner loop "
                       "overflowed); the run stops at the last finite sample")
        agent_exit[who] = reason.value
        k_last = k - 1
        arrays = {f: getattr(rows, f)[:k] for f in rows.__dataclass_fields__}
    else:  # states out of bounds after step k: the offending state is the last sample, commands held
        who = bad(FAIL_STATE)
        x_raw = run.x.copy()
        reason, why = _bad_state(x_raw, cfg)
        t_next = (k + 1) * cfg.control_dt
        message = f"{why} at t = {t_next:.4g} s"
        last = np.where(np.all(np.isfinite(x_raw), axis=-1, keepdims=True), x_raw, rows.states[k])
        arrays = {f: np.concatenate([getattr(rows, f), getattr(rows, f)[k:k + 1]]) for f in rows.__dataclass_fields__}
        arrays["states"][k + 1] = last
        arrays["t"][k + 1] = t_next
        agent_exit[who] = reason.value
        agent_t_end[who] = t_next
        k_last = k + 1
    exit_reason, message = _final_exit(reason, message, None, False, agent_exit, agent_t_end,
                                       float(times[k_last]), np.ones(na, dtype=bool))
    res = SimResult(**arrays, exit_reason=exit_reason, message=message, dt=cfg.dt, control_dt=cfg.control_dt,
                    agent_exit=agent_exit.astype(str), agent_t_end=agent_t_end)
    return decimate(res, cfg)


def compile_kernel() -> float:
    """Compile (or load from the cache) both kernels with a one-step run; returns the seconds it took."""
    from uavgames.control.attitude import AttitudePID
    from uavgames.control.backstepping import BacksteppingGains
    from uavgames.control.trajectory import Hover
    from uavgames.models.quadrotor import QuadrotorParams

    t0 = time.perf_counter()
    x0 = np.zeros((SERIAL_BELOW, N_STATE))
    x0[:, 2] = 1.0
    for m in (1, SERIAL_BELOW):
        simulate_fast(QuadrotorParams(), BacksteppingGains(), AttitudePID(), OffsetReference(Hover(), np.zeros((m, 3))),
                      x0[:m], SimConfig(t_final=0.002))
    return time.perf_counter() - t0
