"""A PettingZoo ``ParallelEnv`` of the kinematic pursuit-evasion game (seed chapter 3, 3.9-3.13).

Needs the optional extra ``uavgames[rl]`` (``pettingzoo``, ``gymnasium``); ``import uavgames.pursuit``
does not load this module, and importing it without the extra raises :class:`MissingExtraError`.

**Agents** ``"pursuer"`` and ``"evader"`` act at once.

**Actions**: a velocity ``v`` in ``Box(-lambda, lambda, (n,), float64)`` of each player (``lambda_p``,
``lambda_e``, per axis as in (3.13)).  An action outside the box is clipped to it; a wrong shape
raises :class:`~uavgames.errors.ShapeError`, NaN or infinity :class:`~uavgames.errors.NotFiniteError`.

**Observations** (the same for both agents, not egocentric): ``Box(-inf, inf, (3 n,), float64)``,
``[delta, xi_p, xi_e]`` with ``delta = xi_p - xi_e`` (3.10) first.  The game and the Nash policies
depend on ``delta`` only; the positions are there for learners that want them.

**Rewards** are zero-sum: over a step ``[t, t + s]`` the pursuer gets ``-C`` and the evader ``+C``,
``C = int_t^{t+s} delta'Q delta + U_p(v_p) - U_e(v_e) dtau``, the running cost of (3.11) integrated
over the step (``s`` is ``dt``, the shortened last step, or the time to capture).  Their sum is
exactly ``0.0``.  Over a Nash play from ``delta0`` to capture the evader's return is
``V(delta0) - V(delta_capture)``.

**Steps** come in two kinds (the info key ``"integrator"`` says which one ran):

* *zero-order hold* (array actions, the RL case): the velocities are constant over the step, so
  the kinematics (3.9) are integrated exactly, ``xi += v s`` (classical RK4, which
  :mod:`uavgames.pursuit.kinematic` uses, is exact for a constant velocity too).  The capture time is
  the first root of ``|delta + (v_p - v_e) tau| = r_p + r_e`` in closed form (a crossing that enters
  and leaves the ball within one step counts), and ``C`` is integrated exactly (a cubic in ``tau``).
* *closed loop* (an action may be a callable policy ``delta (m, n) -> v (m, n)``, e.g. from
  :meth:`uavgames.pursuit.value.ExactValue.policies`; an array action beside it is held constant):
  the step *is* one step of :func:`~uavgames.pursuit.kinematic.simulate_kinematic` (RK4 with the
  policies re-evaluated at the stages, capture located inside the step by its regula falsi), so a
  played policy gives the kinematic simulator's trajectory and capture time to the last bit.  ``C``
  is then Simpson's rule on the RK4 states at the step's start, middle (an RK4 step of half the
  length) and end: ``O(s^5)`` per step, like RK4.  Policy outputs are clipped to the bounds.

Playing the Nash policies as zero-order-hold actions (``v = policy(delta)`` at the step's start) is
a different, first-order scheme: its capture time differs from the closed-loop one by ``O(dt)``.

**Episodes**: capture (``|delta| <= r_p + r_e``) terminates both agents; reaching ``t_final``
without capture truncates both (the last step is shortened to end at ``t_final``, step ``k`` ends at
``k dt``, as in the kinematic simulator).  Then ``agents`` is empty until :meth:`reset`.

**Resets**: ``reset(seed=...)`` seeds a ``numpy.random.Generator``.  Without a fixed start the
positions are drawn independently and uniformly from the cube ``[-w, w]^n`` (``w`` =
``start_half_width``), both redrawn while ``|delta| <= r_p + r_e``.  ``options={"xi_p0": ...,
"xi_e0": ...}`` (both) sets the start for this episode; other option keys are ignored (PettingZoo's
API test passes one).  An env built with ``start=`` or :meth:`from_scenario` starts there.

Construction validates everything (:class:`~uavgames.errors.GameError` when Theorem 2's conditions
fail, e.g. ``lambda_p <= lambda_e``; :class:`~uavgames.errors.ParameterError`,
:class:`~uavgames.errors.NotFiniteError`, :class:`~uavgames.errors.ShapeError` for bad numbers) and
builds the game's exact value (:attr:`PursuitEvasionEnv.exact_value`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.registry import load_scenario
from uavgames.errors import GameError, MissingExtraError, NotFiniteError, ParameterError, ScenarioError, ShapeError
from uavgames.pursuit.game import PursuitGame, input_cost
from uavgames.pursuit.kinematic import GameExit, simulate_kinematic
from uavgames.pursuit.schema import BuiltGame
from uavgames.pursuit.value import ExactValue
from uavgames.sim.integrate import rk4_step


try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as _exc:  # pragma: no cover - exercised in a subprocess by the tests
    raise MissingExtraError(
        f"uavgames.pursuit.env needs the optional extra uavgames[rl] (pettingzoo>=1.24, gymnasium>=0.29): "
        f"pip install 'uavgames[rl]' ({_exc})") from _exc

__all__ = ["AGENTS", "MissingExtraError", "PursuitEvasionEnv"]

#: agent names, pursuer first
AGENTS = ("pursuer", "evader")
_MAX_DRAWS = 1000

Policy = Callable[[NDArray], NDArray]


def _positive(value: Any, name: str) -> float:
    if isinstance(value, bool) or np.ndim(value) != 0:
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise NotFiniteError(f"{name} must be finite, got {v}")
    if v <= 0.0:
        raise ParameterError(f"{name} must be positive, got {v}")
    return v


def _position(x: ArrayLike, n: int, name: str) -> NDArray:
    arr = np.asarray(x, dtype=float)
    if arr.shape != (n,):
        raise ShapeError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NotFiniteError(f"{name} contains NaN or infinity; pass finite positions [m]")
    return arr.copy()


def _first_crossing(d0: NDArray, w: NDArray, radius: float, s_max: float) -> float | None:
    """First ``tau`` in ``[0, s_max]`` with ``|d0 + w tau| = radius`` (``|d0| > radius``), else None."""
    a = float(w @ w)
    b = float(d0 @ w)
    c = float(d0 @ d0) - radius * radius
    disc = b * b - a * c
    if a == 0.0 or b >= 0.0 or disc < 0.0:
        return None
    tau = c / (-b + np.sqrt(disc))  # the smaller root, without cancellation
    return tau if tau <= s_max else None


class PursuitEvasionEnv(ParallelEnv):
    """The pursuit-evasion game (3.9)-(3.13) as a PettingZoo ``ParallelEnv`` (see the module docstring).

    Parameters
    ----------
    lam_p, lam_e : float
        Per-axis velocity bounds of pursuer and evader [m/s] (Theorem 2: ``lam_p > lam_e``).
    Q, R_p, R_e : (n,) or diagonal (n, n) array_like
        Weights of (3.11)-(3.13).
    capture_radius : float
        ``r_p + r_e`` [m].
    dt : float
        Step [s].
    t_final : float
        Time limit [s] (truncation), at least ``dt``.
    start : pair of (n,) array_like, optional
        Fixed start ``(xi_p0, xi_e0)`` of every episode; default: drawn at each reset.
    start_half_width : float
        Half-width ``w`` [m] of the cube the random starts are drawn from (``> capture_radius``).
    render_mode : None or ``"ansi"``
        ``"ansi"``: :meth:`render` returns a one-line text state.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "pursuit_evasion_v0", "render_modes": ["ansi"], "is_parallelizable": True}

    def __init__(self, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike, *,
                 capture_radius: float = 0.25, dt: float = 0.01, t_final: float = 20.0,
                 start: tuple[ArrayLike, ArrayLike] | None = None, start_half_width: float = 5.0,
                 render_mode: str | None = None) -> None:
        self._value = ExactValue.of(lam_p, lam_e, Q, R_p, R_e)
        self._setup(capture_radius, dt, t_final, start, start_half_width, render_mode)

    @classmethod
    def from_game(cls, game: PursuitGame, **kwargs: Any) -> PursuitEvasionEnv:
        """From a validated :class:`~uavgames.pursuit.game.PursuitGame`; ``kwargs`` as the constructor's."""
        return cls(game.lam_p, game.lam_e, game.q, game.r_p, game.r_e, **kwargs)

    @classmethod
    def from_scenario(cls, source: str | Path, overrides: list[str] | None = None, *, random_start: bool = False,
                      start_half_width: float = 5.0, render_mode: str | None = None) -> PursuitEvasionEnv:
        """From a ``kind: pursuit`` scenario file or built-in name (``"pe-5-4"``), with ``--set`` overrides.

        Takes the game, capture radius, ``sim.dt``, ``sim.t_final`` and (unless ``random_start``) the
        players' start positions; the scenario's ``game.evader`` choice is not used (the agents act).
        """
        scn = load_scenario(source, overrides)
        built = scn.to_domain()
        if not isinstance(built, BuiltGame):
            raise ScenarioError(f"scenario {scn.name!r} is of kind {scn.kind!r}; the environment needs kind "
                                f"'pursuit' (e.g. pe-5-4)")
        start = None if random_start else (built.xi_p0, built.xi_e0)
        return cls.from_game(built.game, capture_radius=built.capture_radius, dt=built.dt, t_final=built.t_final,
                             start=start, start_half_width=start_half_width, render_mode=render_mode)

    def _setup(self, capture_radius, dt, t_final, start, start_half_width, render_mode) -> None:
        g = self._value.game
        self.capture_radius = _positive(capture_radius, "capture_radius")
        self.dt = _positive(dt, "dt")
        self.t_final = _positive(t_final, "t_final")
        if self.dt > self.t_final:
            raise ParameterError(f"dt = {self.dt:g} s exceeds t_final = {self.t_final:g} s")
        self.n_steps = max(1, int(np.ceil(self.t_final / self.dt - 1e-9)))  # as simulate_kinematic
        self.start_half_width = _positive(start_half_width, "start_half_width")
        if self.start_half_width <= self.capture_radius:
            raise ParameterError(f"start_half_width = {self.start_half_width:g} m must exceed capture_radius = "
                                 f"{self.capture_radius:g} m, or few random starts lie outside the capture ball")
        self._start = None if start is None else self._checked_start(start)
        if render_mode not in (None, "ansi"):
            raise ParameterError(f"render_mode must be None or 'ansi', got {render_mode!r}")
        self.render_mode = render_mode
        self.possible_agents = list(AGENTS)
        self.agents = []
        self.action_spaces = {a: spaces.Box(-lam, lam, (g.n,), np.float64)
                              for a, lam in zip(AGENTS, (g.lam_p, g.lam_e))}
        obs = spaces.Box(-np.inf, np.inf, (3 * g.n,), np.float64)
        self.observation_spaces = {a: obs for a in AGENTS}
        self.state_space = spaces.Box(-np.inf, np.inf, (2 * g.n,), np.float64)
        self._rng = np.random.default_rng()
        self._xp = np.zeros(g.n)
        self._xe = np.zeros(g.n)
        self._k = 0
        self._t = 0.0

    def _checked_start(self, start: tuple[ArrayLike, ArrayLike]) -> tuple[NDArray, NDArray]:
        if not isinstance(start, (tuple, list)) or len(start) != 2:
            raise ShapeError("start must be a pair (xi_p0, xi_e0) of (n,) positions")
        n = self._value.game.n
        xp, xe = _position(start[0], n, "xi_p0"), _position(start[1], n, "xi_e0")
        d = float(np.linalg.norm(xp - xe))
        if d <= self.capture_radius:
            raise GameError(f"the players start captured: |delta0| = {d:.6g} m <= capture radius r_p + r_e = "
                            f"{self.capture_radius:.6g} m; start them farther apart")
        return xp, xe

    # -- read-only views -----------------------------------------------------------------------
    @property
    def game(self) -> PursuitGame:
        """The validated game parameters."""
        return self._value.game

    @property
    def exact_value(self) -> ExactValue:
        """The game's exact value; :meth:`ExactValue.policies` gives the Nash policies (3.17)-(3.18)."""
        return self._value

    @property
    def t(self) -> float:
        """Time since the reset [s] (the capture time once captured)."""
        return self._t

    @property
    def xi_p(self) -> NDArray:
        """Pursuer position [m] (a copy)."""
        return self._xp.copy()

    @property
    def xi_e(self) -> NDArray:
        """Evader position [m] (a copy)."""
        return self._xe.copy()

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def state(self) -> NDArray:
        """Global state ``[xi_p, xi_e]`` (``state_space``)."""
        return np.concatenate([self._xp, self._xe])

    # -- episode -------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None):
        """Start an episode: ``(observations, infos)``; see the module docstring for the start."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        opts = {} if options is None else options
        given = [k for k in ("xi_p0", "xi_e0") if k in opts]
        if len(given) == 1:
            raise ParameterError(f"options gives {given[0]} only; pass both xi_p0 and xi_e0, or neither")
        if given:
            self._xp, self._xe = self._checked_start((opts["xi_p0"], opts["xi_e0"]))
        elif self._start is not None:
            self._xp, self._xe = self._start[0].copy(), self._start[1].copy()
        else:
            self._xp, self._xe = self._draw_start()
        self._k, self._t = 0, 0.0
        self.agents = list(AGENTS)
        return self._observations(), self._infos("none")

    def _draw_start(self) -> tuple[NDArray, NDArray]:
        w, n = self.start_half_width, self._value.game.n
        for _ in range(_MAX_DRAWS):
            xp, xe = self._rng.uniform(-w, w, size=(2, n))
            if np.linalg.norm(xp - xe) > self.capture_radius:
                return xp, xe
        raise GameError(f"{_MAX_DRAWS} random starts in [-{w:g}, {w:g}]^{n} all lay inside the capture radius "
                        f"{self.capture_radius:g} m; raise start_half_width")  # pragma: no cover

    def _observations(self) -> dict[str, NDArray]:
        obs = np.concatenate([self._xp - self._xe, self._xp, self._xe])
        return {a: obs.copy() for a in AGENTS}

    def _infos(self, integrator: str, capture_time: float | None = None) -> dict[str, dict[str, Any]]:
        info: dict[str, Any] = {"t": self._t, "distance": float(np.linalg.norm(self._xp - self._xe)),
                                "integrator": integrator}
        if capture_time is not None:
            info["capture_time_s"] = capture_time
        return {a: dict(info) for a in AGENTS}

    def step(self, actions: Mapping[str, Any]):
        """Advance one step: ``(observations, rewards, terminations, truncations, infos)``.

        ``actions[agent]``: an (n,) velocity (clipped to the agent's box, held over the step) or a
        callable policy ``delta (m, n) -> v (m, n)`` (closed loop over the step); see the module docstring.
        """
        if not self.agents:
            raise ParameterError("the episode is over (or was never started): call reset() before step()")
        missing = [a for a in AGENTS if a not in actions]
        if missing:
            raise ParameterError(f"actions lacks {', '.join(missing)}: both agents act at every step")
        h = min(self.dt, self.t_final - self._t)  # as simulate_kinematic
        acts = [self._action(actions[a], a) for a in AGENTS]
        if any(callable(a) for a in acts):
            captured_at, cost = self._closed_loop_step(acts, h)
            integrator = "rk4"
        else:
            captured_at, cost = self._hold_step(acts[0], acts[1], h)
            integrator = "exact"
        self._k += 1
        if captured_at is not None:
            self._t = self._t + captured_at  # (k - 1) dt + theta h, as simulate_kinematic
        else:
            self._t = self.t_final if self._k == self.n_steps else self._k * self.dt
        captured = captured_at is not None
        truncated = not captured and self._k >= self.n_steps
        rewards = {"pursuer": -cost, "evader": cost}
        result = (self._observations(), rewards, dict.fromkeys(AGENTS, captured), dict.fromkeys(AGENTS, truncated),
                  self._infos(integrator, self._t if captured else None))
        if captured or truncated:
            self.agents = []
        return result

    def _action(self, action: Any, agent: str) -> NDArray | Policy:
        lam = self._value.game.lam_p if agent == "pursuer" else self._value.game.lam_e
        if callable(action):
            return lambda d, pol=action: np.clip(np.asarray(pol(d), dtype=float), -lam, lam)
        v = np.asarray(action, dtype=float)
        n = self._value.game.n
        if v.shape != (n,):
            raise ShapeError(f"the {agent}'s action must be a velocity of shape ({n},) or a policy, got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise NotFiniteError(f"the {agent}'s action contains NaN or infinity: {v.tolist()}")
        return np.clip(v, -lam, lam)

    def _hold_step(self, vp: NDArray, ve: NDArray, h: float) -> tuple[float | None, float]:
        """Exact step for constant velocities: ``(time to capture or None, integrated running cost)``."""
        g = self._value.game
        d0 = self._xp - self._xe
        w = vp - ve
        tau = _first_crossing(d0, w, self.capture_radius, h)
        s = h if tau is None else tau
        state_cost = float(np.sum(g.q * (d0 * d0 * s + d0 * w * s * s + w * w * s ** 3 / 3.0)))
        input_part = float(input_cost(vp, g.lam_p, g.r_p) - input_cost(ve, g.lam_e, g.r_e)) * s
        self._xp = self._xp + vp * s
        self._xe = self._xe + ve * s
        return tau, state_cost + input_part

    def _closed_loop_step(self, acts: list, h: float) -> tuple[float | None, float]:
        """One step of :func:`simulate_kinematic` (RK4, policies at the stages); cost by Simpson's rule."""
        pol_p, pol_e = (a if callable(a) else (lambda d, v=a: np.broadcast_to(v, np.shape(d)).copy())
                        for a in acts)
        x0 = np.stack([self._xp, self._xe])
        res = simulate_kinematic((self._xp[None], self._xe[None]), pol_p, pol_e, h, h,
                                 capture_radius=self.capture_radius)
        if res.exit_reason[0] is GameExit.DIVERGED:
            raise NotFiniteError(f"a policy returned NaN or infinity (or |delta| left 1e6 m) at t = {self._t:.6g} s")
        captured = res.exit_reason[0] is GameExit.CAPTURED
        s = float(res.t_capture[0]) if captured else h
        self._xp, self._xe = res.xi_p_end[0].copy(), res.xi_e_end[0].copy()
        x1 = np.stack([self._xp, self._xe])

        def rate(x: NDArray) -> NDArray:
            d = (x[0] - x[1])[None]
            return np.stack([pol_p(d)[0], pol_e(d)[0]])

        x_mid = rk4_step(rate, x0, 0.5 * s)
        costs = [self._running_cost(x, pol_p, pol_e) for x in (x0, x_mid, x1)]
        return (s if captured else None), s / 6.0 * (costs[0] + 4.0 * costs[1] + costs[2])

    def _running_cost(self, x: NDArray, pol_p: Policy, pol_e: Policy) -> float:
        g = self._value.game
        d = (x[0] - x[1])[None]
        vp, ve = pol_p(d), pol_e(d)
        return float(np.sum(g.q * d * d) + input_cost(vp, g.lam_p, g.r_p)[0] - input_cost(ve, g.lam_e, g.r_e)[0])

    def render(self) -> str | None:
        """``"ansi"``: a one-line text state; otherwise nothing."""
        if self.render_mode != "ansi":
            return None
        d = self._xp - self._xe
        return (f"t = {self._t:.4f} s  |delta| = {np.linalg.norm(d):.4f} m  xi_p = {np.round(self._xp, 4).tolist()}  "
                f"xi_e = {np.round(self._xe, 4).tolist()}")

    def close(self) -> None:
        """Nothing to release."""
