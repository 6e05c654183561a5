"""Registry entry of kind ``containment``."""

from uavgames.containment.analysis import analyze_containment
from uavgames.containment.cli import app
from uavgames.containment.rows import ROWS
from uavgames.containment.run import run, write
from uavgames.containment.schema import ContainmentScenario
from uavgames.core.registry import ScenarioKind
from uavgames.errors import ScenarioError


def _analyze(scn, **options) -> dict:
    if options:
        raise ScenarioError(f"{', '.join('--' + k for k in options)} does not apply to a containment scenario; "
                            "remove it")
    return analyze_containment(scn)


KIND = ScenarioKind(name="containment", schema=ContainmentScenario, run=run, write=write, rows=ROWS, app=app,
                    analyze=_analyze,
                    help=app.info.help)
