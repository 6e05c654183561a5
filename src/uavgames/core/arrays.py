"""Read-only arrays: the one helper every frozen result uses."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

__all__ = ["readonly"]


def readonly(X: ArrayLike, dtype: DTypeLike = np.float64, *, copy: bool = True) -> NDArray:
    """Return ``X`` as a read-only array of ``dtype``.

    ``copy=True`` (default) never aliases the caller's buffer, so freezing
    the result cannot make the caller's own array read-only.  ``dtype=None``
    keeps the input's dtype.
    """
    a = np.array(X, dtype=dtype, copy=True) if copy else np.asarray(X, dtype=dtype)
    a.setflags(write=False)
    return a
