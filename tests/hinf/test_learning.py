"""Model-free Algorithms 3-4: data-only learners, accuracy, and the named errors."""

import dataclasses
import inspect

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uavgames.errors import NotPersistentlyExcitingError, NotStabilizingError, RiccatiError
from uavgames.hinf import learning as L
from uavgames.hinf.learning import (
    OutputData,
    ProbingNoise,
    StateData,
    alg3,
    alg4,
    collect_data,
    fd_weights,
    min_data_groups,
    output_derivatives,
)
from uavgames.linalg import observability_matrix, solve_gare, solve_lyapunov
from uavgames.models import f16_lateral as f16m

from .conftest import actuator_plant, random_plant


@pytest.fixture(scope="module")
def f16_state_data(f16):
    return collect_data(f16, f16.F0, None, 0.1, 2 * min_data_groups(6, 2, 2), np.random.default_rng(0))


@pytest.fixture(scope="module")
def f16_output_data(f16):
    pl4 = f16.with_(Q=f16m.K_ALG4 * f16.C.T @ f16.C)
    return collect_data(pl4, f16.F0, None, 0.1, 90, np.random.default_rng(1), measure="output")


def test_learners_take_data_not_the_model():
    for fn in (alg3, alg4):
        params = set(inspect.signature(fn).parameters)
        assert not params & {"A", "B", "D", "plant"}
    assert {f.name for f in dataclasses.fields(StateData)} == {"dt", "steps", "starts", "x", "u", "d"}
    assert {f.name for f in dataclasses.fields(OutputData)} == {"dt", "steps", "starts", "y", "u", "d"}


