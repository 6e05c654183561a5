"""Registry module of the fake kind ``fakebatch`` (one with ``run_many``)."""

from sweep.fakekind import BATCH_KIND as KIND

__all__ = ["KIND"]
