"""``uavgames bench``: speed and memory of the simulation core, measured in one run on this machine.

* ``sim``: agent-steps per second (one agent-step: one 2 ms control period of one quadrotor with the whole
  cascade: backstepping, inversion, attitude PID and mixing, rotor wrench, RK4) of the compiled fast path
  (every sample stored, and metrics only) and of the numpy reference, on the same inputs, with the largest
  difference of their states;
* ``formation_tick``: p50 / p99 wall time of one 500 Hz tick of a 100-agent formation (a random digraph
  with 20 ms link delays and 10 % Bernoulli loss) through the fast path's kernel, call overhead included;
* ``memory``: peak resident memory per agent of fast-path runs in a fresh process, with every sample
  stored, with every sample streamed out but not kept (``sim.keep_samples: false``), and with metrics
  only (``sim.sample_dt: none``);
* ``crazyflow``: world-steps per second of Crazyflow (state control at 500 Hz, one drone per world, CPU),
  when the optional extra ``uavgames[bench]`` is installed, and the ratio to the fast path.

Numbers are printed, never asserted: the machines are shared and noisy, so read the ratios (measured in the
same run), not the absolute values.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

__all__ = ["machine", "sim_rates", "formation_tick", "memory_per_agent", "crazyflow_rates", "run_bench"]

#: simulated seconds of each timed run (the reference runs shorter at large sizes: its rate is flat in time)
T_FAST = 0.4


def machine() -> dict:
    """What the numbers were measured on."""
    try:
        mem = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - platform without sysconf
        mem = None
    return {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
            "numba_threads": numba.get_num_threads(), "numba": numba.__version__, "numpy": np.__version__,
            "memory_bytes": mem}


def _trackers(n: int, seed: int = 0):
    """n agents a few cm off their offset slots on the seed's circle (no agent fails)."""
    from uavgames.control.trajectory import SeedPath
    from uavgames.sim.laws import OffsetReference

    rng = np.random.default_rng(seed)
    off = rng.normal(scale=0.5, size=(n, 3)) * [1, 1, 0.1]
    x0 = np.zeros((n, 12))
    x0[:, :3] = off + rng.normal(scale=0.05, size=(n, 3)) + [0, 0, 1.0]
    return OffsetReference(SeedPath(shape="circle", ramp_start=0.0, track_start=1.0), off), x0


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def sim_rates(agents: list[int], repeat: int = 3, progress=None) -> list[dict]:
    """Fast path (samples stored / metrics only) and numpy reference, same inputs, same process."""
    from uavgames.control.attitude import AttitudePID
    from uavgames.control.backstepping import BacksteppingGains
    from uavgames.models.quadrotor import QuadrotorParams
    from uavgames.sim.fast import compile_kernel, simulate_fast
    from uavgames.sim.quadsim import SimConfig, simulate

    compile_kernel()
    p, g, pid = QuadrotorParams(), BacksteppingGains(), AttitudePID()
    rows = []
    for n in agents:
        ref, x0 = _trackers(n)
        cfg = SimConfig(t_final=T_FAST, stop_on="all")
        t_ref = max(0.02, min(T_FAST, round(2e5 / n * 0.002 / 0.02) * 0.02))  # ~2e5 agent-steps of numpy
        cfg_ref = SimConfig(t_final=t_ref, stop_on="all")
        tf, rf = _best(lambda: simulate_fast(p, g, pid, ref, x0, cfg), repeat)
        tm, _ = _best(lambda: simulate_fast(p, g, pid, ref, x0, SimConfig(t_final=T_FAST, stop_on="all",
                                                                           sample_dt="none")), repeat)
        tr, rr = _best(lambda: simulate(p, g, pid, ref, x0, cfg_ref), 1 if n >= 1000 else repeat)
        k = rr.states.shape[0]
        rows.append({"agents": n, "agent_steps_per_s": n * cfg.n_control / tf,
                     "agent_steps_per_s_metrics_only": n * cfg.n_control / tm,
                     "reference_agent_steps_per_s": n * cfg_ref.n_control / tr,
                     "ratio": (n * cfg.n_control / tf) / (n * cfg_ref.n_control / tr),
                     "max_abs_diff": float(np.max(np.abs(rf.states[:k] - rr.states))),
                     "simulated_s": {"fast": T_FAST, "reference": t_ref}})
        if progress is not None:
            progress(n)
    return rows


