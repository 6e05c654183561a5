"""Plant files (YAML) and the one-call front end :func:`design`.

A plant file is a YAML mapping::

    name: my-plant                # optional
    A: [[...], ...]               # n x n
    B: [[...], ...]               # n x m
    C: [[...], ...]               # q x n, full row rank
    D: [[...], ...]               # n x p
    Q: [[...], ...]               # n x n, PSD
    R: [[...], ...]               # m x m, PD
    gamma: 2.5
    F0: [[...], ...]              # optional, m x n initial stabilizing state-feedback gain
    L: [[...], ...]               # optional, m x n (Theorem 5)
    X0: [[...], ...]              # optional, n x n (cost tr(P X0)); identity by default
    algorithm: {variant: seed, tol: 1.0e-12, max_iter: 200}     # optional (Algorithms 1-2)
    learning:                     # optional (Algorithms 3-4)
      T: 0.1                      # interval of one data group [s]
      n_groups: null              # data groups; null = twice n(n+1)/2 + np + nm
      steps: 100                  # samples (RK4 steps) per interval, even
      noise: 1.0                  # probing-noise amplitude on u
      disturbance_noise: 1.0      # amplitude of the probing disturbance d
      n_sines: 8
      w_min: 0.1                  # rad/s
      w_max: 30.0                 # rad/s
      seed: 0
      k: 1.0                      # Q = k C'C for Algorithm 4
      n_blocks: null              # Algorithm 4 derivative blocks; null = smallest with rank n

The built-in name ``f16-lateral`` is the seed's example (4.56)-(4.60) with
``k = 0.05``.  ``--set key=value`` overrides (dotted keys, YAML values) are
applied before validation.
"""

from __future__ import annotations

import copy
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Literal, Optional

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from uavgames.errors import NotStabilizingError, ScenarioError
from uavgames.hinf import designs as _designs
from uavgames.hinf.certificate import certify
from uavgames.hinf.learning import ProbingNoise, alg3, alg4, collect_data, min_data_groups
from uavgames.hinf.plant import HinfPlant, f16_lateral, make_plant
from uavgames.hinf.result import HinfDesign, frozen
from uavgames.linalg import observability_matrix

__all__ = ["LearningConfig", "AlgorithmConfig", "load_plant", "builtin_plants", "design", "METHODS"]

METHODS = ("nash", "suboptimal", "alg1", "alg2", "alg3", "alg4")

Finite = Annotated[float, Field(allow_inf_nan=False)]
Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Matrix = list[list[Finite]]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LearningConfig(_Model):
    """Data collection and learner settings for Algorithms 3-4 (defaults are plant-independent)."""

    T: Pos = 0.1
    n_groups: Optional[Annotated[int, Field(ge=1)]] = None
    steps: Annotated[int, Field(ge=2, multiple_of=2)] = 100
    noise: Pos = 1.0
    disturbance_noise: Pos = 1.0
    n_sines: Annotated[int, Field(ge=1)] = 8
    w_min: Pos = 0.1
    w_max: Pos = 30.0
    seed: int = 0
    k: Pos = 1.0
    n_blocks: Optional[Annotated[int, Field(ge=1)]] = None
    tol: Pos = 1e-10
    max_iter: Annotated[int, Field(ge=1)] = 50

    def groups_for(self, n: int, m: int, p: int) -> int:
        """``n_groups`` or, when unset, twice the minimum n(n+1)/2 + np + nm (Remark 15)."""
        return int(self.n_groups) if self.n_groups is not None else 2 * min_data_groups(n, m, p)


class AlgorithmConfig(_Model):
    """Settings of the model-based iterations (Algorithms 1-2)."""

    variant: Literal["seed", "newton"] = "seed"
    tol: Pos = 1e-12
    max_iter: Annotated[int, Field(ge=1)] = 200


class PlantFile(_Model):
    name: str = "plant"
    description: str = ""
    A: Matrix
    B: Matrix
    C: Matrix
    D: Matrix
    Q: Matrix
    R: Matrix
    gamma: Pos
    F0: Optional[Matrix] = None
    L: Optional[Matrix] = None
    X0: Optional[Matrix] = None
    algorithm: AlgorithmConfig = AlgorithmConfig()
    learning: LearningConfig = LearningConfig()


