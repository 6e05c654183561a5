r"""Policy iteration: the one Kleinman-type loop of the package, and the Newton-Kleinman solver.

:func:`policy_iteration` runs, from the gains ``g_start = gains0``, for
``k = start, start + 1, ...``:

1. policy evaluation: ``P_k, info_k = evaluate(k, g_k)`` (a Lyapunov equation, or a
   least-squares problem on measured data);
2. policy improvement: ``g_{k+1} = improve(k, P_k, info_k, g_k)``;
3. stop when ``||P_k - P_{k-1}||_F <= tol max(1, ||P_k||_F)`` -- and, with
   ``gain_of``, also ``||gain_of(g_{k+1}) - gain_of(g_k)||_F <= tol max(1, ||gain_of(g_{k+1})||_F)``
   -- or when ``accept(P_k)``; the first iterate has no ``P`` step, so only
   ``accept`` can stop it;
4. with ``closed_loop``, require ``closed_loop(g_{k+1})`` Hurwitz before it is
   evaluated (``closed_loop(gains0)`` is checked before the loop).

Its users:

* :func:`kleinman` (below): Lyapunov evaluation, ``K = R^-1 B'P``, ``L = gamma^-2 D'P``,
  stop on the ``P`` step or on the GARE residual;
* Algorithms 1-2 (:func:`uavgames.hinf.alg1`, :func:`uavgames.hinf.alg2`): Lyapunov
  evaluation of ``(F_{k-1}, P_{k-1})``, ``F_k = R^-1 B'P_k``, stop when ``F`` and ``P`` settle;
* Algorithms 3-4 (:func:`uavgames.hinf.alg3`, :func:`uavgames.hinf.alg4`): the
  least-squares problem (4.53) gives ``P_k``, ``F_{k+1}`` and ``G_{k+1}`` at once (no model,
  so no closed-loop check), stop when ``F`` and ``P`` settle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import ConvergenceError, LyapunovError, NotStabilizingError, ShapeError
from uavgames.linalg.checks import as_matrix, spectral_abscissa, symmetrize
from uavgames.linalg.lyapunov import solve_lyapunov
from uavgames.linalg.riccati import RiccatiSolution, prepare_problem, problem_residual, verify_solution

__all__ = ["policy_iteration", "PolicyStep", "PolicyIteration", "iteration_budget", "kleinman", "KleinmanResult"]

FloatArray = NDArray[np.float64]
G = TypeVar("G")


@dataclass(frozen=True, eq=False)
class PolicyStep(Generic[G]):
    """One evaluation and improvement of :func:`policy_iteration`.

    Attributes
    ----------
    k : int
        Index of the evaluated iterate (``start``, ``start + 1``, ...).
    P : ndarray
        Value ``P_k`` of the evaluated gains.
    gains :
        The improved gains ``g_{k+1}`` computed from ``P_k``.
    info :
        What ``evaluate`` returned besides ``P_k`` (e.g. least-squares diagnostics).
    P_step : float
        ``||P_k - P_{k-1}||_F``; ``inf`` for the first iterate.
    gain_step : float
        ``||gain_of(g_{k+1}) - gain_of(g_k)||_F``; ``nan`` without ``gain_of``.
    """

    k: int
    P: FloatArray
    gains: Any
    info: Any
    P_step: float
    gain_step: float


@dataclass(frozen=True, eq=False)
class PolicyIteration(Generic[G]):
    """Result of :func:`policy_iteration` (it returns only when converged)."""

    steps: tuple[PolicyStep[G], ...]

    @property
    def P(self) -> FloatArray:
        """The last value ``P_k``."""
        return self.steps[-1].P

    @property
    def gains(self) -> G:
        """The gains improved from the last ``P_k``."""
        return self.steps[-1].gains

    @property
    def iterations(self) -> int:
        """Number of evaluations."""
        return len(self.steps)


def iteration_budget(max_iter: int, who: str) -> int:
    """``int(max_iter)``; raise :class:`ConvergenceError` unless it is at least 1."""
    if int(max_iter) < 1:
        raise ConvergenceError(f"{who}: max_iter must be >= 1, got {max_iter}; pass a positive iteration budget.")
    return int(max_iter)


def _default_unstable(who: str, start: int) -> Callable[[int, float], Exception]:
    def make(k: int, alpha: float) -> Exception:
        if k == start:
            return NotStabilizingError(f"{who}: the initial gains do not stabilize the plant (spectral abscissa of "
                                       f"the closed loop {alpha:.6g} >= 0); pass stabilizing initial gains.")
        return ConvergenceError(f"{who}: iterate {k} lost closed-loop stability (spectral abscissa {alpha:.6g}).")

    return make


def policy_iteration(
    evaluate: Callable[[int, G], tuple[FloatArray, Any]],
    improve: Callable[[int, FloatArray, Any, G], G],
    gains0: G,
    *,
    tol: float,
    max_iter: int,
    who: str,
    start: int = 0,
    gain_of: Callable[[G], NDArray] | None = None,
    accept: Callable[[FloatArray], bool] | None = None,
    closed_loop: Callable[[G], NDArray] | None = None,
    on_unstable: Callable[[int, float], Exception] | None = None,
    check_last: bool = True,
    step_label: str | None = None,
    advice: str | Callable[[], str] = "increase max_iter or start from better initial gains.",
    show_tol: bool = False,
) -> PolicyIteration[G]:
    """Policy iteration (Kleinman-type): evaluate, improve, stop when the value settles.

    The loop is described in the module docstring; the arithmetic of each step
    is the caller's (``evaluate``, ``improve``, ``gain_of``, ``closed_loop``),
    the order of the steps, the stopping rule and the error messages are here.

    Parameters
    ----------
    evaluate : callable ``(k, gains) -> (P, info)``
        Policy evaluation of iterate ``k``; raises the caller's errors (Lyapunov failure, bad data).
    improve : callable ``(k, P, info, gains) -> new gains``
        Policy improvement from the value ``P`` (run after every evaluation).
    gains0 :
        Initial gains (any object the callables understand).
    tol : float
        Relative tolerance of the stopping rule (steps of ``P`` and, with ``gain_of``, of the gain).
    max_iter : int
        Evaluation budget (``>= 1``).
    who : str
        Name used to start every error message.
    start : int, default 0
        Index ``k`` of the first iterate (1 where the seed numbers iterates from 1).
    gain_of : callable ``gains -> ndarray``, optional
        The matrix whose step must settle too (e.g. ``F``); without it only ``P`` must settle.
    accept : callable ``P -> bool``, optional
        A sufficient stopping test checked on every iterate, the first included (e.g. a residual).
    closed_loop : callable ``gains -> ndarray``, optional
        Closed-loop matrix of a set of gains, required Hurwitz before the gains are evaluated.
    on_unstable : callable ``(k, alpha) -> Exception``, optional
        The error raised when the gains of iterate ``k`` (``k == start``: ``gains0``) give a closed loop
        with spectral abscissa ``alpha >= 0``; a ``NotStabilizingError`` for ``gains0`` and a
        ``ConvergenceError`` later by default.
    check_last : bool, default True
        Also check the gains improved at the last iteration of an exhausted budget (their instability is
        then reported instead of the exhausted budget).
    step_label : str, optional
        How the ``not converged`` message names the last step (of the gain with ``gain_of``, else of ``P``).
    advice : str or callable ``() -> str``
        End of the ``not converged`` message (a callable is evaluated only then).
    show_tol : bool, default False
        Whether that message states ``tol``.

    Returns
    -------
    PolicyIteration
        Every :class:`PolicyStep`, the last one converged.

    Raises
    ------
    ConvergenceError
        ``max_iter < 1`` or not converged within ``max_iter`` evaluations (and, by default, loss of
        closed-loop stability).
    NotStabilizingError
        By default, when ``gains0`` does not stabilize ``closed_loop``.
    """
    budget = iteration_budget(max_iter, who)
    unstable = _default_unstable(who, start) if on_unstable is None else on_unstable

    def check(k: int, gains: G) -> None:
        alpha = spectral_abscissa(closed_loop(gains))  # type: ignore[misc]
        if not alpha < 0:
            raise unstable(k, alpha)

    if closed_loop is not None:
        check(start, gains0)
    steps: list[PolicyStep[G]] = []
    gains = gains0
    for i in range(budget):
        k = start + i
        P, info = evaluate(k, gains)
        new = improve(k, P, info, gains)
        P_step = float(np.linalg.norm(P - steps[-1].P)) if steps else math.inf
        settled = True
        gain_step = math.nan
        if gain_of is not None:
            g_new = gain_of(new)
            gain_step = float(np.linalg.norm(g_new - gain_of(gains)))
            settled = gain_step <= tol * max(1.0, float(np.linalg.norm(g_new)))
        steps.append(PolicyStep(k=k, P=P, gains=new, info=info, P_step=P_step, gain_step=gain_step))
        settled = settled and P_step <= tol * max(1.0, float(np.linalg.norm(P)))
        if settled or (accept is not None and accept(P)):
            return PolicyIteration(steps=tuple(steps))
        gains = new
        if closed_loop is not None and (check_last or i + 1 < budget):
            check(k + 1, gains)
    if gain_of is not None:
        last = steps[-1].gain_step
        label = "gain step" if step_label is None else step_label
    else:
        last = steps[-1].P_step if len(steps) > 1 else math.nan
        label = "step ||P_k - P_(k-1)||_F" if step_label is None else step_label
    tol_text = f", tol = {tol:.3g}" if show_tol else ""
    raise ConvergenceError(
        f"{who}: not converged after {len(steps)} iterations (last {label} = {last:.3g}{tol_text}); "
        + (advice() if callable(advice) else advice)
    )


# --------------------------------------------------------------------------- Newton-Kleinman


@dataclass(frozen=True, eq=False)
class KleinmanResult:
    """Result of :func:`kleinman`.

    Attributes
    ----------
    P, K, L :
        Final iterate (verified like a :class:`~uavgames.linalg.RiccatiSolution`).
    solution : RiccatiSolution
        The verified final solution (``method == "kleinman"``).
    history : tuple of float
        ``history[k-1] = ||P_k - P_{k-1}||_F`` for ``k = 1..iterations-1``
        (``P_0`` is the cost of the initial gains).
    iterates : tuple of ndarray
        ``P_0, P_1, ...``: the solution of every Lyapunov equation.
    iterations : int
        Number of Lyapunov equations solved (``len(iterates)``).
    """

    P: FloatArray
    K: FloatArray
    L: FloatArray | None
    solution: RiccatiSolution
    history: tuple[float, ...]
    iterates: tuple[FloatArray, ...] = field(repr=False)
    iterations: int


def kleinman(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    K0: ArrayLike,
    D: ArrayLike | None = None,
    gamma: float | None = None,
    tol: float = 1e-12,
    max_iter: int = 100,
    *,
    L0: ArrayLike | None = None,
    rtol: float = 1e-9,
) -> KleinmanResult:
    """Newton-Kleinman iteration for the CARE and the game ARE.

    Exactly what it does: set ``K_0 = K0`` and ``L_0 = L0`` (zeros when
    omitted; only with ``D``), and for ``k = 0, 1, ...``

    1. ``A_k = A - B K_k + D L_k`` (``A - B K_k`` for the CARE); require it Hurwitz;
    2. solve the Lyapunov equation (policy evaluation)
       ``A_k' P_k + P_k A_k + Q + K_k' R K_k - gamma^2 L_k' L_k = 0``
       with :func:`~uavgames.linalg.solve_lyapunov`;
    3. update both players simultaneously (policy improvement)
       ``K_{k+1} = R^-1 B' P_k``, ``L_{k+1} = gamma^-2 D' P_k``;
    4. stop when ``||P_k - P_{k-1}||_F <= tol * max(1, ||P_k||_F)`` or the
       relative GARE residual of ``P_k`` is ``<= tol``.

    This is :func:`policy_iteration` with a Lyapunov evaluation.  Steps 1-3
    are Newton's method on the Riccati operator
    ``Ric(P) = A'P + PA - P S P + Q`` (``S = BR^-1B' - gamma^-2 DD'``):
    ``P_k`` solves ``(A - S P_{k-1})' P + P (A - S P_{k-1}) + P_{k-1} S P_{k-1} + Q = 0``.
    For the CARE (``D is None``) this is Kleinman (1968): from any
    stabilizing ``K0`` every ``A_k`` is Hurwitz, ``P_0 >= P_1 >= ... >= P``
    and convergence is quadratic.  With a disturbance player (the
    simultaneous update used in Lanzon et al. 2008's setting / zero-sum game
    policy iteration) only local quadratic convergence holds; each ``A_k`` is
    therefore checked and loss of stability raises ``ConvergenceError``.  A
    good start is ``K0`` = the CARE gain and ``L0 = 0``.

    Parameters
    ----------
    A, B, Q, R, D, gamma :
        As for :func:`~uavgames.linalg.solve_gare`.
    K0 : array_like, shape (m, n)
        Initial control gain; ``A - B K0 + D L0`` must be Hurwitz.
    tol : float, default 1e-12
        Relative step (or residual) tolerance of the stopping rule.
    max_iter : int, default 100
        Maximum number of Lyapunov solves.
    L0 : array_like, shape (q, n), optional
        Initial disturbance gain (game only); zeros by default.
    rtol : float, default 1e-9
        Residual bound of the final verification (as in :func:`~uavgames.linalg.solve_gare`).

    Returns
    -------
    KleinmanResult
        Final ``P``, ``K``, ``L``, the verified ``solution``, the step norms
        ``history`` and the ``iterates``.

    Raises
    ------
    NotStabilizingError
        ``A - B K0 (+ D L0)`` is not Hurwitz.
    ConvergenceError
        Not converged within ``max_iter`` solves, or an iterate lost stability.
    RiccatiError
        The converged ``P`` fails the final checks (e.g. not PSD because
        ``gamma < gamma*``).
    ShapeError, NotFiniteError, NotPositiveDefiniteError, NotStabilizableError
        Invalid inputs, as for :func:`~uavgames.linalg.solve_gare`.
    """
    prob = prepare_problem(A, B, Q, R, D, gamma)
    n = prob.A.shape[0]
    m = prob.B.shape[1]
    iteration_budget(max_iter, "kleinman")
    K = as_matrix("K0", K0, (m, n))
    if prob.D is None:
        if L0 is not None:
            raise ShapeError("L0 was given without D; pass D and gamma for the game, or drop L0.")
        L = None
    else:
        q = prob.D.shape[1]
        L = np.zeros((q, n)) if L0 is None else as_matrix("L0", L0, (q, n))

    def closed(gains: tuple[FloatArray, FloatArray | None]) -> FloatArray:
        Kk, Lk = gains
        Ak = prob.A - prob.B @ Kk
        if Lk is not None:
            Ak = Ak + prob.D @ Lk  # type: ignore[operator]
        return Ak

    def evaluate(k: int, gains: tuple[FloatArray, FloatArray | None]) -> tuple[FloatArray, None]:
        Kk, Lk = gains
        Qk = prob.Q + Kk.T @ prob.R @ Kk
        if Lk is not None:
            Qk = Qk - prob.gamma**2 * (Lk.T @ Lk)  # type: ignore[operator]
        try:
            return solve_lyapunov(closed(gains), symmetrize(Qk)), None
        except LyapunovError as exc:
            raise ConvergenceError(f"kleinman: the Lyapunov equation of iterate {k} failed: {exc}") from exc

    def unstable(k: int, alpha: float) -> Exception:
        if k == 0:
            cl = "A - B K0 + D L0" if prob.game else "A - B K0"
            return NotStabilizingError(
                f"kleinman: the initial gain does not stabilize the plant: {cl} has an eigenvalue with real "
                f"part {alpha:.6g} >= 0; pass a stabilizing K0 (e.g. from pole placement or from solve_gare "
                "with other weights)."
            )
        hint = (
            f" gamma = {prob.gamma:.6g} may be too close to or below gamma*: increase gamma or start "
            "from a better K0 (e.g. the CARE gain)."
            if prob.game
            else " This should not happen for the CARE; the problem is probably badly scaled."
        )
        return ConvergenceError(f"kleinman: iterate {k} lost closed-loop stability (spectral abscissa {alpha:.6g})."
                                + hint)

    run = policy_iteration(
        evaluate, lambda k, P, info, gains: prob.gains(P), (K, L), tol=tol, max_iter=max_iter, who="kleinman",
        accept=lambda P: problem_residual(prob, P) <= tol, closed_loop=closed, on_unstable=unstable,
        check_last=True, step_label="step ||P_k - P_(k-1)||_F", show_tol=True,
        advice="increase max_iter, loosen tol or start closer to the solution.",
    )
    sol = verify_solution(prob, run.P, "kleinman", rtol)
    return KleinmanResult(
        P=sol.P,
        K=sol.K,
        L=sol.L,
        solution=sol,
        history=tuple(s.P_step for s in run.steps[1:]),
        iterates=tuple(readonly(s.P, dtype=None) for s in run.steps),
        iterations=run.iterations,
    )
