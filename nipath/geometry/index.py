"""A spatial index over straight segments (a thin layer over shapely's STRtree)."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from nipath._types import FloatArray, IntArray
from nipath.kernels import segments_within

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
        self._a = np.ascontiguousarray(a, dtype=float)
        self._b = np.ascontiguousarray(b, dtype=float)
        self._lines = shapely.linestrings(np.stack([a, b], axis=1)) if len(a) else None
        self._tree = shapely.STRtree(self._lines if len(a) else [])
        self._magnitude = float(np.abs(self._a).max(initial=0.0))
        self._magnitude = max(self._magnitude, float(np.abs(self._b).max(initial=0.0)))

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
        if self.size == 0 or len(a) == 0:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        # The tree gives the pairs whose boxes, grown by ``distance``, meet; a compiled
        # screen decides all but the pairs within rounding of the bound, which GEOS
        # decides as before.  (Asking GEOS for every pair cost the thesis strategy most
        # of its time on big floors: long graph edges have big boxes.)
        lo, hi = np.minimum(a, b) - distance, np.maximum(a, b) + distance
        qi, ti = self._tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        magnitude = max(self._magnitude, float(np.abs(lo).max()), float(np.abs(hi).max()))
        slack = 1e-9 * (1.0 + magnitude)
        flag = segments_within(a, b, self._a, self._b, qi, ti, distance, slack)
        unsure = np.flatnonzero(flag == 2)
        if len(unsure) and self._lines is not None:
            q = qi[unsure]
            mine = lines[q] if lines is not None else segment_lines(a[q], b[q])
            # GEOS fails on lines of subnormal length and answers False, as the tree does.
            with np.errstate(invalid="ignore"):
                flag[unsure] = shapely.dwithin(mine, self._lines[ti[unsure]], distance)
        keep = flag == 1
        qi, ti = qi[keep], ti[keep]
        order = np.lexsort((ti, qi))
        return qi[order].astype(np.int64), ti[order].astype(np.int64)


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
