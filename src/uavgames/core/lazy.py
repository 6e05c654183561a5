"""Lazy package exports: ``import uavgames.<package>`` stays light, and each public name imports its module on
first use (PEP 562 module ``__getattr__``).

A package ``__init__`` that re-exports names from its modules writes::

    from uavgames.core.lazy import lazy_exports

    _WHERE = {"name": "uavgames.package.module", ...}
    __getattr__, __dir__ = lazy_exports(__name__, _WHERE)
    __all__ = sorted(_WHERE)

The first access imports the module and caches the value in the package's namespace, so later reads are
plain attribute reads and ``from uavgames.package import name`` works as before.  A re-exported constant is
therefore a copy taken at its first read: to change one, set it on the module that defines it.
"""

from __future__ import annotations

import importlib
import sys
from typing import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, where: Mapping[str, str]) -> tuple[Callable[[str], object], Callable[[], list]]:
    """``(__getattr__, __dir__)`` for the package named ``package``; ``where``: public name -> defining module."""

    def __getattr__(name: str):
        if name in where:
            value = getattr(importlib.import_module(where[name]), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__
