"""The laboratory of Algorithms 3-4: probing noise, simulation of the true plant, sampled data.

:func:`collect_data` is the only code of the model-free path that reads the
plant's ``A``, ``B``, ``C``, ``D``: it simulates the *true* plant (fixed-step
RK4) under a behaviour policy ``u = -F_b x + e_u(t)`` and a probing
disturbance ``d = e_d(t)`` (:class:`ProbingNoise`) and returns a
:class:`StateData` or an :class:`OutputData` object -- sampled signals only,
which is all the learners of :mod:`uavgames.hinf.learning` receive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import NotStabilizingError, ShapeError
from uavgames.linalg import as_matrix, as_positive_scalar

__all__ = ["ProbingNoise", "StateData", "OutputData", "collect_data"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ProbingNoise:
    """Sum-of-sines probing signals ``e_u(t)`` (added to u) and ``e_d(t)`` (the disturbance).

    Each channel ``i`` is ``sum_j a_ij sin(w_ij t + phi_ij)``; arrays have shape
    ``(channels, n_sines)``.  Smooth signals keep the fixed-step integration and
    the learner's quadrature accurate.
    """

    amp_u: FloatArray
    freq_u: FloatArray
    phase_u: FloatArray
    amp_d: FloatArray
    freq_d: FloatArray
    phase_d: FloatArray

    @classmethod
    def multisine(cls, m: int, p: int, rng: np.random.Generator, *, amplitude: float = 1.0,
                  disturbance_amplitude: float = 1.0, n_sines: int = 8, w_min: float = 0.1,
                  w_max: float = 30.0) -> "ProbingNoise":
        """Random multisine with log-uniform frequencies in ``[w_min, w_max]`` rad/s."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (np.random.default_rng(seed)).")
        if n_sines < 1 or not (0 < w_min < w_max):
            raise ShapeError(f"multisine needs n_sines >= 1 and 0 < w_min < w_max (got {n_sines}, {w_min}, {w_max}).")

        def draw(ch: int, amp: float):
            a = amp * rng.uniform(0.5, 1.0, (ch, n_sines)) / np.sqrt(n_sines)
            w = np.exp(rng.uniform(np.log(w_min), np.log(w_max), (ch, n_sines)))
            ph = rng.uniform(0.0, 2 * np.pi, (ch, n_sines))
            return readonly(a), readonly(w), readonly(ph)

        au, wu, pu = draw(m, float(amplitude))
        ad, wd, pd = draw(p, float(disturbance_amplitude))
        return cls(au, wu, pu, ad, wd, pd)

    def __call__(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(e_u, e_d)`` at times ``t`` (shape (N,)): arrays (N, m) and (N, p)."""
        t = np.asarray(t, float)[..., None, None]
        eu = np.sum(self.amp_u * np.sin(self.freq_u * t + self.phase_u), axis=-1)
        ed = np.sum(self.amp_d * np.sin(self.freq_d * t + self.phase_d), axis=-1)
        return eu, ed


class _Groups:
    """Shared views of a sampled data set made of ``n_groups`` intervals of ``steps`` samples."""

    @property
    def T(self) -> float:
        return self.steps * self.dt

    @property
    def n_groups(self) -> int:
        return int(self.starts.size)

    def __post_init__(self) -> None:
        # Algorithms 3-4 integrate each interval by Simpson's rule, which is wrong (silently) for an odd
        # number of samples per interval: a hand-built data set is checked here as collect_data checks its own.
        steps = self.steps
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 2 or steps % 2:
            raise ShapeError(f"steps must be an even integer >= 2 (Simpson's rule over each interval), got "
                             f"{steps!r}; resample the data or pick intervals of an even number of samples")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ShapeError(f"dt must be a positive finite sampling period [s], got {self.dt!r}")


@dataclass(frozen=True, eq=False)
class StateData(_Groups):
    """Sampled state data for Algorithm 3 (no model inside).

    Attributes
    ----------
    dt : float
        Sampling period; ``T = steps * dt`` is the IRL interval.
    steps : int
        Samples per interval (even: Simpson's rule).
    starts : ndarray of int, shape (s1,)
        Sample index of the start of each data group ``[t, t + T]``.
    x, u, d : ndarray
        ``(N, n)``, ``(N, m)``, ``(N, p)`` samples at ``t_i = i dt``.
    """

    dt: float
    steps: int
    starts: NDArray[np.int64]
    x: FloatArray
    u: FloatArray
    d: FloatArray

    @property
    def t(self) -> FloatArray:
        return self.dt * np.arange(self.x.shape[0])


@dataclass(frozen=True, eq=False)
class OutputData(_Groups):
    """Sampled output data for Algorithm 4: ``y``, ``u``, ``d`` only (no state)."""

    dt: float
    steps: int
    starts: NDArray[np.int64]
    y: FloatArray
    u: FloatArray
    d: FloatArray

    @property
    def t(self) -> FloatArray:
        return self.dt * np.arange(self.y.shape[0])


def _rk4_affine(Ac: FloatArray, h: float):
    """Matrices of one classical RK4 step of ``x' = Ac x + g(t)`` (exactly the four-stage formula)."""
    n = Ac.shape[0]
    I = np.eye(n)
    Z = np.zeros((n, n))

    def step(x, g0, gh, g1):  # columns are independent right-hand sides
        k1 = Ac @ x + g0
        k2 = Ac @ (x + 0.5 * h * k1) + gh
        k3 = Ac @ (x + 0.5 * h * k2) + gh
        k4 = Ac @ (x + h * k3) + g1
        return x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)

    return step(I, Z, Z, Z), step(Z, I, Z, Z), step(Z, Z, I, Z), step(Z, Z, Z, I)


def collect_data(
    plant,
    policy: ArrayLike,
    noise: ProbingNoise | None,
    T: float,
    n_groups: int,
    rng: np.random.Generator,
    *,
    steps: int = 100,
    measure: str = "state",
    x0: ArrayLike | None = None,
    guard: int = 8,
) -> StateData | OutputData:
    """Simulate the true plant under ``u = -policy x + e_u(t)``, ``d = e_d(t)`` and sample it.

    Parameters
    ----------
    plant : HinfPlant
        The true plant (only this function reads A, B, C, D).
    policy : array_like, shape (m, n)
        Behaviour gain (the seed uses F0; for output data it should be ``K0 C``).
    noise : ProbingNoise or None
        Probing signals; None draws :meth:`ProbingNoise.multisine` from ``rng``.
    T : float
        Interval of one data group.
    n_groups : int
        Number of data groups ``s1``.
    rng : numpy.random.Generator
        Source of x0 (standard normal) and of the default noise.
    steps : int, default 100
        RK4 steps (= samples) per interval; must be even.
    measure : {"state", "output"}
        Return :class:`StateData` (x, u, d) or :class:`OutputData` (y, u, d).
    x0 : array_like, optional
        Initial state; standard normal from ``rng`` by default.
    guard : int, default 8
        Extra samples before the first and after the last group (room for the
        finite-difference stencils of Algorithm 4).

    Raises
    ------
    NotStabilizingError
        The simulated data diverge (the behaviour policy does not stabilize the plant).
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (np.random.default_rng(seed)).")
    n, m = plant.n, plant.m
    Fb = as_matrix("policy", policy, (m, n))
    T = as_positive_scalar("T", T)
    steps = int(steps)
    if steps < 2 or steps % 2:
        raise ShapeError(f"steps must be an even integer >= 2 (Simpson's rule), got {steps}.")
    if int(n_groups) < 1:
        raise ShapeError(f"n_groups must be >= 1, got {n_groups}.")
    if measure not in ("state", "output"):
        raise ShapeError(f"measure must be 'state' or 'output', got {measure!r}.")
    guard = int(guard)
    if noise is None:
        noise = ProbingNoise.multisine(m, plant.p, rng)
    x = rng.standard_normal(n) if x0 is None else np.array(as_matrix("x0", np.reshape(x0, (-1, 1)), (n, 1))[:, 0])
    dt = T / steps
    N = int(n_groups) * steps + 2 * guard + 1
    th = 0.5 * dt * np.arange(2 * N - 1)  # sample and half-step times
    eu, ed = noise(th)
    g = eu @ plant.B.T + ed @ plant.D.T
    Ac = plant.A - plant.B @ Fb
    # Classical RK4 for x' = Ac x + g(t) is affine: x+ = M x + N0 g(t) + Nh g(t + h/2) + N1 g(t + h).
    M, N0, Nh, N1 = _rk4_affine(Ac, dt)
    W = g[0:-2:2] @ N0.T + g[1:-1:2] @ Nh.T + g[2::2] @ N1.T
    X = np.empty((N, n))
    X[0] = x
    Mt = M.T
    for i in range(N - 1):
        x = x @ Mt + W[i]
        X[i + 1] = x
    big = float(np.max(np.abs(X))) if np.all(np.isfinite(X)) else np.inf
    if not big < 1e8 * max(1.0, float(np.max(np.abs(X[0])))):
        raise NotStabilizingError(
            f"collect_data: the simulated state diverged (max |x| = {big:.3g}); the behaviour policy does not "
            "stabilize the plant. Pass a stabilizing initial gain F0 (the learners need one, seed Algorithms 3-4)."
        )
    U = -X @ Fb.T + eu[::2]
    Dd = ed[::2]
    starts = readonly(guard + steps * np.arange(int(n_groups)), np.int64, copy=False)
    if measure == "state":
        return StateData(dt=dt, steps=steps, starts=starts, x=readonly(X), u=readonly(U), d=readonly(Dd))
    return OutputData(dt=dt, steps=steps, starts=starts, y=readonly(X @ plant.C.T), u=readonly(U), d=readonly(Dd))
