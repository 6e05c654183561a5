"""What the benchmark scripts share (they run as scripts, so this folder is on sys.path)."""

from __future__ import annotations

import time


def timed(fn) -> tuple[float, object]:
    """``(seconds, fn())`` measured with ``time.perf_counter``."""
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out
