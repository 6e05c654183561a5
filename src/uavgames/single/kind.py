"""Registry entry of kind ``single``."""

from uavgames.core.registry import ScenarioKind
from uavgames.single.rows import ROWS
from uavgames.single.run import run, write
from uavgames.single.schema import SingleScenario

KIND = ScenarioKind(name="single", schema=SingleScenario, run=run, write=write, rows=ROWS,
                    help="One quadrotor tracking a path (seed section 2.2, Figs 9-10).")
