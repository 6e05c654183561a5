"""Independent oracles for the delay-analysis tests (no code shared with uavgames.delay).

* :func:`simulate_retarded` - method of steps for ``x' = A0 x + A1 x(t - tau)``
  with fixed-step RK4 (``h = tau / K``, so the delayed grid points are stored
  states) and cubic Hermite interpolation of the history for the RK4 midpoint
  stage; constant initial history.
* :func:`growth_rate` - slope of ``log max ||x||`` over consecutive windows.
* :func:`newton_multistart` - Newton on a scalar characteristic function from
  a grid of starting points.
* :func:`with_spectrum` - a dense real matrix with a chosen spectrum;
  :func:`factorisation_error` - how far ``det(s I - A0 - c A1)`` is from the
  product of a split's parts (numpy's determinants at given complex points).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def simulate_retarded(A0, A1, tau, x0, t_final, steps_per_delay=60):
    A0 = np.asarray(A0, float)
    A1 = np.asarray(A1, float)
    x0 = np.asarray(x0, float)
    K = int(steps_per_delay)
    h = tau / K
    nsteps = int(round(t_final / h))
    n = x0.size
    X = np.zeros((nsteps + 1, n))
    F = np.zeros((nsteps + 1, n))
    X[0] = x0

    def hist(j):  # state at grid index j (j < 0: constant history x0)
        return x0 if j < 0 else X[j]

    def delayed_mid(j):  # x at t_j + h/2 with j = k - K (cubic Hermite on [t_j, t_j+1])
        if j < 0:
            return x0
        x_a, x_b, f_a, f_b = X[j], X[j + 1], F[j], F[j + 1]
        return 0.5 * (x_a + x_b) + h / 8.0 * (f_a - f_b)

    F[0] = A0 @ X[0] + A1 @ hist(-K)
    for k in range(nsteps):
        xd0 = hist(k - K)
        xd1 = hist(k - K + 1)
        xdm = delayed_mid(k - K)
        x = X[k]
        k1 = A0 @ x + A1 @ xd0
        k2 = A0 @ (x + 0.5 * h * k1) + A1 @ xdm
        k3 = A0 @ (x + 0.5 * h * k2) + A1 @ xdm
        k4 = A0 @ (x + h * k3) + A1 @ xd1
        X[k + 1] = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        F[k + 1] = A0 @ X[k + 1] + A1 @ hist(k + 1 - K)
    t = h * np.arange(nsteps + 1)
    return t, X


def growth_rate(t, X, t_start, window):
    """Least-squares slope of log(max ||x|| per window) for t >= t_start."""
    nrm = np.linalg.norm(X, axis=1)
    edges = np.arange(t_start, t[-1] - window + 1e-12, window)
    tc, lm = [], []
    for a in edges:
        sel = (t >= a) & (t < a + window)
        tc.append(a + 0.5 * window)
        lm.append(np.log(nrm[sel].max()))
    return float(np.polyfit(tc, lm, 1)[0])


def newton_multistart(f, df, starts, tol=1e-13, maxit=60):
    """Distinct roots reached by Newton from each start (rounded to 1e-8)."""
    found = []
    for z in starts:
        z = complex(z)
        for _ in range(maxit):
            d = df(z)
            if d == 0 or not np.isfinite(d):
                break
            step = f(z) / d
            z -= step
            if abs(step) < tol * (1 + abs(z)):
                break
        else:
            continue
        if abs(f(z)) < 1e-9 * (1 + abs(z)) and all(abs(z - w) > 1e-7 * (1 + abs(z)) for w in found):
            found.append(z)
    return np.array(found)


#: Seed graphs (A, g): (2.58) undirected path, (2.59) directed chain, (2.60) two-UAV chain.
SEED_GRAPHS = {
    "2.58": ([[0, 1, 0], [1, 0, 1], [0, 1, 0]], [1, 0, 0]),
    "2.59": ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0]),
    "2.60": ([[0, 0], [1, 0]], [1, 0]),
}


def lambert_roots(a, b, tau, kmax=30):
    """Roots a + W_k(b tau e^{-a tau}) / tau of s = a + b e^{-s tau} (complex a, b allowed), sorted."""
    from scipy.special import lambertw

    z = np.array([a + lambertw(b * tau * np.exp(-a * tau), k) / tau for k in range(-kmax, kmax + 1)])
    return z[np.lexsort((-z.imag, -z.real))]


def jc_eigenvalues(lg_eigs, gains):
    """Eigenvalues of J^c (2.46) as the roots of s^2 + mu kd s + mu kp over mu in eig(L+G) and the axes
    (accurate even when L + G is a Jordan block, where eig(J^c) is only good to eps^(1/3))."""
    out = []
    for mu in lg_eigs:
        for kp, kd in zip(gains.kp, gains.kd):
            out.extend(np.roots([1.0, mu * kd, mu * kp]))
    return np.array(out)


def commuting_margin(eigs, beta=1.0):
    """Delay margin of x' = J x + beta J x(t - tau) from the eigenvalues mu of J (A0, A1 commute,
    so det factors into s - mu - beta mu e^{-s tau}); for beta = 1, |j w - mu| = |mu| gives w = 2 Im mu."""
    assert beta == 1.0
    best = np.inf
    for mu in eigs:
        if mu.imag <= 1e-9:
            continue
        w = 2 * mu.imag
        ang = np.angle((1j * w - mu) / mu)  # = -w tau (mod 2 pi)
        best = min(best, ((-ang) % (2 * np.pi)) / w)
    return best


def assert_same_roots(got, want, rtol):
    """Every root in ``got`` matches a distinct one of ``want`` to ``rtol (1 + |want|)`` (optimal assignment)."""
    from scipy.optimize import linear_sum_assignment

    got = np.asarray(got, complex)
    want = np.asarray(want, complex)
    C = np.abs(got[:, None] - want[None, :]) / (1 + np.abs(want[None, :]))
    r, c = linear_sum_assignment(C)
    assert len(r) == len(got)
    assert C[r, c].max() <= rtol, (got, want[c])


class FakeSweep:
    """A frequency sweep whose eigenvalues mu(w) are given by a function (r of them): hand-made sweeps
    for delay.margin's crossing search."""

    def __init__(self, f, r):
        self.f, self.r = f, r

    def eig(self, w):
        return np.asarray(self.f(float(w)), dtype=complex)

    def eig_many(self, ws):
        return np.array([self.eig(w) for w in ws])


