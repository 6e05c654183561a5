"""Registry entry of kind ``pursuit``."""

from uavgames.core.registry import ScenarioKind
from uavgames.pursuit.rows import ROWS
from uavgames.pursuit.run import run, write
from uavgames.pursuit.schema import PursuitScenario

KIND = ScenarioKind(name="pursuit", schema=PursuitScenario, run=run, write=write, rows=ROWS,
                    help="Pursuit-evasion game with bounded velocities (seed chapter 3).")
