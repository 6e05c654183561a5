"""Plant files (YAML): a file path or a built-in name -> a validated :class:`~uavgames.hinf.plant.HinfPlant`.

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

Built-in plants are the files in ``uavgames/hinf/plants/``: ``f16-lateral``
(the seed's example (4.56)-(4.60) with ``k = 0.05``) and ``example-4state``.  ``--set key=value`` overrides (dotted keys, YAML values) are
applied before validation.
"""

from __future__ import annotations

from pathlib import Path

from uavgames.core.sources import apply_overrides, read_source, validate_model
from uavgames.hinf.plant import HinfPlant, make_plant
from uavgames.hinf.schema import AlgorithmConfig, LearningConfig, PlantFile

__all__ = ["plants_dir", "builtin_plants", "load_plant"]


def plants_dir() -> Path:
    """Folder of the built-in plant files."""
    return Path(__file__).resolve().parent / "plants"


def builtin_plants() -> list[str]:
    """Built-in plant names (the files in ``uavgames/hinf/plants``)."""
    return sorted(p.stem for p in plants_dir().glob("*.yaml"))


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
    data, where = read_source(source, plants_dir(), "plant", builtin_plants)
    data = apply_overrides(data, overrides, where, what="plant")
    if gamma is not None:
        data["gamma"] = gamma
    pf = validate_model(PlantFile, data, where, what="plant", schema_doc="docs/chapter4.md")
    plant = make_plant(pf.A, pf.B, pf.C, pf.D, pf.Q, pf.R, pf.gamma, F0=pf.F0, L=pf.L, X0=pf.X0, name=pf.name)
    return plant, pf.learning, pf.algorithm
