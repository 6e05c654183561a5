"""uavgames: multi-UAV distributed control and differential games.

Layers (see docs/architecture.md): ``linalg`` and ``graphs`` (verified math),
``models`` (plants), ``control`` (attitude loop, inversion, backstepping),
``sim`` (batched fixed-step simulation), ``io`` (scenarios, logs), ``report``
(figures) and the ``uavgames`` command (``uavgames.cli``).
"""

from __future__ import annotations

__version__ = "0.1.0"

from uavgames import errors  # noqa: F401  (re-exported for convenience)