#: the log-spaced frequency grid of those sweeps
WS = np.geomspace(0.01, 100.0, 400)


def with_spectrum(eigs, seed):
    """A dense real matrix V D V^-1 with the given real / complex (one of each conjugate pair) eigenvalues."""
    blocks = [np.array([[e.real, e.imag], [-e.imag, e.real]]) if isinstance(e, complex) else np.array([[e]])
              for e in eigs]
    D = sla.block_diag(*blocks)
    V = np.random.default_rng(seed).standard_normal(D.shape) + 2 * np.eye(D.shape[0])
    return V @ D @ np.linalg.inv(V)


def factorisation_error(A0, A1, parts, points):
    """``(pair, full)``: the largest relative error, over ``points`` ``(s, c)``, of each ``'pair'`` part's
    ``det(s I - T0 - c T1)`` against its closed form ``prod_i (s - lam_i - c mu_i)``, and of the full
    ``det(s I - A0 - c A1)`` against ``prod_parts det(...)^copies``.  The parts must cover ``A0``'s size."""
    n = A0.shape[0]
    assert sum(p.copies * p.A0.shape[0] for p in parts) == n
    pair = full_err = 0.0
    for s, c in points:
        full = np.linalg.det(s * np.eye(n) - A0 - c * A1)
        prod = 1.0 + 0j
        for p in parts:
            k = p.A0.shape[0]
            d = np.linalg.det(s * np.eye(k) - p.A0 - c * p.A1)
            if p.kind == "pair":
                assert p.lam.shape == p.mu.shape == (k,)
                pair = max(pair, abs(d - np.prod(s - p.lam - c * p.mu)) / max(1.0, abs(d)))
            prod *= d ** p.copies
        full_err = max(full_err, abs(full - prod) / max(1.0, abs(full)))
    return pair, full_err
