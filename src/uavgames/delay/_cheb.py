"""Chebyshev collocation helpers of :mod:`uavgames.delay.roots` (see its module docstring).

* :func:`cheb` - Chebyshev nodes and the differentiation matrix (Trefethen, ``cheb.m``);
* :func:`clencurt` - Clenshaw-Curtis weights (Trefethen, ``clencurt.m``);
* :func:`phi1`, :func:`dphi1` - ``(1 - e^{-z}) / z`` and its derivative, by series near 0.
"""

from __future__ import annotations

import math

import numpy as np

# =============================================================================
# Chebyshev collocation helpers
# =============================================================================
_SERIES_RADIUS = 0.5
_SERIES_TERMS = 30
# g(z)  = sum_{k>=0} (-z)^k / (k+1)!
_G_COEF = np.array([(-1.0) ** k / math.factorial(k + 1) for k in range(_SERIES_TERMS)])
# g'(z) = sum_{k>=1} (-1)^k k z^(k-1) / (k+1)!
_DG_COEF = np.array([(-1.0) ** k * k / math.factorial(k + 1) for k in range(1, _SERIES_TERMS)])


def cheb(M: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes ``x`` (descending, ``x[0] = 1``, ``x[M] = -1``) and differentiation matrix ``D``, shape (M+1, M+1)."""
    if M < 1:
        raise ValueError("cheb needs M >= 1")
    k = np.arange(M + 1)
    x = np.cos(np.pi * k / M)
    c = np.ones(M + 1)
    c[0] = c[M] = 2.0
    c = c * (-1.0) ** k
    X = np.tile(x, (M + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(M + 1))
    D = D - np.diag(D.sum(axis=1))
    return x, D


def clencurt(M: int) -> np.ndarray:
    """Clenshaw-Curtis weights on the nodes of :func:`cheb` for the interval [-1, 1], shape (M+1,)."""
    if M < 1:
        raise ValueError("clencurt needs M >= 1")
    theta = np.pi * np.arange(M + 1) / M
    w = np.zeros(M + 1)
    ii = np.arange(1, M)
    v = np.ones(M - 1)
    if M % 2 == 0:
        w[0] = w[M] = 1.0 / (M * M - 1)
        for k in range(1, M // 2):
            v = v - 2.0 * np.cos(2 * k * theta[ii]) / (4 * k * k - 1)
        v = v - np.cos(M * theta[ii]) / (M * M - 1)
    else:
        w[0] = w[M] = 1.0 / (M * M)
        for k in range(1, (M - 1) // 2 + 1):
            v = v - 2.0 * np.cos(2 * k * theta[ii]) / (4 * k * k - 1)
    w[ii] = 2.0 * v / M
    return w


def phi1(z: complex) -> complex:
    """``(1 - exp(-z)) / z``, with value 1 at ``z = 0``."""
    z = complex(z)
    if abs(z) < _SERIES_RADIUS:
        return complex(np.polyval(_G_COEF[::-1], z))
    return complex(-np.expm1(-z) / z)


def dphi1(z: complex) -> complex:
    """Derivative of :func:`phi1`: ``(exp(-z) (1 + z) - 1) / z^2``, value -1/2 at ``z = 0``."""
    z = complex(z)
    if abs(z) < _SERIES_RADIUS:
        return complex(np.polyval(_DG_COEF[::-1], z))
    return complex((np.exp(-z) * (1.0 + z) - 1.0) / (z * z))
