"""A spatial index over straight segments (a thin layer over shapely's STRtree)."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from nipath._types import FloatArray, IntArray

__all__ = ["PointIndex", "SegmentIndex", "segment_lines"]


class SegmentIndex:
    """Find which indexed segments come within a distance of query segments.

    Parameters
    ----------
    a, b : (n, 2) ndarray of float
        Segment endpoints.

    Examples
    --------
    >>> idx = SegmentIndex(np.array([[0., 0.], [0., 5.]]), np.array([[1., 0.], [1., 5.]]))
    >>> q, t = idx.within(np.array([[0., 1.]]), np.array([[1., 1.]]), 1.5)
    >>> q.tolist(), t.tolist()
    ([0], [0])
    """

    def __init__(self, a: FloatArray, b: FloatArray) -> None:
        self.size = len(a)
        self._tree = shapely.STRtree(shapely.linestrings(np.stack([a, b], axis=1)))

    def within(
        self, a: FloatArray, b: FloatArray, distance: float, lines: Any = None
    ) -> tuple[IntArray, IntArray]:
        """Return index pairs ``(query, indexed)`` of segments within ``distance``.

        Parameters
        ----------
        a, b : (m, 2) ndarray of float
            Query segments.
        distance : float
            Exact (GEOS) distance bound, inclusive.
        lines : array of shapely LineString, optional
            The query segments already built (:func:`segment_lines` of ``a``, ``b``),
            when several indexes are asked about the same segments.

        Returns
        -------
        query, indexed : (k,) ndarray of int
            Sorted by query index, then indexed index.
        """
        return _within(self._tree, self.size, a, b, distance, lines)


class PointIndex:
    """Find which indexed points come within a distance of query segments.

    Parameters
    ----------
    points : (n, 2) ndarray of float

    Examples
    --------
    >>> idx = PointIndex(np.array([[0., 1.], [5., 5.]]))
    >>> q, t = idx.within(np.array([[-1., 0.]]), np.array([[1., 0.]]), 1.0)
    >>> q.tolist(), t.tolist()
    ([0], [0])
    """

    def __init__(self, points: FloatArray) -> None:
        self.size = len(points)
        # Points, not zero-length segments: GEOS does not index degenerate lines reliably.
        self._tree = shapely.STRtree(shapely.points(points))

    def within(
        self, a: FloatArray, b: FloatArray, distance: float, lines: Any = None
    ) -> tuple[IntArray, IntArray]:
        """Return index pairs ``(query, point)`` within ``distance`` (inclusive, exact).

        Parameters
        ----------
        a, b : (m, 2) ndarray of float
            Query segments.
        distance : float
        lines : array of shapely LineString, optional
            The query segments already built (:func:`segment_lines`).

        Returns
        -------
        query, point : (k,) ndarray of int
            Sorted by query index, then point index.
        """
        return _within(self._tree, self.size, a, b, distance, lines)


def segment_lines(a: FloatArray, b: FloatArray) -> Any:
    """Return the segments ``a[k] b[k]`` as shapely LineStrings.

    Parameters
    ----------
    a, b : (m, 2) ndarray of float

    Returns
    -------
    (m,) ndarray of shapely LineString
    """
    return shapely.linestrings(np.stack([a, b], axis=1))


def _within(
    tree: shapely.STRtree, size: int, a: FloatArray, b: FloatArray, distance: float, lines: Any
) -> tuple[IntArray, IntArray]:
    """Pairs ``(query segment, indexed item)`` within ``distance``, sorted."""
    if size == 0 or len(a) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    if lines is None:
        lines = segment_lines(a, b)
    pairs = tree.query(lines, predicate="dwithin", distance=distance)
    order = np.lexsort((pairs[1], pairs[0]))
    return pairs[0][order].astype(np.int64), pairs[1][order].astype(np.int64)
