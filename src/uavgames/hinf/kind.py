"""Registry entry of kind ``hinf``."""

from uavgames.core.registry import ScenarioKind
from uavgames.hinf.cli import app
from uavgames.hinf.reproduce_rows import EXPERIMENTS
from uavgames.hinf.run import run, write
from uavgames.hinf.schema import HinfScenario

KIND = ScenarioKind(name="hinf", schema=HinfScenario, run=run, write=write, rows=EXPERIMENTS, app=app,
                    help=app.info.help)
