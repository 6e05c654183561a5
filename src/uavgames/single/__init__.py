"""Kind ``single``: one quadrotor with the chapter-2 cascade tracking a path (seed Figs 9-10).

Parts: :mod:`~uavgames.single.schema` (with ``to_domain``), :mod:`~uavgames.single.build`
(the quadrotor blocks every quadrotor kind reuses), :mod:`~uavgames.single.run`
(``run`` -> :class:`~uavgames.single.run.TrackingRun`, ``write``),
:mod:`~uavgames.single.rows` (reproduce rows), :mod:`~uavgames.single.kind` (registry entry).
"""
