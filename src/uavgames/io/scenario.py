"""Deprecated location (kept for one release): scenario loading moved to
:mod:`uavgames.core.registry` (``load_scenario``, ``validate``, ``builtin_names``,
``builtin_dir``) and :mod:`uavgames.core.sources` (``format_validation``,
``parse_override``, ``set_dotted``); each kind's schema lives in its package
(``uavgames.single.schema.SingleScenario`` -- formerly ``Scenario`` --,
``uavgames.formation.schema.FormationScenario``, ``uavgames.hinf.schema.HinfScenario``).
"""

from uavgames.core.registry import builtin_dir, builtin_names, load_scenario, validate
from uavgames.core.sources import format_validation, parse_override, set_dotted
from uavgames.formation.schema import FormationScenario
from uavgames.hinf.schema import HinfScenario
from uavgames.single.schema import SingleScenario as Scenario

__all__ = ["load_scenario", "validate", "builtin_dir", "builtin_names", "format_validation", "parse_override",
           "set_dotted", "Scenario", "FormationScenario", "HinfScenario"]