def _plants_dir() -> Path:
    return Path(__file__).resolve().parent / "plants"


def builtin_plants() -> list[str]:
    """Built-in plant names: ``f16-lateral`` and the files in ``uavgames/hinf/plants``."""
    names = {"f16-lateral"} | {p.stem for p in _plants_dir().glob("*.yaml")}
    return sorted(names)


def _f16_data() -> dict:
    pl = f16_lateral()
    from uavgames.models import f16_lateral as f16

    return {
        "name": "f16-lateral",
        "description": "F-16 lateral dynamics, seed (4.56)-(4.60), rho = 0.3, gamma = 2.5",
        "A": pl.A.tolist(), "B": pl.B.tolist(), "C": pl.C.tolist(), "D": pl.D.tolist(),
        "Q": pl.Q.tolist(), "R": pl.R.tolist(), "gamma": pl.gamma, "F0": pl.F0.tolist(),
        "learning": {"k": f16.K_ALG4},
    }


def load_plant(source: str | Path, overrides: list[str] | None = None,
               gamma: float | None = None) -> tuple[HinfPlant, LearningConfig, AlgorithmConfig]:
    """Load a plant file or built-in name, apply ``--set`` overrides and an optional gamma.

    Raises
    ------
    ScenarioError
        Unknown file/name, invalid YAML, unknown or invalid fields.
    ShapeError, NotFiniteError, NotPositiveDefiniteError, RankDeficientError, NotStabilizableError
        From :func:`uavgames.hinf.plant.make_plant`.
    """
    from uavgames.io.scenario import format_validation, parse_override, set_dotted

    src = str(source)
    if src == "f16-lateral":
        data = _f16_data()
    else:
        path = Path(src)
        if not path.exists():
            cand = _plants_dir() / f"{src}.yaml"
            if not cand.exists():
                raise ScenarioError(
                    f"plant {src!r} is neither a file nor a built-in name; built-in: {', '.join(builtin_plants())}"
                )
            path = cand
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ScenarioError(f"plant '{path}': not valid YAML: {exc}") from None
        if not isinstance(data, dict):
            raise ScenarioError(f"plant '{path}': the top level must be a mapping with keys A, B, C, D, Q, R, gamma.")
        src = str(path)
    data = copy.deepcopy(data)
    for item in overrides or []:
        key, value = parse_override(item)
        set_dotted(data, key, value, src, what="plant")
    if gamma is not None:
        data["gamma"] = gamma
    try:
        pf = PlantFile.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(format_validation(err, repr(src), what="plant", schema_doc="docs/chapter4.md")) from None
    plant = make_plant(pf.A, pf.B, pf.C, pf.D, pf.Q, pf.R, pf.gamma, F0=pf.F0, L=pf.L, X0=pf.X0, name=pf.name)
    return plant, pf.learning, pf.algorithm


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
    ref = _designs.solve_gare_checked(plant)  # the lab's check: gamma > gamma* (RiccatiError naming gamma*)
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
    return HinfDesign(method="alg3", K=res.K, N=res.N, F=res.F, G=res.G, P=res.P, Kx=frozen(Kx), Nx=frozen(Nx),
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
    ref = _designs.solve_gare_checked(plant4)  # the lab's check: gamma > gamma* for Q = k C'C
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
    return HinfDesign(method="alg4", K=res.F, N=res.G, F=frozen(Kx), G=frozen(Nx), P=frozen(Px), Kx=frozen(Kx),
                      Nx=frozen(Nx), iterations=res.iterations, converged=res.converged, history=res.history,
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
        return _designs.nash(plant)
    if method == "suboptimal":
        return _designs.suboptimal(plant)
    if method == "alg1":
        return _designs.alg1(plant, plant.F0, variant=algorithm.variant, tol=algorithm.tol,
                             max_iter=algorithm.max_iter)
    if method == "alg2":
        return _designs.alg2(plant, plant.F0, tol=algorithm.tol, max_iter=algorithm.max_iter)
    if method == "alg3":
        return _design_alg3(plant, learning)
    if method == "alg4":
        return _design_alg4(plant, learning)
    raise ScenarioError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}.")
