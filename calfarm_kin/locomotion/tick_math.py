"""Small-vector arithmetic for the walker's 50 Hz step, in scalar floats.

On 3-vectors numpy's generic calls cost more than the arithmetic (`np.cross` ~15 us, most of it
argument handling); these give the same values, operation for operation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["cross3"]


def cross3(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """np.cross(a, b) of two 3-vectors (its products and differences in its order)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
