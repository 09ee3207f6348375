"""Type aliases shared across nipath."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = ["XY", "Coords", "FloatArray", "IntArray", "BoolArray"]

XY: TypeAlias = tuple[float, float]
FloatArray: TypeAlias = NDArray[np.float64]
IntArray: TypeAlias = NDArray[np.int64]
BoolArray: TypeAlias = NDArray[np.bool_]
#: An ``(N, 2)`` array of points in map units.
Coords: TypeAlias = NDArray[np.float64]