def test_alg3_learns_from_data_of_an_independent_simulator(f16, f16_nash):
    """Data from scipy's adaptive DOP853 (not our RK4), wrapped in a bare StateData."""
    rng = np.random.default_rng(5)
    noise = ProbingNoise.multisine(2, 2, rng)
    T, steps, s1, guard = 0.1, 100, 90, 0
    dt = T / steps
    t = dt * np.arange(s1 * steps + 1)
    Ac = f16.A - f16.B @ f16.F0

    def rhs(tt, x):
        eu, ed = noise(np.array([tt]))
        return Ac @ x + f16.B @ eu[0] + f16.D @ ed[0]

    sol = solve_ivp(rhs, (0, t[-1]), rng.standard_normal(6), method="DOP853", t_eval=t, rtol=1e-12, atol=1e-12)
    x = sol.y.T
    eu, ed = noise(t)
    data = StateData(dt=dt, steps=steps, starts=guard + steps * np.arange(s1), x=x, u=-x @ f16.F0.T + eu, d=ed)
    res = alg3(data, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    assert np.max(np.abs(res.K - f16_nash.K)) <= 1e-4
    assert np.linalg.norm(res.F - f16_nash.F) <= 1e-4 * np.linalg.norm(f16_nash.F)


def test_alg3_f16_reaches_the_nash_gain(f16, f16_nash, f16_state_data):
    res = alg3(f16_state_data, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    assert res.converged and res.n_groups == 90 and res.n_unknowns == 45
    assert np.max(np.abs(res.K - f16_nash.K)) <= 1e-4
    assert np.max(np.abs(res.N - f16_nash.N)) <= 1e-4
    assert np.linalg.norm(res.F - f16_nash.F) <= 1e-4 * np.linalg.norm(f16_nash.F)
    assert np.linalg.norm(res.P - f16_nash.P) <= 1e-4 * np.linalg.norm(f16_nash.P)
    # the first iterate is the value of F0 (policy evaluation from data = Lyapunov equation)
    P0 = solve_lyapunov(f16.A - f16.B @ f16.F0, f16.Q + f16.F0.T @ f16.R @ f16.F0)
    assert res.history[0].cost == pytest.approx(np.trace(P0), rel=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_alg3_random_plants_reach_the_nash_gain(seed):
    pl = random_plant(seed)
    ref = solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma)
    data = collect_data(pl, pl.F0, None, 0.1, 2 * min_data_groups(pl.n, pl.m, pl.p), np.random.default_rng(seed))
    res = alg3(data, pl.Q, pl.R, pl.gamma, pl.F0, pl.C)
    assert np.max(np.abs(res.K - ref.K @ pl.Cplus)) <= 1e-4
    assert np.linalg.norm(res.F - ref.K) <= 1e-4 * np.linalg.norm(ref.K)


def test_alg4_f16_reaches_the_state_feedback_gain(f16, f16_output_data):
    k = f16m.K_ALG4
    Kstar = solve_gare(f16.A, f16.B, k * f16.C.T @ f16.C, f16.R, f16.D, f16.gamma).K
    res = alg4(f16_output_data, f16.R, f16.gamma, k, f16m.K0_SEED, 6)
    assert res.n_blocks == 2  # [C; CA] already has rank 6 and C B = C D = 0
    O = observability_matrix(f16.A, f16.C)[:8]
    err = np.linalg.norm(res.F @ O - Kstar, 2)
    assert err <= 1e-4 * np.linalg.norm(Kstar, 2)
    assert err < 1e-3 * f16m.ALG4_ERROR_SEED  # the seed reports 0.84


@pytest.mark.parametrize("seed", [0, 1])
def test_alg4_random_actuator_plants(seed):
    pl, K0 = actuator_plant(seed)
    Kstar = solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma).K
    data = collect_data(pl, pl.F0, None, 0.1, 2 * min_data_groups(pl.n, pl.m, pl.p), np.random.default_rng(seed),
                        measure="output")
    res = alg4(data, pl.R, pl.gamma, 1.0, K0, pl.n)
    O = observability_matrix(pl.A, pl.C)[: res.n_blocks * pl.q]
    assert np.linalg.norm(res.F @ O - Kstar) <= 1e-4 * np.linalg.norm(Kstar)


def test_alg4_seed_literal_formulation_is_not_identifiable(f16, f16_output_data):
    """(4.45)-(4.47) as printed: Y = [y..y^(n-1)] and a full P~ (seed-notes, H9-H10)."""
    with pytest.raises(NotPersistentlyExcitingError, match="input terms"):
        alg4(f16_output_data, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, n_blocks=6)
    with pytest.raises(NotPersistentlyExcitingError, match="rank 45 < 68"):
        alg4(f16_output_data, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, reduce=False)


def test_alg4_detects_input_terms_in_the_derivatives():
    """Generic plant (C B != 0): y' contains u, Y != O x; the data say so instead of a wrong gain."""
    pl = random_plant(0)
    assert np.linalg.norm(pl.C @ pl.B) > 0.1
    K0 = pl.F0 @ pl.Cplus
    assert np.max(np.linalg.eigvals(pl.A - pl.B @ K0 @ pl.C).real) < 0
    data = collect_data(pl, K0 @ pl.C, None, 0.1, 60, np.random.default_rng(0), measure="output")
    with pytest.raises(NotPersistentlyExcitingError, match="do not fit"):
        alg4(data, pl.R, pl.gamma, 1.0, K0, pl.n)


def test_too_few_groups_and_no_excitation(f16):
    data = collect_data(f16, f16.F0, None, 0.1, 40, np.random.default_rng(0))
    with pytest.raises(NotPersistentlyExcitingError, match="at least 45"):
        alg3(data, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    quiet = ProbingNoise.multisine(2, 2, np.random.default_rng(0), amplitude=1e-300, disturbance_amplitude=1e-300)
    quiet = dataclasses.replace(quiet, amp_u=np.zeros((2, 8)), amp_d=np.zeros((2, 8)))
    data = collect_data(f16, f16.F0, quiet, 0.1, 90, np.random.default_rng(0))
    with pytest.raises(NotPersistentlyExcitingError, match="never excited"):
        alg3(data, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    # excitation in u only (no probing disturbance): G cannot be identified
    half = dataclasses.replace(ProbingNoise.multisine(2, 2, np.random.default_rng(0)), amp_d=np.zeros((2, 8)))
    data = collect_data(f16, f16.F0, half, 0.1, 90, np.random.default_rng(0))
    with pytest.raises(NotPersistentlyExcitingError):
        alg3(data, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)


def test_non_stabilizing_initial_gain_and_low_gamma(f16, f16_state_data):
    bad = -3 * np.array(f16.F0)
    assert np.max(np.linalg.eigvals(f16.A - f16.B @ bad).real) > 0
    with pytest.raises(NotStabilizingError, match="not positive"):
        alg3(f16_state_data, f16.Q, f16.R, f16.gamma, bad, f16.C)  # off-policy data, bad target policy
    with pytest.raises(RiccatiError, match="gamma"):
        alg3(f16_state_data, f16.Q, f16.R, 0.03, f16.F0, f16.C, max_iter=200)
    with pytest.raises(NotStabilizingError, match="diverged"):
        collect_data(f16, bad, None, 0.1, 60, np.random.default_rng(0))


def test_least_squares_as_printed_4_53_4_54_gives_the_wrong_value(f16, f16_state_data):
    """Phi of (4.53) without gamma^2 and Psi of (4.54) with its minus sign (seed-notes, H6-H7)."""
    d = f16_state_data
    reg = L._regressors(np.asarray(d.x), np.asarray(d.u), np.asarray(d.d), d.starts, d.steps, d.dt)
    F = np.array(f16.F0)
    Izv = reg.Izu + reg.Izz @ np.kron(np.eye(6), F).T
    IR = np.kron(np.eye(6), f16.R)
    Qbar = -F.T @ f16.R @ F - f16.Q
    P0 = solve_lyapunov(f16.A - f16.B @ F, f16.Q + F.T @ f16.R @ F)
    G1 = f16.D.T @ P0 / f16.gamma**2

    def solve(phi_g, sign):
        Phi = np.hstack([reg.dzq, phi_g * reg.Izd, -2 * Izv @ IR])
        th = np.linalg.lstsq(Phi, sign * reg.Izz @ Qbar.reshape(-1), rcond=None)[0]
        return L.unsvec(th[:21]), L.unvec(th[21:33], (2, 6))

    P_ok, G_ok = solve(-2 * f16.gamma**2, +1.0)
    assert np.linalg.norm(P_ok - P0) <= 1e-6 * np.linalg.norm(P0)
    assert np.linalg.norm(G_ok - G1) <= 1e-6 * np.linalg.norm(G1)
    P_sign, _ = solve(-2 * f16.gamma**2, -1.0)  # (4.54) as printed
    assert np.allclose(P_sign, -P_ok, rtol=1e-9, atol=1e-9 * np.abs(P_ok).max())
    _, G_nog = solve(-2.0, +1.0)  # (4.53) as printed: the unknown becomes gamma^2 G
    assert np.linalg.norm(G_nog - f16.gamma**2 * G1) <= 1e-6 * np.linalg.norm(G1) * f16.gamma**2


def test_finite_difference_weights_and_output_derivatives():
    for order in range(0, 5):
        w = fd_weights(order, 3)
        s = np.arange(-3, 4)
        for deg in range(7):
            exact = float(np.prod(np.arange(deg - order + 1, deg + 1))) * (0.0 ** (deg - order)) if deg >= order else 0.0
            assert np.dot(w, s.astype(float) ** deg) == pytest.approx(exact, abs=1e-9)
    t = 1e-3 * np.arange(2001)
    y = np.stack([np.sin(3 * t), np.cos(2 * t)], axis=1)
    Y = output_derivatives(y, 1e-3, 3)
    inner = slice(3, -3)
    assert np.allclose(Y[inner, 2], 3 * np.cos(3 * t[inner]), atol=1e-9)
    assert np.allclose(Y[inner, 5], -4 * np.cos(2 * t[inner]), atol=1e-5)


def test_min_data_groups_is_the_number_of_unknowns():
    assert min_data_groups(6, 2, 2) == 45  # F-16: 21 + 12 + 12 (Remark 15)
