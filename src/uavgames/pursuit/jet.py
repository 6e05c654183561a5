"""Exact time derivatives of the Nash velocities along the game (chain rule through
:class:`~uavgames.pursuit.value.ExactValue`): what a tracker of ``v*(delta(t))`` needs for its
feed-forward (3.7) and the attitude loop for (3.58)-(3.59).  Near ``delta = 0`` the even
functions ``tanh(x)/x`` and ``log cosh(x)/x^2`` are evaluated by their series."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.pursuit.game import PursuitGame, log_cosh
from uavgames.pursuit.value import ExactValue

__all__ = ["nash_velocity_jet", "nash_velocity_rate", "PURSUER", "EVADER"]

PURSUER, EVADER = 0, 1  #: rows of the player axis of a (G, 2, ...) batch

#: below this |x| the series of tanh(x)/x and log cosh(x)/x^2 are used (truncation and cancellation ~1e-13)
_SERIES_X = 0.05


# -- exact derivatives of the Nash velocities -------------------------------------------------------
def _series(x: NDArray, c: tuple[float, ...]) -> tuple[NDArray, NDArray, NDArray]:
    """``sum_k c_k x^2k`` and its first two derivatives, by Horner in ``z = x^2``."""
    z = x * x
    f = d1 = d2 = np.zeros_like(x)
    for k in range(len(c) - 1, -1, -1):
        f = f * z + c[k]
        if k:
            d1 = d1 * z + 2 * k * c[k]
            d2 = d2 * z + 2 * k * (2 * k - 1) * c[k]
    return f, d1 * x, d2


#: Taylor coefficients (in x^2) of tanh(x)/x and log cosh(x)/x^2
_TANH_C = (1.0, -1.0 / 3, 2.0 / 15, -17.0 / 315, 62.0 / 2835, -1382.0 / 155925)
_LOGCOSH_C = (0.5, -1.0 / 12, 1.0 / 45, -17.0 / 2520, 62.0 / 28350, -1382.0 / 1871100)


def _even_functions(x: NDArray) -> tuple[tuple[NDArray, ...], tuple[NDArray, ...]]:
    """``t = tanh(x)/x`` and ``l = log cosh(x)/x^2`` with two derivatives each: closed forms, and series
    below ``|x| < 0.05`` where the closed forms cancel (both ways ~1e-13 relative)."""
    small = np.abs(x) < _SERIES_X
    xl = np.where(small, 1.0, x)
    th = np.tanh(xl)
    e = np.exp(-2.0 * np.abs(xl))
    sech2 = 4.0 * e / (1.0 + e) ** 2
    x2 = xl * xl
    t = th / xl
    t1 = (sech2 - t) / xl
    t2 = (-2.0 * sech2 * th - 2.0 * t1) / xl
    lv = log_cosh(xl) / x2
    l1 = (th - 2.0 * xl * lv) / x2
    l2 = (sech2 - 2.0 * lv - 4.0 * xl * l1) / x2
    out_t, out_l = [t, t1, t2], [lv, l1, l2]
    if np.any(small):
        xs = np.where(small, x, 0.0)
        for out, c in ((out_t, _TANH_C), (out_l, _LOGCOSH_C)):
            out[:] = [np.where(small, sv, v) for sv, v in zip(_series(xs, c), out)]
    return tuple(out_t), tuple(out_l)


def _p_jet(game: PursuitGame, p: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """``dp/d delta``, ``d2p/d delta2``, ``d3p/d delta3`` at the gradient ``p`` (per axis, ``(..., n)``).

    The value's gradient solves ``G(p) = q delta^2``; write ``G'(p) = p k(p)`` and ``delta = p phi(p)``,
    ``phi = sqrt(h / q)``, ``h = G / p^2``: ``k`` and ``h`` are even, smooth and positive (Theorem 2),
    so ``d delta / dp = k / (2 q phi)`` and its derivatives have no 0/0 at ``delta = 0``.  The derivatives
    of ``p(delta)`` follow by inverting the series of ``delta(p)``.
    """
    ap, ae = 0.5 / game.r_p, 0.5 / game.r_e
    wp, we = game.lam_p * ap, game.lam_e * ae
    (tp, lp), (te, le) = _even_functions(ap * p), _even_functions(ae * p)
    k = [wp * ap ** i * tp[i] - we * ae ** i * te[i] for i in range(3)]
    h = [wp * ap ** i * lp[i] - we * ae ** i * le[i] for i in range(3)]
    q = game.q
    phi = np.sqrt(h[0] / q)
    phi1 = h[1] / (2.0 * q * phi)
    phi2 = (h[2] / (2.0 * q) - phi1 * phi1) / phi
    d1 = k[0] / (2.0 * q * phi)
    num = k[1] * phi - k[0] * phi1
    d2 = num / (2.0 * q * phi * phi)
    d3 = ((k[2] * phi - k[0] * phi2) * phi - 2.0 * phi1 * num) / (2.0 * q * phi ** 3)
    return 1.0 / d1, -d2 / d1 ** 3, (3.0 * d2 * d2 - d1 * d3) / d1 ** 5


def nash_velocity_jet(value: ExactValue, delta: ArrayLike) -> NDArray:
    """Nash velocities and their first three derivatives in ``delta``, per axis.

    Returns
    -------
    (4, ..., 2, n) array
        ``out[k, ..., i, j] = d^k v_i*_j / d delta_j^k`` for player ``i`` (``PURSUER``, ``EVADER``),
        ``v_i* = -lam_i tanh(p / 2 r_i)`` (3.17)-(3.18) at the exact gradient ``p(delta)``.  The
        policy of axis ``j`` depends on ``delta_j`` only (diagonal weights), so these are all the
        derivatives there are.
    """
    game = value.game
    p = value.gradient(delta)
    pd = _p_jet(game, p)
    out = []
    for lam, r in ((game.lam_p, game.r_p), (game.lam_e, game.r_e)):
        a = 0.5 / r
        T = np.tanh(a * p)
        S = 1.0 - T * T
        v = (-lam * T, -lam * a * S, 2.0 * lam * a * a * S * T, 2.0 * lam * a ** 3 * S * (1.0 - 3.0 * T * T))
        out.append((v[0], v[1] * pd[0], v[2] * pd[0] ** 2 + v[1] * pd[1],
                    v[3] * pd[0] ** 3 + 3.0 * v[2] * pd[0] * pd[1] + v[1] * pd[2]))
    return np.stack([np.stack([out[0][k], out[1][k]], axis=-2) for k in range(4)])


def nash_velocity_rate(value: ExactValue, delta: ArrayLike, delta_dot: ArrayLike) -> tuple[NDArray, NDArray]:
    """Exact ``(dv_p*/dt, dv_e*/dt)`` along a motion with ``delta' = delta_dot``: ``(d pi / d delta) delta'``.

    The chain rule through :class:`ExactValue`: per axis ``d v*_j / dt = (dv*/dp)(dp/d delta_j) delta_j'``
    with ``dv*/dp = -(lam / 2 r) sech^2(p / 2 r)`` and ``dp / d delta`` from the HJI root (:func:`nash_velocity_jet`).
    """
    jet = nash_velocity_jet(value, delta)
    dd = np.asarray(delta_dot, dtype=float)
    return jet[1, ..., PURSUER, :] * dd, jet[1, ..., EVADER, :] * dd
