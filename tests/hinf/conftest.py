"""Shared plants for the chapter-4 tests (all random plants are seeded)."""

import numpy as np
import pytest

from uavgames.hinf.designs import nash
from uavgames.hinf.gamma_star import gamma_star_gare
from uavgames.hinf.plant import f16_lateral, make_plant
from uavgames.linalg import solve_gare


@pytest.fixture(scope="session")
def f16():
    return f16_lateral()


@pytest.fixture(scope="session")
def f16_nash(f16):
    return nash(f16)


def random_plant(seed: int, n: int = 4, m: int = 2, p: int = 2, q: int = 2, factor: float = 1.5):
    """Random (possibly unstable) plant, Q = I, R = I, gamma = factor * GARE gamma*, F0 = LQR gain."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, m))
    D = rng.standard_normal((n, p))
    C = rng.standard_normal((q, n))
    Q, R = np.eye(n), np.eye(m)
    _, hi = gamma_star_gare(A, B, Q, R, D, rtol=1e-8)
    F0 = solve_gare(A, B, np.eye(n), R).K
    return make_plant(A, B, C, D, Q, R, factor * hi, F0=F0, name=f"random-{seed}")


def actuator_plant(seed: int, n_p: int = 3, m: int = 2, p: int = 2, a: float = 10.0, k: float = 1.0):
    """Random plant with first-order actuators like the F-16: inputs and disturbances enter
    unmeasured actuator states, C sees the n_p plant states (so C B = C D = 0 and [C; CA] has rank n).
    Q = k C'C, R = I, gamma = 1.5 gamma*, F0 = K0 C with K0 = (LQR gain) C+."""
    rng = np.random.default_rng(seed)
    n = n_p + m
    A = np.zeros((n, n))
    A[:n_p, :n_p] = rng.standard_normal((n_p, n_p)) / np.sqrt(n_p)
    A[:n_p, n_p:] = rng.standard_normal((n_p, m))
    A[n_p:, n_p:] = -a * np.eye(m)
    B = np.zeros((n, m))
    B[n_p:] = a * np.eye(m)
    D = np.zeros((n, p))
    D[n_p:] = rng.standard_normal((m, p))
    C = np.zeros((n_p, n))
    C[:, :n_p] = rng.standard_normal((n_p, n_p))
    R = np.eye(m)
    Q = k * C.T @ C
    _, hi = gamma_star_gare(A, B, Q, R, D, rtol=1e-8)
    K0 = solve_gare(A, B, np.eye(n), R).K @ np.linalg.pinv(C)
    assert np.max(np.linalg.eigvals(A - B @ K0 @ C).real) < 0, "test set-up: K0 must stabilize"
    return make_plant(A, B, C, D, Q, R, 1.5 * hi, F0=K0 @ C, name=f"actuator-{seed}"), K0
