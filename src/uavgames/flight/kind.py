"""Registry entry of kind ``flight``."""

from uavgames.core.registry import ScenarioKind
from uavgames.flight.rows import ROWS
from uavgames.flight.run import run, write
from uavgames.flight.schema import FlightScenario

KIND = ScenarioKind(name="flight", schema=FlightScenario, run=run, write=write, rows=ROWS,
                    help="A formation flown by the software-in-the-loop stack (MAVLink 2 over UDP, seed 2.4-2.5).")
