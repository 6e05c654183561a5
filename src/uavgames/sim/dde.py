"""Deprecated: the old home of the delay-equation simulation; import from :mod:`uavgames.delay`.

This module only re-exports, for one release; it will be removed.
``simulate_dde``, ``DDEResult`` and ``MAX_STEPS`` are now in
:mod:`uavgames.delay.simulate` (and ``simulate_dde``, ``DDEResult`` in
:mod:`uavgames.delay`).  ``MAX_STEPS`` is re-exported for reading only; to
change it, set ``uavgames.delay.simulate.MAX_STEPS``.
"""

from __future__ import annotations

from uavgames.delay.simulate import MAX_STEPS, DDEResult, simulate_dde

__all__ = ["simulate_dde", "DDEResult", "MAX_STEPS"]
