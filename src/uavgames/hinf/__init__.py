"""H-infinity static output-feedback design (seed chapter 4, eqs. 4.1-4.60).

Model-based designs return a :class:`HinfDesign` with a :class:`Certificate`:

* :func:`nash` -- Nash OPFB gains (4.30)-(4.31) from the GARE (4.14);
* :func:`suboptimal` -- Theorem 5, (4.9)-(4.10) for a given L;
* :func:`alg1`, :func:`alg2` -- Algorithms 1-2 (4.33)-(4.37).

Model-free learners take data only (never A, B, D):

* :func:`collect_data` simulates the true plant and returns :class:`StateData` / :class:`OutputData`;
* :func:`alg3` (state data, 4.38-4.55) and :func:`alg4` (output data, 4.45-4.47) return a
  :class:`LearningResult`; :func:`design` wraps collection, learning and certification.

Critical attenuation levels: :func:`critical_levels`, :func:`gamma_star_gare`,
:func:`gamma_star_sufficient`.  See docs/chapter4.md and docs/seed-notes.md.
"""

from uavgames.hinf.certificate import Certificate, certify, l2_gain, l2_gain_hamiltonian
from uavgames.hinf.data import OutputData, ProbingNoise, StateData, collect_data
from uavgames.hinf.designs import alg1, alg2, initial_gain, nash, suboptimal
from uavgames.hinf.gamma_star import CriticalLevels, critical_levels, gamma_star_gare, gamma_star_sufficient
from uavgames.hinf.learning import LearningResult, alg3, alg4, min_data_groups
from uavgames.hinf.plant import HinfPlant, f16_lateral, make_plant
from uavgames.hinf.plant_files import builtin_plants, load_plant
from uavgames.hinf.result import HinfDesign, IterationRecord
from uavgames.hinf.schema import AlgorithmConfig, LearningConfig
from uavgames.hinf.workflow import METHODS, design

__all__ = [
    "HinfPlant", "make_plant", "f16_lateral",
    "nash", "suboptimal", "alg1", "alg2", "initial_gain",
    "collect_data", "ProbingNoise", "StateData", "OutputData", "alg3", "alg4", "LearningResult",
    "min_data_groups",
    "HinfDesign", "IterationRecord", "Certificate", "certify", "l2_gain", "l2_gain_hamiltonian",
    "CriticalLevels", "critical_levels", "gamma_star_gare", "gamma_star_sufficient",
    "design", "load_plant", "builtin_plants", "LearningConfig", "AlgorithmConfig", "METHODS",
]
