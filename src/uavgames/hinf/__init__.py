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

from uavgames.core.lazy import lazy_exports

#: public name -> module (imported on first use: ``import uavgames.hinf`` stays light, so does every
#: command line that does not run a design)
_WHERE = {
    "Certificate": "uavgames.hinf.certificate",
    "certify": "uavgames.hinf.certificate",
    "l2_gain": "uavgames.hinf.certificate",
    "l2_gain_hamiltonian": "uavgames.hinf.certificate",
    "OutputData": "uavgames.hinf.data",
    "ProbingNoise": "uavgames.hinf.data",
    "StateData": "uavgames.hinf.data",
    "collect_data": "uavgames.hinf.data",
    "alg1": "uavgames.hinf.designs",
    "alg2": "uavgames.hinf.designs",
    "initial_gain": "uavgames.hinf.designs",
    "nash": "uavgames.hinf.designs",
    "suboptimal": "uavgames.hinf.designs",
    "CriticalLevels": "uavgames.hinf.gamma_star",
    "critical_levels": "uavgames.hinf.gamma_star",
    "gamma_star_gare": "uavgames.hinf.gamma_star",
    "gamma_star_sufficient": "uavgames.hinf.gamma_star",
    "LearningResult": "uavgames.hinf.learning",
    "alg3": "uavgames.hinf.learning",
    "alg4": "uavgames.hinf.learning",
    "min_data_groups": "uavgames.hinf.learning",
    "HinfPlant": "uavgames.hinf.plant",
    "f16_lateral": "uavgames.hinf.plant",
    "make_plant": "uavgames.hinf.plant",
    "builtin_plants": "uavgames.hinf.plant_files",
    "load_plant": "uavgames.hinf.plant_files",
    "HinfDesign": "uavgames.hinf.result",
    "IterationRecord": "uavgames.hinf.result",
    "AlgorithmConfig": "uavgames.hinf.schema",
    "LearningConfig": "uavgames.hinf.schema",
    "METHODS": "uavgames.hinf.workflow",
    "design": "uavgames.hinf.workflow",
}

__all__ = [
    "HinfPlant", "make_plant", "f16_lateral",
    "nash", "suboptimal", "alg1", "alg2", "initial_gain",
    "collect_data", "ProbingNoise", "StateData", "OutputData", "alg3", "alg4", "LearningResult",
    "min_data_groups",
    "HinfDesign", "IterationRecord", "Certificate", "certify", "l2_gain", "l2_gain_hamiltonian",
    "CriticalLevels", "critical_levels", "gamma_star_gare", "gamma_star_sufficient",
    "design", "load_plant", "builtin_plants", "LearningConfig", "AlgorithmConfig", "METHODS",
]


__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
