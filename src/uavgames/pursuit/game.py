"""The bounded-velocity pursuit-evasion game (seed eqs. 3.9-3.19, 3.60).

Kinematics (3.9): ``xi_p' = v_p``, ``xi_e' = v_e``; relative position (3.10)
``delta = xi_p - xi_e``, so ``delta' = v_p - v_e``.  The pursuer minimises and
the evader maximises

    V = int_t^inf  delta' Q delta + U_p(v_p) - U_e(v_e)  dtau            (3.11)

with the non-quadratic input cost (3.13), ``alpha = tanh``:

    U(v) = 2 int_0^v atanh(u / lam)' R du.

Everything here needs *diagonal* weights (see :func:`diagonal_weights`): with a
non-diagonal ``R`` the line integral (3.13) depends on the path (the field
``R atanh(u / lam)`` has a curl), so ``U`` is not a function of ``v``.

Closed forms (derived in docs/seed-notes.md, chapter 3, P1), per axis, with
``x = v / lam`` and ``s = p / (2 r)`` where ``p`` is the gradient component:

    U(v)        = r lam [(1 + x) log(1 + x) + (1 - x) log(1 - x)]
                = 2 r v atanh(x) + r lam log(1 - x^2)
    U(v*(p))    = lam p tanh(s) - 2 r lam log cosh(s)       (3.60, corrected)

All functions are pure and batched over leading axes: ``delta``, ``grad``,
``v`` are ``(..., n)`` arrays; weights are ``(n,)`` vectors or ``(n, n)``
diagonal matrices; ``lam_p``, ``lam_e`` are positive scalars.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import xlogy

from uavgames.core.arrays import readonly
from uavgames.errors import NotFiniteError, NotPositiveDefiniteError, ParameterError, ShapeError

__all__ = [
    "PursuitGame",
    "diagonal_weights",
    "evader_policy",
    "hamiltonian",
    "hji_residual",
    "input_cost",
    "input_cost_at_policy",
    "log_cosh",
    "pursuer_policy",
    "relative_position",
]

#: Below this |x| = |v / lam| the small-argument form of U is used (no cancellation).
_SMALL_X = 0.5


def _finite_array(a: ArrayLike, name: str) -> NDArray:
    arr = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise NotFiniteError(f"{name} contains NaN or infinity; pass finite numbers")
    return arr


def speed_bound(lam: float, name: str) -> float:
    """``lam`` as a positive finite float, or :class:`~uavgames.errors.ParameterError`."""
    if isinstance(lam, bool) or np.ndim(lam) != 0:
        raise ParameterError(f"{name} must be a positive scalar speed bound [m/s], got {lam!r}")
    value = float(lam)
    if not np.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name} must be a positive finite speed bound [m/s], got {value}")
    return value


def diagonal_weights(W: ArrayLike, name: str, n: int | None = None) -> NDArray:
    """The diagonal of a weight as a read-only ``(n,)`` vector.

    Parameters
    ----------
    W : (n,) or (n, n) array_like
        A length-n vector of the diagonal, or an (n, n) matrix that must be diagonal.
    name : str
        Used in error messages (``"Q"``, ``"R_p"``, ``"R_e"``).
    n : int, optional
        Required length (the number of axes).

    Raises
    ------
    ShapeError
        Wrong shape or length.
    ParameterError
        An (n, n) matrix with non-zero off-diagonal entries: (3.13) is then
        path-dependent and the game does not separate by axis.
    NotPositiveDefiniteError
        A diagonal entry <= 0.
    NotFiniteError
        NaN or infinity.
    """
    arr = _finite_array(W, name)
    if arr.ndim == 2:
        if arr.shape[0] != arr.shape[1]:
            raise ShapeError(f"{name} must be (n, n) or (n,), got shape {arr.shape}")
        off = arr - np.diag(np.diag(arr))
        if np.any(off != 0.0):
            raise ParameterError(
                f"{name} must be diagonal: (3.13) is a path-independent cost and the game separates by axis "
                f"only for diagonal weights (largest off-diagonal |entry| {np.max(np.abs(off)):.3g}); "
                f"pass its diagonal")
        arr = np.diag(arr).copy()
    elif arr.ndim != 1:
        raise ShapeError(f"{name} must be (n, n) or (n,), got shape {arr.shape}")
    if arr.size == 0 or (n is not None and arr.size != n):
        raise ShapeError(f"{name} has {arr.size} diagonal entries, expected {n if n is not None else '>= 1'}")
    if np.any(arr <= 0.0):
        raise NotPositiveDefiniteError(f"{name} must be positive definite: diagonal entries {arr.tolist()} "
                                       f"include values <= 0")
    return readonly(arr)


@dataclass(frozen=True, eq=False)
class PursuitGame:
    """Validated parameters of the game (3.9)-(3.19), one entry per axis.

    Build with :meth:`from_weights`; this does not check Theorem 2 (use
    :func:`uavgames.pursuit.value.theorem2_conditions`), so a game without a
    value can still be evaluated (Hamiltonian, policies).

    Attributes
    ----------
    lam_p, lam_e : float
        Per-axis velocity bounds of pursuer and evader (|v_j| <= lam), (3.13).
    q, r_p, r_e : (n,) read-only arrays
        Diagonals of ``Q``, ``R_p``, ``R_e``.
    """

    lam_p: float
    lam_e: float
    q: NDArray
    r_p: NDArray
    r_e: NDArray

    @classmethod
    def from_weights(cls, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike) -> PursuitGame:
        """Validate and build; ``Q``, ``R_p``, ``R_e`` are (n,) or diagonal (n, n)."""
        q = diagonal_weights(Q, "Q")
        return cls(speed_bound(lam_p, "lambda_p"), speed_bound(lam_e, "lambda_e"), q,
                   diagonal_weights(R_p, "R_p", q.size), diagonal_weights(R_e, "R_e", q.size))

    @property
    def n(self) -> int:
        """Number of axes."""
        return int(self.q.size)

    def check_vectors(self, *arrays: NDArray, names: tuple[str, ...]) -> None:
        """Raise :class:`ShapeError` unless every array ends in an axis of length ``n``."""
        for a, name in zip(arrays, names):
            if a.ndim < 1 or a.shape[-1] != self.n:
                raise ShapeError(f"{name} must have shape (..., {self.n}), got {a.shape}")


def _as_game(lam_p, lam_e, Q, R_p, R_e) -> PursuitGame:
    return PursuitGame.from_weights(lam_p, lam_e, Q, R_p, R_e)


def relative_position(xi_p: ArrayLike, xi_e: ArrayLike) -> NDArray:
    """Relative position ``delta = xi_p - xi_e`` (3.10), batched, shape-checked."""
    a = _finite_array(xi_p, "xi_p")
    b = _finite_array(xi_e, "xi_e")
    if a.shape != b.shape or a.ndim < 1:
        raise ShapeError(f"xi_p and xi_e must have the same shape (..., n), got {a.shape} and {b.shape}")
    return a - b


def log_cosh(x: ArrayLike) -> NDArray:
    """``log(cosh(x))`` without overflow and with full relative accuracy at small ``x``.

    ``log1p(2 sinh(x/2)^2)`` (``cosh x - 1 = 2 sinh^2(x/2)`` has no cancellation); for
    ``|x| >= 700`` it is ``|x| - log 2`` to the last bit.
    """
    x = np.abs(np.asarray(x, dtype=float))
    xs = np.minimum(x, 700.0)
    return np.where(x < 700.0, np.log1p(2.0 * np.sinh(0.5 * xs) ** 2), x - np.log(2.0))


def _u_per_axis(x: NDArray) -> NDArray:
    """``(1 + x) log(1 + x) + (1 - x) log(1 - x)`` for |x| <= 1, accurate at small and at |x| -> 1."""
    small = np.abs(x) < _SMALL_X
    xs = np.where(small, x, 0.0)
    xl = np.where(small, 1.0, x)
    small_form = 2.0 * xs * np.arctanh(xs) + np.log1p(-xs * xs)
    large_form = xlogy(1.0 + xl, 1.0 + xl) + xlogy(1.0 - xl, 1.0 - xl)
    return np.where(small, small_form, large_form)


def input_cost(v: ArrayLike, lam: float, R: ArrayLike) -> NDArray:
    """Non-quadratic input cost ``U(v)`` (3.13) with ``alpha = tanh``, in closed form.

    ``U(v) = sum_j r_j lam [(1 + x_j) log(1 + x_j) + (1 - x_j) log(1 - x_j)]``,
    ``x_j = v_j / lam``.  It is even, convex, ``U(0) = 0``, ``dU/dv_j = 2 r_j atanh(x_j)``,
    and finite on the closed box: ``U = 2 r_j lam log 2`` per axis at ``|v_j| = lam``.

    Parameters
    ----------
    v : (..., n) array_like
        Velocities with ``|v_j| <= lam``.
    lam : float
        Velocity bound.
    R : (n,) or diagonal (n, n) array_like
        Input weight.

    Returns
    -------
    (...,) ndarray

    Raises
    ------
    ParameterError
        A component with ``|v_j| > lam`` (outside the domain of ``atanh``).
    """
    lam = speed_bound(lam, "lambda")
    v = _finite_array(v, "v")
    r = diagonal_weights(R, "R")
    if v.ndim < 1 or v.shape[-1] != r.size:
        raise ShapeError(f"v must have shape (..., {r.size}), got {v.shape}")
    x = v / lam
    if np.any(np.abs(x) > 1.0):
        raise ParameterError(f"velocities must satisfy |v_j| <= lambda = {lam} (3.13); largest |v_j| = "
                             f"{np.max(np.abs(v)):.6g}")
    return np.sum(r * lam * _u_per_axis(x), axis=-1)


def input_cost_at_policy(grad: ArrayLike, lam: float, R: ArrayLike) -> NDArray:
    """``U(v*)`` at the tanh policy ``v* = -lam tanh(R^-1 grad / 2)``: the corrected (3.60).

    ``U(v*) = sum_j lam p_j tanh(s_j) - 2 r_j lam log cosh(s_j)``, ``s_j = p_j / (2 r_j)``.
    The seed's (3.60) writes ``tanh(v*)`` and ``log cosh(v*)``: the argument must be
    ``s_j`` (seed-notes P1).  Same sign for pursuer and evader (the policy has the same form).
    """
    lam = speed_bound(lam, "lambda")
    p = _finite_array(grad, "grad")
    r = diagonal_weights(R, "R")
    if p.ndim < 1 or p.shape[-1] != r.size:
        raise ShapeError(f"grad must have shape (..., {r.size}), got {p.shape}")
    s = p / (2.0 * r)
    return np.sum(lam * p * np.tanh(s) - 2.0 * r * lam * log_cosh(s), axis=-1)


def _policy(grad: ArrayLike, lam: float, R: ArrayLike, name: str) -> NDArray:
    lam = speed_bound(lam, f"lambda_{name}")
    p = _finite_array(grad, "grad")
    r = diagonal_weights(R, f"R_{name}")
    if p.ndim < 1 or p.shape[-1] != r.size:
        raise ShapeError(f"grad must have shape (..., {r.size}), got {p.shape}")
    return -lam * np.tanh(p / (2.0 * r))


def pursuer_policy(grad: ArrayLike, lam_p: float, R_p: ArrayLike) -> NDArray:
    """Pursuer's Nash velocity ``v_p* = -lam_p tanh(R_p^-1 grad / 2)`` (3.17).

    Stationarity of (3.14) in ``v_p``: ``2 R_p atanh(v_p / lam_p) + grad = 0``; the Hessian
    ``2 r_j / (lam_p (1 - x_j^2)) > 0``, so this *minimises* H.  With ``grad`` parallel to
    ``delta`` the pursuer moves towards the evader.
    """
    return _policy(grad, lam_p, R_p, "p")


def evader_policy(grad: ArrayLike, lam_e: float, R_e: ArrayLike) -> NDArray:
    """Evader's Nash velocity ``v_e* = -lam_e tanh(R_e^-1 grad / 2)`` (3.18).

    Stationarity of (3.14) in ``v_e``: ``-2 R_e atanh(v_e / lam_e) - grad = 0``; the Hessian
    is negative, so this *maximises* H.  The sign is the pursuer's: both move along
    ``-delta``, the pursuer towards the evader, the evader away from the pursuer.
    """
    return _policy(grad, lam_e, R_e, "e")


def hamiltonian(delta: ArrayLike, grad: ArrayLike, v_p: ArrayLike, v_e: ArrayLike,
                lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike) -> NDArray:
    """Hamiltonian (3.14): ``delta'Q delta + U_p(v_p) - U_e(v_e) + grad'(v_p - v_e)``.

    Parameters
    ----------
    delta, grad, v_p, v_e : (..., n) array_like
        Relative position (3.10), value gradient, velocities (``|v_j| <= lam``).
    lam_p, lam_e, Q, R_p, R_e
        Game parameters, see :class:`PursuitGame`.

    Returns
    -------
    (...,) ndarray
    """
    game = _as_game(lam_p, lam_e, Q, R_p, R_e)
    d, p, vp, ve = (_finite_array(a, nm) for a, nm in ((delta, "delta"), (grad, "grad"), (v_p, "v_p"), (v_e, "v_e")))
    game.check_vectors(d, p, vp, ve, names=("delta", "grad", "v_p", "v_e"))
    running = np.sum(game.q * d * d, axis=-1) + input_cost(vp, game.lam_p, game.r_p) - input_cost(ve, game.lam_e,
                                                                                                    game.r_e)
    return running + np.sum(p * (vp - ve), axis=-1)


def hji_residual(delta: ArrayLike, grad: ArrayLike, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike,
                 R_e: ArrayLike, *, relative: bool = False) -> NDArray:
    """HJI residual (3.19): the Hamiltonian (3.14) at the Nash policies (3.17)-(3.18) of ``grad``.

    Parameters
    ----------
    delta, grad : (..., n) array_like
    lam_p, lam_e, Q, R_p, R_e
        Game parameters.
    relative : bool
        Divide by the size of the terms, ``delta'Q delta + U_p + U_e + |grad'v_p| + |grad'v_e|``
        (1 where all terms vanish), so that 1e-10 means ten correct digits.

    Returns
    -------
    (...,) ndarray
        Zero where ``grad`` is the gradient of the game's value.
    """
    game = _as_game(lam_p, lam_e, Q, R_p, R_e)
    d = _finite_array(delta, "delta")
    p = _finite_array(grad, "grad")
    game.check_vectors(d, p, names=("delta", "grad"))
    vp = pursuer_policy(p, game.lam_p, game.r_p)
    ve = evader_policy(p, game.lam_e, game.r_e)
    terms = (np.sum(game.q * d * d, axis=-1), input_cost(vp, game.lam_p, game.r_p),
             -input_cost(ve, game.lam_e, game.r_e), np.sum(p * vp, axis=-1), -np.sum(p * ve, axis=-1))
    res = sum(terms)
    if not relative:
        return res
    scale = sum(np.abs(t) for t in terms)
    return res / np.where(scale > 0.0, scale, 1.0)
