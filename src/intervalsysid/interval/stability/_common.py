"""What the stability modules share (private): the powers of descending coefficients."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["descending_powers"]


def descending_powers(n: int) -> NDArray[np.float64]:
    """Power of each descending coefficient of a degree-``n`` polynomial: ``n, n - 1, ..., 0``.

    Examples
    --------
    >>> descending_powers(3).tolist()
    [3.0, 2.0, 1.0, 0.0]
    """
    return np.arange(n, -1, -1, dtype=float)  # power of each descending coefficient
