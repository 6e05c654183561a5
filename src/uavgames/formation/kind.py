"""Registry entry of kind ``formation``."""

from uavgames.core.registry import ScenarioKind
from uavgames.formation.analysis import analyze_formation
from uavgames.formation.cli import app
from uavgames.formation.rows import ROWS
from uavgames.formation.run import run, run_many, write
from uavgames.formation.schema import FormationScenario

KIND = ScenarioKind(name="formation", schema=FormationScenario, run=run, write=write, rows=ROWS, app=app,
                    analyze=analyze_formation, run_many=run_many,
                    help=app.info.help)