def _formation(n_agents: int, seed: int = 0):
    """Leader + (n_agents - 1) followers: a random spanning tree rooted at the leader plus n/3 extra edges."""
    from uavgames.control.backstepping import BacksteppingGains
    from uavgames.control.trajectory import SeedPath
    from uavgames.formation.consensus import Formation
    from uavgames.formation.law import FormationLaw
    from uavgames.formation.links import DelaySpec, LossSpec
    from uavgames.graphs import random_spanning_digraph
    from uavgames.models.quadrotor import QuadrotorParams

    n = n_agents - 1
    rng = np.random.default_rng(seed)
    graph = random_spanning_digraph(n, rng)
    off = np.c_[rng.uniform(-5, 5, (n, 2)), np.zeros(n)]
    form = Formation(graph, off, BacksteppingGains())
    law = FormationLaw(form, SeedPath(shape="circle"), QuadrotorParams(), delay=DelaySpec(tau=0.02),
                       loss=LossSpec(kind="bernoulli", p=0.1), rng=np.random.default_rng(seed))
    x0 = np.zeros((n + 1, 12))
    x0[:, :3] = form.node_offsets + [0, 0, 1.0]
    return law, x0


def formation_tick(agents: int = 100, ticks: int = 2000) -> dict:
    """p50 / p99 of one 500 Hz tick of an ``agents``-node formation (see :func:`_tick`)."""
    return _tick(agents, ticks)


def _tick(agents: int, ticks: int) -> dict:
    """p50 / p99 of one control tick of an ``agents``-node formation through the kernel (one call per tick)."""
    from uavgames.control.attitude import AttitudePID
    from uavgames.models.quadrotor import QuadrotorParams
    from uavgames.sim.fast import _formation_net, _Run
    from uavgames.sim.quadsim import SimConfig

    law, x0 = _formation(agents)
    cfg = SimConfig(t_final=ticks * 0.002, sample_dt="none")
    times = np.arange(cfg.n_control + 1) * cfg.control_dt
    run = _Run(_formation_net([law], times, cfg.n_control), QuadrotorParams(), AttitudePID(), x0, cfg)
    run.steps(0, 1)
    lap = np.empty(ticks - 1)
    for k in range(1, ticks):
        t0 = time.perf_counter()
        run.steps(k, k + 1)
        lap[k - 1] = time.perf_counter() - t0
    if run.gfail.any():
        raise RuntimeError("the benchmark formation failed; its set-up is wrong")
    return {"agents": agents, "p50_ms": float(np.percentile(lap, 50) * 1e3),
            "p99_ms": float(np.percentile(lap, 99) * 1e3), "ticks": ticks - 1}


_MEMORY_CHILD = r"""
import json, sys, time
import numpy as np
from uavgames.bench import _trackers
from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.fast import compile_kernel, simulate_fast
from uavgames.sim.quadsim import SimConfig
def status(key):  # resident memory now (VmRSS) or its peak since the last reset (VmHWM) [bytes]
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
n, seconds, sample = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
compile_kernel()
ref, x0 = _trackers(n)
with open("/proc/self/clear_refs", "w") as f:  # reset the peak (VmHWM) to the present (Linux)
    f.write("5")
base = status("VmRSS")
class Null:  # a sink that drops what it gets (the samples stream out, as into a log)
    def start(self, *a):
        pass
    def add(self, s):
        pass
cfg = SimConfig(t_final=seconds, stop_on="all", sample_dt="none" if sample == "none" else None,
                keep_samples=sample != "stream")
t0 = time.perf_counter()
res = simulate_fast(QuadrotorParams(), BacksteppingGains(), AttitudePID(), ref, x0, cfg,
                    sink=Null() if sample == "stream" else None)
wall = time.perf_counter() - t0
peak = status("VmHWM")
print(json.dumps({"agents": n, "seconds": seconds, "samples": sample, "peak_rss_bytes": peak, "base_rss_bytes": base,
                  "bytes_per_agent": (peak - base) / n, "agent_steps_per_s": n * cfg.n_control / wall,
                  "exit_reason": res.exit_reason.value}))
"""


