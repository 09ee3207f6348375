"""Spatial indexes over straight segments and points.

Candidates come from shapely's STRtree or, with ``grid=True``, from a compiled uniform
grid (:class:`~nipath.geometry.grid.BoxGrid`) that gives exactly the STRtree's envelope
pairs without a GEOS call per query: the collision checker's many small queries pay
for it, the planner's few big ones over long graph edges keep the tree.  Either way a
compiled screen decides the pairs clearly within or beyond the distance and GEOS the
rest, so both give GEOS's answer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from nipath._types import FloatArray, IntArray
from nipath.geometry.grid import BoxGrid, points_within
from nipath.kernels import runs_within, segments_within

__all__ = ["PointIndex", "SegmentIndex", "distinct", "near_segments", "segment_lines"]

#: Query segments screened together by :func:`near_segments`.
_RUN = 16


class SegmentIndex:
    """Find which indexed segments come within a distance of query segments.

    Parameters
    ----------
    a, b : (n, 2) ndarray of float
        Segment endpoints.
    grid : bool, optional
        Find candidates with a compiled uniform grid instead of an STRtree: the same
        answers, much less overhead per query, but long segments are listed in every
        cell they cover (the grid is coarsened to bound that).

    Examples
    --------
    >>> idx = SegmentIndex(np.array([[0., 0.], [0., 5.]]), np.array([[1., 0.], [1., 5.]]))
    >>> q, t = idx.within(np.array([[0., 1.]]), np.array([[1., 1.]]), 1.5)
    >>> q.tolist(), t.tolist()
    ([0], [0])
    """

    def __init__(self, a: FloatArray, b: FloatArray, *, grid: bool = False) -> None:
        self.size = len(a)
        self._a = np.ascontiguousarray(a, dtype=float)
        self._b = np.ascontiguousarray(b, dtype=float)
        self._grid: BoxGrid | None = None
        self._lines_built: Any = None
        if grid:
            # The envelopes GEOS would take: exact minima and maxima of the ends.
            self._grid = BoxGrid.build(np.minimum(self._a, self._b), np.maximum(self._a, self._b))
        self._tree = shapely.STRtree(self._lines if len(a) and not grid else [])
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
        if self._grid is not None:
            # Only the cells near each segment: every pair is measured below, and a
            # long sample segment's box holds many cells far from it.
            qi, ti = self._grid.query_near(a, b, distance)
        else:
            qi, ti = self._tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        magnitude = max(self._magnitude, float(np.abs(lo).max()), float(np.abs(hi).max()))
        slack = 1e-9 * (1.0 + magnitude)
        flag = segments_within(a, b, self._a, self._b, qi, ti, distance, slack)
        unsure = np.flatnonzero(flag == 2)
        if len(unsure):
            q = qi[unsure]
            mine = lines[q] if lines is not None else segment_lines(a[q], b[q])
            # GEOS fails on lines of subnormal length and answers False, as the tree does.
            with np.errstate(invalid="ignore"):
                flag[unsure] = shapely.dwithin(mine, self._lines[ti[unsure]], distance)
        keep = flag == 1
        qi, ti = qi[keep], ti[keep]
        if self._grid is not None:
            return qi, ti  # the grid's pairs come sorted, as int64
        order = np.lexsort((ti, qi))
        return qi[order].astype(np.int64), ti[order].astype(np.int64)

    @property
    def _lines(self) -> Any:
        """The indexed segments as LineStrings, built when first needed."""
        if self._lines_built is None and self.size:
            self._lines_built = segment_lines(self._a, self._b)
        return self._lines_built


class PointIndex:
    """Find which indexed points come within a distance of query segments.

    Parameters
    ----------
    points : (n, 2) ndarray of float
    grid : bool, optional
        Find candidates with a compiled uniform grid and screen them with a compiled
        distance, leaving GEOS only the queries with a pair too close to call (and
        degenerate query segments): the same answers, much less overhead per query.

    Examples
    --------
    >>> idx = PointIndex(np.array([[0., 1.], [5., 5.]]))
    >>> q, t = idx.within(np.array([[-1., 0.]]), np.array([[1., 0.]]), 1.0)
    >>> q.tolist(), t.tolist()
    ([0], [0])
    """

    def __init__(self, points: FloatArray, *, grid: bool = False) -> None:
        self.size = len(points)
        self._points = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        self._tree_built: shapely.STRtree | None = None
        self._grid = BoxGrid.build(self._points, self._points) if grid else None
        self._magnitude = float(np.abs(self._points).max(initial=0.0))

    @property
    def _tree(self) -> shapely.STRtree:
        """The STRtree of the points, built when first needed."""
        if self._tree_built is None:
            # Points, not zero-length segments: GEOS does not index degenerate lines
            # reliably.
            self._tree_built = shapely.STRtree(shapely.points(self._points))
        return self._tree_built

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
        if self._grid is None or self.size == 0 or len(a) == 0:
            return _within(self._tree, self.size, a, b, distance, lines)
        # The candidates GEOS's dwithin query looks at (the query's envelope grown by
        # the distance), screened; a query with any pair too close to call, or a
        # degenerate segment, is asked of GEOS whole, so its answer is GEOS's own.
        lo, hi = np.minimum(a, b) - distance, np.maximum(a, b) + distance
        qi, ti = self._grid.query_near(a, b, distance)
        magnitude = max(self._magnitude, float(np.abs(lo).max()), float(np.abs(hi).max()))
        slack = 1e-9 * (1.0 + magnitude)
        flag = points_within(a, b, self._points, qi, ti, distance, slack)
        keep = flag == 1
        rows = distinct(qi[flag == 2])
        if len(rows):
            doubtful = np.zeros(len(a), dtype=bool)
            doubtful[rows] = True
            keep &= ~doubtful[qi]
            mine = lines[rows] if lines is not None else segment_lines(a[rows], b[rows])
            r, t = self._tree.query(mine, predicate="dwithin", distance=distance)
            qi = np.concatenate([qi[keep], rows[r]])
            ti = np.concatenate([ti[keep], t])
            order = np.lexsort((ti, qi))
            return qi[order].astype(np.int64), ti[order].astype(np.int64)
        return qi[keep], ti[keep]  # the grid's pairs come sorted, as int64


def near_segments(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    distance: float,
    among: IntArray | None = None,
) -> IntArray:
    """Return the segments ``c[t] d[t]`` within ``distance`` of any query segment.

    No index: every segment of ``among`` is screened by the queries' bounding box, then
    by runs of :data:`_RUN` consecutive queries, then pair by pair with a compiled
    distance, GEOS deciding the pairs within rounding of the bound; the answer is
    GEOS's (the indexed side of :meth:`SegmentIndex.within`).  For a path's many short
    samples against a graph's edges: the samples of one run meet the same long edges,
    and an index over a million edges cost more to build than the scans it saves.

    Parameters
    ----------
    a, b : (m, 2) ndarray of float
        Query segments.
    c, d : (n, 2) ndarray of float
        The segments to find.
    distance : float
        Exact (GEOS) distance bound, inclusive.
    among : (k,) ndarray of int, optional
        Only these segments are candidates (default: all).

    Returns
    -------
    (j,) ndarray of int
        Indices into ``c``, sorted, without repeats.

    Examples
    --------
    >>> c, d = np.array([[0., 0.], [0., 5.]]), np.array([[1., 0.], [1., 5.]])
    >>> near_segments(np.array([[0., 1.]]), np.array([[1., 1.]]), c, d, 1.5)
    array([0])
    """
    if among is None:
        among = np.arange(len(c), dtype=np.int64)
    among = np.ascontiguousarray(among, dtype=np.int64)
    if len(a) == 0 or len(among) == 0:
        return np.zeros(0, dtype=np.int64)
    a = np.ascontiguousarray(a, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    start = np.append(np.arange(0, len(a), _RUN), len(a))
    magnitude = max(
        float(np.abs(a).max()),
        float(np.abs(b).max()),
        float(np.abs(c[among]).max()),
        float(np.abs(d[among]).max()),
    ) + abs(distance)
    slack = 1e-9 * (1.0 + magnitude)
    sure, uq, uk = runs_within(a, b, c, d, start, among, distance, slack)
    if len(uk):
        open_ = ~sure[uk]
        uq, uk = uq[open_], uk[open_]
        t = among[uk]
        with np.errstate(invalid="ignore"):  # GEOS: lines of subnormal length are False
            near = shapely.dwithin(segment_lines(a[uq], b[uq]), segment_lines(c[t], d[t]), distance)
        sure[uk[near]] = True
    return np.sort(among[sure])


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


def distinct(values: IntArray) -> IntArray:
    """Return ``np.unique(values)``, in one pass when ``values`` is already sorted.

    The indexes' pairs come sorted by query, and the collision check asks for the
    distinct queries of a few dozen pairs hundreds of times a plan, where sorting them
    again cost more than the pairs.

    Parameters
    ----------
    values : (k,) ndarray of int

    Returns
    -------
    (k',) ndarray of int
        Sorted, each value once.

    Examples
    --------
    >>> distinct(np.array([1, 1, 2, 5, 5])).tolist(), distinct(np.array([3, 1, 3])).tolist()
    ([1, 2, 5], [1, 3])
    """
    if len(values) < 2:
        same: IntArray = values.copy()
        return same
    if not (values[1:] >= values[:-1]).all():
        out: IntArray = np.unique(values)
        return out
    keep = np.empty(len(values), dtype=bool)
    keep[0] = True
    keep[1:] = values[1:] != values[:-1]
    kept: IntArray = np.compress(keep, values)
    return kept
