"""The one-call front end of chapter 4: :func:`design` runs one method on a plant
(what ``uavgames hinf design`` calls).

``alg3``/``alg4`` simulate the plant (:func:`~uavgames.hinf.data.collect_data`) and
hand only the data to the learner; the certificate is computed afterwards from
the model.  ``alg4`` designs for ``Q = k C'C`` (``learning.k``).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from uavgames.core.arrays import readonly
from uavgames.errors import NotStabilizingError, ScenarioError
from uavgames.hinf.certificate import certify
from uavgames.hinf.data import ProbingNoise, collect_data
from uavgames.hinf.designs import alg1, alg2, nash, solve_gare_checked, suboptimal
from uavgames.hinf.learning import alg3, alg4, min_data_groups
from uavgames.hinf.plant import HinfPlant
from uavgames.hinf.result import HinfDesign
from uavgames.hinf.schema import AlgorithmConfig, LearningConfig
from uavgames.linalg import observability_matrix

__all__ = ["METHODS", "design"]

METHODS = ("nash", "suboptimal", "alg1", "alg2", "alg3", "alg4")


def _model_free_initial_gain(plant: HinfPlant, who: str) -> np.ndarray:
    if plant.F0 is not None:
        F0 = np.array(plant.F0)
    elif np.max(np.linalg.eigvals(plant.A).real) < 0:
        F0 = np.zeros((plant.m, plant.n))
    else:
        raise NotStabilizingError(
            f"{who} is model-free and cannot compute an initial gain: give F0 (m x n, A - B F0 Hurwitz) in the "
            "plant file, or use an open-loop stable plant (then F0 = 0)."
        )
    alpha = float(np.max(np.linalg.eigvals(plant.A - plant.B @ F0).real))
    if not alpha < 0:
        raise NotStabilizingError(
            f"{who}: the initial gain F0 does not stabilize the plant (A - B F0 has an eigenvalue with real part "
            f"{alpha:.6g} >= 0); the data collection would diverge. Pass a stabilizing F0."
        )
    return F0


def _noise(plant: HinfPlant, cfg: LearningConfig, rng: np.random.Generator) -> ProbingNoise:
    return ProbingNoise.multisine(plant.m, plant.p, rng, amplitude=cfg.noise,
                                  disturbance_amplitude=cfg.disturbance_noise, n_sines=cfg.n_sines,
                                  w_min=cfg.w_min, w_max=cfg.w_max)


def _design_alg3(plant: HinfPlant, cfg: LearningConfig) -> HinfDesign:
    F0 = _model_free_initial_gain(plant, "alg3")
    ref = solve_gare_checked(plant)  # the lab's check: gamma > gamma* (RiccatiError naming gamma*)
    rng = np.random.default_rng(cfg.seed)
    s1 = cfg.groups_for(plant.n, plant.m, plant.p)
    data = collect_data(plant, F0, _noise(plant, cfg, rng), cfg.T, s1, rng, steps=cfg.steps, measure="state")
    res = alg3(data, plant.Q, plant.R, plant.gamma, F0, plant.C, X0=plant.X0, tol=cfg.tol, max_iter=cfg.max_iter)
    Kx = res.K @ plant.C
    Nx = res.N @ plant.C
    cert = certify(plant, Kx, Nx, res.P)
    extras = {
        "n_groups": res.n_groups, "min_groups": res.n_unknowns, "ls_residual": res.ls_residual,
        "ls_condition": res.ls_condition, "T": cfg.T, "steps": cfg.steps,
        "K_error_vs_nash": float(np.max(np.abs(res.K - ref.K @ plant.Cplus))),
        "F_rel_error_vs_nash": float(np.linalg.norm(res.F - ref.K) / np.linalg.norm(ref.K)),
    }
    return HinfDesign(method="alg3", K=res.K, N=res.N, F=res.F, G=res.G, P=res.P, Kx=readonly(Kx), Nx=readonly(Nx),
                      iterations=res.iterations, converged=res.converged, history=res.history, certificate=cert,
                      feedback="y", extras=MappingProxyType(extras))


def _design_alg4(plant: HinfPlant, cfg: LearningConfig) -> HinfDesign:
    Qk = cfg.k * plant.C.T @ plant.C
    plant4 = plant.with_(Q=Qk)
    F0 = _model_free_initial_gain(plant4, "alg4")
    K0 = F0 @ plant.Cplus
    if np.linalg.norm(K0 @ plant.C - F0) > 1e-9 * max(1.0, float(np.linalg.norm(F0))):
        raise NotStabilizingError(
            "alg4 uses output data only, so its initial policy must be an output feedback u = -K0 y: F0 must lie in "
            "the row space of C (F0 = K0 C, as the seed's 4.60). Give such an F0."
        )
    ref = solve_gare_checked(plant4)  # the lab's check: gamma > gamma* for Q = k C'C
    rng = np.random.default_rng(cfg.seed)
    s1 = cfg.groups_for(plant.n, plant.m, plant.p)
    data = collect_data(plant4, F0, _noise(plant4, cfg, rng), cfg.T, s1, rng, steps=cfg.steps, measure="output")
    res = alg4(data, plant.R, plant.gamma, cfg.k, K0, plant.n, n_blocks=cfg.n_blocks, tol=cfg.tol,
               max_iter=cfg.max_iter)
    # certificate (model-based, after learning): Y = O_nu x
    O = observability_matrix(plant.A, plant.C)[: res.n_blocks * plant.q]
    Kx = res.F @ O
    Nx = res.G @ O
    Px = O.T @ res.P @ O
    cert = certify(plant4, Kx, Nx, Px, Q=Qk)
    extras = {
        "n_groups": res.n_groups, "min_groups": min_data_groups(plant.n, plant.m, plant.p),
        "n_blocks": res.n_blocks, "k": cfg.k, "ls_residual": res.ls_residual, "ls_condition": res.ls_condition,
        "T": cfg.T, "steps": cfg.steps,
        "FO_error_vs_Kstar_2norm": float(np.linalg.norm(Kx - ref.K, 2)),
        "FO_rel_error_vs_Kstar": float(np.linalg.norm(Kx - ref.K) / np.linalg.norm(ref.K)),
    }
    return HinfDesign(method="alg4", K=res.F, N=res.G, F=readonly(Kx), G=readonly(Nx), P=readonly(Px), Kx=readonly(Kx),
                      Nx=readonly(Nx), iterations=res.iterations, converged=res.converged, history=res.history,
                      certificate=cert, feedback="Y", extras=MappingProxyType(extras))


def design(plant: HinfPlant, method: str = "nash", *, learning: LearningConfig | None = None,
           algorithm: AlgorithmConfig | None = None) -> HinfDesign:
    """Run one design method on ``plant`` (what ``uavgames hinf design`` calls).

    ``alg3``/``alg4`` simulate the plant (:func:`~uavgames.hinf.learning.collect_data`)
    and hand only the data to the learner; the certificate is computed afterwards
    from the model.  ``alg4`` designs for ``Q = k C'C`` (``learning.k``).
    """
    learning = LearningConfig() if learning is None else learning
    algorithm = AlgorithmConfig() if algorithm is None else algorithm
    if method == "nash":
        return nash(plant)
    if method == "suboptimal":
        return suboptimal(plant)
    if method == "alg1":
        return alg1(plant, plant.F0, variant=algorithm.variant, tol=algorithm.tol,
                             max_iter=algorithm.max_iter)
    if method == "alg2":
        return alg2(plant, plant.F0, tol=algorithm.tol, max_iter=algorithm.max_iter)
    if method == "alg3":
        return _design_alg3(plant, learning)
    if method == "alg4":
        return _design_alg4(plant, learning)
    raise ScenarioError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}.")