def memory_per_agent(agents: tuple[int, ...] = (1000, 10000), seconds: float = 2.0,
                     samples: tuple[str, ...] = ("all", "stream", "none")) -> list[dict]:
    """Peak resident memory of a fast-path run in a fresh process (``samples``: every sample stored; every
    sample streamed out and not kept, ``keep_samples=False``; or none):
    the peak (Linux VmHWM, reset after the imports, the kernel load and the set-up) and its excess over the
    resident memory before the run, per agent."""
    out = []
    for n in agents:
        for sample in samples:
            proc = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(n), str(seconds), sample],
                                  capture_output=True, text=True, timeout=1800)
            if proc.returncode != 0:
                out.append({"agents": n, "seconds": seconds, "samples": sample,
                            "error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"})
            else:
                out.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    return out


_CRAZYFLOW_CHILD = r"""
import json, sys, time
import numpy as np
try:
    from crazyflow.control import Control
    from crazyflow.sim import Dynamics, Sim
except ImportError as exc:
    print(json.dumps({"installed": False, "why": str(exc)}))
    sys.exit(0)
steps = int(sys.argv[1])
rows = []
for n in map(int, sys.argv[2:]):
    sim = Sim(n_worlds=n, n_drones=1, dynamics=Dynamics.first_principles, control=Control.state, freq=500,
              state_freq=500, attitude_freq=500, device="cpu")
    sim.reset()
    cmd = np.zeros((n, 1, 16))  # [pos, vel, acc, quaternion xyzw, body rates]: hover at 1 m
    cmd[..., 2], cmd[..., 12] = 1.0, 1.0
    for _ in range(5):  # jit compile and warm up
        sim.state_control(cmd)
        sim.step(1)
    np.asarray(sim.data.states.pos)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.state_control(cmd)
        sim.step(1)
    np.asarray(sim.data.states.pos)  # wait for JAX's asynchronous dispatch
    wall = time.perf_counter() - t0
    sim.close()
    rows.append({"worlds": n, "world_steps_per_s": n * steps / wall, "steps": steps,
                 "version": __import__("crazyflow").__version__ if hasattr(__import__("crazyflow"), "__version__")
                 else "unknown"})
print(json.dumps({"installed": True, "rows": rows}))
"""


def crazyflow_rates(agents: list[int], steps: int = 200) -> list[dict] | None:
    """World-steps per second of Crazyflow (state control, 500 Hz, one drone per world, CPU), in a fresh
    process (JAX wants its own, and ``SCIPY_ARRAY_API=1`` set before scipy loads); None when the optional
    extra ``uavgames[bench]`` is not installed."""
    env = dict(os.environ, SCIPY_ARRAY_API="1")
    with tempfile.TemporaryDirectory() as cwd:  # MuJoCo may write MUJOCO_LOG.TXT into its working folder
        proc = subprocess.run([sys.executable, "-c", _CRAZYFLOW_CHILD, str(steps), *map(str, agents)], env=env,
                              capture_output=True, text=True, timeout=3600, cwd=cwd)
    if proc.returncode != 0:
        raise RuntimeError("Crazyflow is installed but its benchmark failed: "
                           + (proc.stderr.strip().splitlines() or ["no output"])[-1])
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["rows"] if out["installed"] else None


def run_bench(agents: list[int], *, repeat: int = 3, memory: bool = True, memory_seconds: float = 2.0,
              progress=None) -> dict:
    """Every figure of the module doc, as one JSON-ready dict."""
    out: dict = {"machine": machine(), "sim": sim_rates(agents, repeat, progress), "formation_tick": formation_tick()}
    out["memory"] = memory_per_agent(seconds=memory_seconds) if memory else []
    cf = crazyflow_rates(agents)
    if cf is not None:
        for row, ours in zip(cf, out["sim"]):
            row["uavgames_agent_steps_per_s"] = ours["agent_steps_per_s_metrics_only"]
            row["ratio"] = ours["agent_steps_per_s_metrics_only"] / row["world_steps_per_s"]
    out["crazyflow"] = cf if cf is not None else []
    out["crazyflow_installed"] = cf is not None
    return out
