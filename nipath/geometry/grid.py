"""A uniform grid over boxes, compiled: the candidates an STRtree envelope query gives.

Why: the collision checker asks its indexes a few hundred small questions per plan,
and on small floors most of their time went to building shapely boxes and crossing
into GEOS per query.  Here the indexed boxes are binned into a uniform grid once, and
a query walks the cells its box covers, so a whole batch of queries is one compiled
call.

Why the answer is an STRtree's: a pair is reported iff ``qlo <= thi`` and
``qhi >= tlo`` on both axes, from the same float64 numbers, which is GEOS's inclusive
envelope test.  The cells only prune: cell numbers are a monotone function of the
coordinate (``floor((x - x0) / h)``, rounding included, then clamped), so two boxes that
overlap share the cell of the overlap's low corner, and no overlapping pair is missed.
An item in several cells is reported once (a stamp per item).

The checker's other compiled loops live here too: cutting a path's pieces into sample
segments and splitting doubtful ones, both bit for bit the numpy arithmetic they
replaced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nipath._types import BoolArray, Coords, FloatArray, IntArray

__all__ = [
    "BoxGrid",
    "cut_quadratics",
    "pieces_as_quadratics",
    "sample_quadratics",
    "points_within",
    "scalar_hypot",
    "screen_pairs",
    "split_quadratics",
    "warm_up",
]

#: The most cells a grid has, whatever the number of items.
_MAX_CELLS = 1 << 20
#: Cell entries allowed per item before the grid is made coarser: items whose boxes
#: cover many cells are listed in each, and this keeps the lists linear in the items.
_ENTRIES_PER_ITEM = 8
#: Below this squared length a query segment is left to GEOS (which treats segments of
#: subnormal length in ways of its own); far above the subnormal range.
_TINY_SQUARED = 1e-250
#: Hits of one query sorted by insertion (more go to ``np.sort``).
_INSERTION_SORT = 64


@njit("float64(float64, float64)", cache=True)
def scalar_hypot(x: float, y: float) -> float:
    """Return ``numpy.hypot`` of two floats, without numpy's per-call overhead.

    The same C library ``hypot`` that numpy calls, so the same bits; a compiled call
    costs a quarter of a numpy ufunc call on scalars, and path smoothing asks for
    thousands per plan.

    Parameters
    ----------
    x, y : float

    Returns
    -------
    float

    Examples
    --------
    >>> scalar_hypot(3.0, 4.0)
    5.0
    """
    return math.hypot(x, y)


@njit(cache=True)
def _cell(x: float, lo: float, h: float, n: int) -> int:
    # Clamp in floating point first: ``inf`` and huge ratios never reach ``int``.
    f = np.floor((x - lo) / h)
    if not f >= 0.0:  # also NaN
        return 0
    if f >= n:
        return n - 1
    return int(f)


@njit(cache=True)
def _entries(
    lo: FloatArray, hi: FloatArray, x0: float, y0: float, hx: float, hy: float, nx: int, ny: int
) -> int:
    """How many cell entries the items' boxes make on this grid."""
    total = 0
    for t in range(lo.shape[0]):
        i0, i1 = _cell(lo[t, 0], x0, hx, nx), _cell(hi[t, 0], x0, hx, nx)
        j0, j1 = _cell(lo[t, 1], y0, hy, ny), _cell(hi[t, 1], y0, hy, ny)
        total += (i1 - i0 + 1) * (j1 - j0 + 1)
    return total


@njit(cache=True)
def _bin(
    lo: FloatArray, hi: FloatArray, x0: float, y0: float, hx: float, hy: float, nx: int, ny: int
) -> tuple[IntArray, IntArray]:
    """CSR lists (``start``, ``items``) of the items whose boxes cover each cell."""
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    n = lo.shape[0]
    for t in range(n):
        i0, i1 = _cell(lo[t, 0], x0, hx, nx), _cell(hi[t, 0], x0, hx, nx)
        j0, j1 = _cell(lo[t, 1], y0, hy, ny), _cell(hi[t, 1], y0, hy, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                count[j * nx + i + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    for t in range(n):
        i0, i1 = _cell(lo[t, 0], x0, hx, nx), _cell(hi[t, 0], x0, hx, nx)
        j0, j1 = _cell(lo[t, 1], y0, hy, ny), _cell(hi[t, 1], y0, hy, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                c = j * nx + i
                items[fill[c]] = t
                fill[c] += 1
    return start, items


@njit(cache=True, inline="always")
def _push(qi: IntArray, ti: IntArray, k: int, q: int, t: int) -> tuple[IntArray, IntArray]:
    """Put pair ``(q, t)`` at ``k``, doubling the arrays when they are full."""
    if k == qi.shape[0]:
        grown_q = np.empty(2 * k, dtype=np.int64)
        grown_t = np.empty(2 * k, dtype=np.int64)
        grown_q[:k] = qi[:k]
        grown_t[:k] = ti[:k]
        qi, ti = grown_q, grown_t
    qi[k] = q
    ti[k] = t
    return qi, ti


@njit(cache=True, inline="always")
def _sort_run(ti: IntArray, first: int, k: int) -> None:
    """Sort one query's items ``ti[first:k]`` in place.

    A query meets a handful of items, in runs already sorted (one per cell): sorted in
    place, where ``np.sort`` allocated an array per query (most of the query's time on
    small floors); long lists still go to ``np.sort``.
    """
    if k - first > _INSERTION_SORT:
        ti[first:k] = np.sort(ti[first:k])
        return
    for u in range(first + 1, k):
        v = ti[u]
        r = u
        while r > first and ti[r - 1] > v:
            ti[r] = ti[r - 1]
            r -= 1
        ti[r] = v


@njit(cache=True)
def _query(
    start: IntArray,
    items: IntArray,
    tlo: FloatArray,
    thi: FloatArray,
    x0: float,
    y0: float,
    hx: float,
    hy: float,
    nx: int,
    ny: int,
    qlo: FloatArray,
    qhi: FloatArray,
) -> tuple[IntArray, IntArray]:
    """Every pair ``(query, item)`` whose boxes meet (inclusive), each once, sorted."""
    m = qlo.shape[0]
    stamp = np.full(tlo.shape[0], -1, dtype=np.int64)
    qi = np.empty(max(16, 4 * m), dtype=np.int64)
    ti = np.empty(max(16, 4 * m), dtype=np.int64)
    k = 0
    for q in range(m):
        first = k
        ax, ay, bx, by = qlo[q, 0], qlo[q, 1], qhi[q, 0], qhi[q, 1]
        i0, i1 = _cell(ax, x0, hx, nx), _cell(bx, x0, hx, nx)
        j0, j1 = _cell(ay, y0, hy, ny), _cell(by, y0, hy, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                c = j * nx + i
                for s in range(start[c], start[c + 1]):
                    t = items[s]
                    if stamp[t] == q:
                        continue
                    stamp[t] = q
                    # GEOS's envelope test, on the same numbers.
                    if ax <= thi[t, 0] and bx >= tlo[t, 0] and ay <= thi[t, 1] and by >= tlo[t, 1]:
                        qi, ti = _push(qi, ti, k, q, t)
                        k += 1
        _sort_run(ti, first, k)
    return qi[:k].copy(), ti[:k].copy()


@njit(cache=True)
def _query_near(
    start: IntArray,
    items: IntArray,
    tlo: FloatArray,
    thi: FloatArray,
    x0: float,
    y0: float,
    hx: float,
    hy: float,
    nx: int,
    ny: int,
    a: FloatArray,
    b: FloatArray,
    pad: float,
) -> tuple[IntArray, IntArray]:
    """Return :func:`_query`'s pairs for segments ``a b`` grown by ``pad``, near them.

    Only the cells within ``pad`` of each segment (and some slack) are visited.  Every
    item within ``pad`` of a segment has a point in such a cell, so the pairs left out
    are all farther than ``pad``.  Per row of cells, the segment's stretch within
    ``pad`` of the row gives the columns: a long diagonal segment walks a band of
    cells, not its whole box.
    """
    m = a.shape[0]
    stamp = np.full(tlo.shape[0], -1, dtype=np.int64)
    qi = np.empty(max(16, 4 * m), dtype=np.int64)
    ti = np.empty(max(16, 4 * m), dtype=np.int64)
    k = 0
    for q in range(m):
        first = k
        ax, ay, bx, by = a[q, 0], a[q, 1], b[q, 0], b[q, 1]
        lx, ly = min(ax, bx) - pad, min(ay, by) - pad
        ux, uy = max(ax, bx) + pad, max(ay, by) + pad
        # Slack far above the rounding of the arithmetic below.
        slack = pad + 1e-9 * (1.0 + abs(lx) + abs(ly) + abs(ux) + abs(uy))
        j0, j1 = _cell(ly, y0, hy, ny), _cell(uy, y0, hy, ny)
        for j in range(j0, j1 + 1):
            # The row's band (the edge rows reach to infinity, as _cell clamps), then
            # the segment's abscissae where it comes within the pad of it.
            r0 = -math.inf if j == 0 else y0 + j * hy
            r1 = math.inf if j == ny - 1 else y0 + (j + 1) * hy
            if ay == by:
                sx0, sx1 = min(ax, bx), max(ax, bx)
            else:
                t0 = (r0 - slack - ay) / (by - ay)
                t1 = (r1 + slack - ay) / (by - ay)
                t0, t1 = min(max(t0, 0.0), 1.0), min(max(t1, 0.0), 1.0)
                xa, xb = ax + t0 * (bx - ax), ax + t1 * (bx - ax)
                sx0, sx1 = min(xa, xb), max(xa, xb)
            i0 = _cell(max(sx0 - slack, lx), x0, hx, nx)
            i1 = _cell(min(sx1 + slack, ux), x0, hx, nx)
            for i in range(i0, i1 + 1):
                c = j * nx + i
                for s in range(start[c], start[c + 1]):
                    t = items[s]
                    if stamp[t] == q:
                        continue
                    stamp[t] = q
                    if lx <= thi[t, 0] and ux >= tlo[t, 0] and ly <= thi[t, 1] and uy >= tlo[t, 1]:
                        qi, ti = _push(qi, ti, k, q, t)
                        k += 1
        _sort_run(ti, first, k)
    return qi[:k].copy(), ti[:k].copy()


@dataclass(frozen=True)
class BoxGrid:
    """Axis-aligned boxes ``lo[t] .. hi[t]`` binned into a uniform grid.

    Build it with :meth:`build`; :meth:`query` gives the pairs an STRtree envelope
    query of the same boxes gives.
    """

    lo: FloatArray
    hi: FloatArray
    x0: float
    y0: float
    hx: float
    hy: float
    nx: int
    ny: int
    start: IntArray
    items: IntArray

    @classmethod
    def build(cls, lo: FloatArray, hi: FloatArray) -> BoxGrid:
        """Bin boxes into a grid of about one cell per box.

        Parameters
        ----------
        lo, hi : (n, 2) ndarray of float
            Lower and upper corners (a point is a box with ``lo == hi``).

        Returns
        -------
        BoxGrid

        Examples
        --------
        >>> g = BoxGrid.build(np.array([[0., 0.], [5., 5.]]), np.array([[1., 1.], [6., 6.]]))
        >>> [v.tolist() for v in g.query(np.array([[0.5, 0.5]]), np.array([[5., 5.]]))]
        [[0, 0], [0, 1]]
        """
        lo = np.ascontiguousarray(lo, dtype=float).reshape(-1, 2)
        hi = np.ascontiguousarray(hi, dtype=float).reshape(-1, 2)
        n = len(lo)
        x0 = y0 = 0.0
        wx = wy = 0.0
        if n:
            x0, y0 = float(lo[:, 0].min()), float(lo[:, 1].min())
            wx = float(hi[:, 0].max()) - x0
            wy = float(hi[:, 1].max()) - y0
        nx, ny = _shape(n, wx, wy)
        while True:
            # A width that is zero, or does not fit in a float, gets one column (any
            # positive cell size then maps every coordinate to it).
            hx = wx / nx if nx > 1 else 1.0
            hy = wy / ny if ny > 1 else 1.0
            if not (0.0 < hx < math.inf and 0.0 < hy < math.inf):
                nx, ny, hx, hy = 1, 1, 1.0, 1.0
            if nx * ny == 1 or _entries(lo, hi, x0, y0, hx, hy, nx, ny) <= (
                _ENTRIES_PER_ITEM * n + 64
            ):
                break
            nx, ny = max(1, nx // 2), max(1, ny // 2)
        start, items = _bin(lo, hi, x0, y0, hx, hy, nx, ny)
        return cls(lo, hi, x0, y0, hx, hy, nx, ny, start, items)

    def query_near(self, a: FloatArray, b: FloatArray, pad: float) -> tuple[IntArray, IntArray]:
        """Return :meth:`query`'s pairs for segments' boxes grown by ``pad``, near them.

        Only items that may lie within ``pad`` of the segment: a subset of those pairs,
        sorted the same way.  The ones left out are boxes in cells farther than ``pad``
        from the segment (a long diagonal segment's box holds many), for callers that
        measure the distance of every pair anyway.

        Parameters
        ----------
        a, b : (m, 2) ndarray of float
            Query segments.
        pad : float

        Returns
        -------
        query, item : (k,) ndarray of int
        """
        out: tuple[IntArray, IntArray] = _query_near(
            self.start, self.items, self.lo, self.hi, self.x0, self.y0, self.hx, self.hy,
            self.nx, self.ny, np.ascontiguousarray(a, dtype=float),
            np.ascontiguousarray(b, dtype=float), float(pad),
        )  # fmt: skip
        return out

    def query(self, qlo: FloatArray, qhi: FloatArray) -> tuple[IntArray, IntArray]:
        """Return every pair ``(query, item)`` whose boxes meet, boundaries included.

        Parameters
        ----------
        qlo, qhi : (m, 2) ndarray of float
            Query boxes.

        Returns
        -------
        query, item : (k,) ndarray of int
            Each pair once, sorted by query, then item.
        """
        out: tuple[IntArray, IntArray] = _query(
            self.start,
            self.items,
            self.lo,
            self.hi,
            self.x0,
            self.y0,
            self.hx,
            self.hy,
            self.nx,
            self.ny,
            np.ascontiguousarray(qlo, dtype=float),
            np.ascontiguousarray(qhi, dtype=float),
        )
        return out


def _shape(n: int, wx: float, wy: float) -> tuple[int, int]:
    """Columns and rows for about ``n`` cells over a ``wx`` by ``wy`` extent."""
    cells = max(1, min(n, _MAX_CELLS))
    if not (math.isfinite(wx) and math.isfinite(wy)) or cells == 1:
        return 1, 1
    if wx <= 0.0 and wy <= 0.0:
        return 1, 1
    if wy <= 0.0 or wx / cells > wy:
        return cells, 1
    if wx <= 0.0 or wy / cells > wx:
        return 1, cells
    nx = max(1, min(cells, round(math.sqrt(cells * wx / wy))))
    return nx, max(1, cells // nx)


@njit(cache=True)
def _points_within(
    qa: FloatArray,
    qb: FloatArray,
    pts: FloatArray,
    qi: IntArray,
    ti: IntArray,
    distance: float,
    slack: float,
) -> Any:
    out = np.empty(qi.shape[0], dtype=np.int8)
    for k in range(qi.shape[0]):
        q, t = qi[k], ti[k]
        ax, ay, bx, by = qa[q, 0], qa[q, 1], qb[q, 0], qb[q, 1]
        px, py = pts[t, 0], pts[t, 1]
        dx, dy = bx - ax, by - ay
        ll = dx * dx + dy * dy
        # Degenerate and tiny query segments (and anything not finite): GEOS decides.
        if not (ll >= _TINY_SQUARED and ll < math.inf):
            out[k] = 2
            continue
        s = ((px - ax) * dx + (py - ay) * dy) / ll
        s = min(1.0, max(0.0, s))
        d = math.hypot(ax + s * dx - px, ay + s * dy - py)
        # A NaN distance fails both tests: 2.
        out[k] = 1 if d <= distance - slack else 0 if d > distance + slack else 2
    return out


def points_within(
    qa: FloatArray,
    qb: FloatArray,
    pts: FloatArray,
    qi: IntArray,
    ti: IntArray,
    distance: float,
    slack: float,
) -> NDArray[np.int8]:
    """Screen (segment, point) pairs by distance: 1 within, 0 beyond, 2 too close to call.

    Parameters
    ----------
    qa, qb : (m, 2) ndarray of float
        Query segments ``qa[q] qb[q]``.
    pts : (n, 2) ndarray of float
    qi, ti : (k,) ndarray of int
        The pairs to screen.
    distance : float
        The bound (inclusive).
    slack : float
        More than the rounding error of a distance: pairs within ``slack`` of the
        bound get 2, and so do all pairs of degenerate or tiny query segments.

    Returns
    -------
    (k,) ndarray of int8

    Examples
    --------
    >>> a = np.array([[0., 0.]]); b = np.array([[1., 0.]])
    >>> p = np.array([[0.5, 1.], [0.5, 3.], [0.5, 2.]])
    >>> points_within(a, b, p, np.zeros(3, int), np.arange(3), 2.0, 1e-9).tolist()
    [1, 0, 2]
    """
    out: NDArray[np.int8] = _points_within(
        np.ascontiguousarray(qa, dtype=float),
        np.ascontiguousarray(qb, dtype=float),
        np.ascontiguousarray(pts, dtype=float),
        np.ascontiguousarray(qi, dtype=np.int64),
        np.ascontiguousarray(ti, dtype=np.int64),
        float(distance),
        float(slack),
    )
    return out


#: Relative size under which an orientation is too near zero for its sign to be trusted
#: (the crossing test below must agree with numpy's), and the products near underflow.
_SIGN_OF_MAGNITUDE = 1e-12
_TINY_PRODUCT = 1e-280


@njit(cache=True)
def _np_point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    # :func:`nipath.geometry.point_segment_distance`, operation for operation.
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / (dd if dd > 0 else 1.0)
    t = t if math.isnan(t) else min(max(t, 0.0), 1.0)  # np.clip keeps NaN
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


@njit(cache=True)
def _nan_min(u: float, v: float) -> float:
    # ``np.minimum``: NaN wins.
    if math.isnan(u) or math.isnan(v):
        return math.nan
    return min(u, v)


@njit(cache=True)
def _sure_sign(u: float, v: float, w: float, z: float) -> bool:
    """Whether ``u * v - w * z`` is far enough from zero for its sign to be exact."""
    o = u * v - w * z
    return abs(o) > _SIGN_OF_MAGNITUDE * (abs(u * v) + abs(w * z))


@njit(cache=True)
def _segment_pairs(
    qa: FloatArray,
    qb: FloatArray,
    ta: FloatArray,
    tb: FloatArray,
    qi: IntArray,
    ti: IntArray,
    bound: FloatArray,
    slack: float,
) -> Any:
    out = np.empty(qi.shape[0], dtype=np.int8)
    for k in range(qi.shape[0]):
        q, t = qi[k], ti[k]
        p0x, p0y, p1x, p1y = qa[q, 0], qa[q, 1], qb[q, 0], qb[q, 1]
        q0x, q0y, q1x, q1y = ta[t, 0], ta[t, 1], tb[t, 0], tb[t, 1]
        # :func:`nipath.geometry.segment_distance`, operation for operation; a crossing
        # whose orientations are too near zero to trust is left to numpy.
        dpx, dpy = p1x - p0x, p1y - p0y
        dqx, dqy = q1x - q0x, q1y - q0y
        o1 = dpx * (q0y - p0y) - dpy * (q0x - p0x)
        o2 = dpx * (q1y - p0y) - dpy * (q1x - p0x)
        o3 = dqx * (p0y - q0y) - dqy * (p0x - q0x)
        o4 = dqx * (p1y - q0y) - dqy * (p1x - q0x)
        sure = (
            _sure_sign(dpx, q0y - p0y, dpy, q0x - p0x)
            and _sure_sign(dpx, q1y - p0y, dpy, q1x - p0x)
            and _sure_sign(dqx, p0y - q0y, dqy, p0x - q0x)
            and _sure_sign(dqx, p1y - q0y, dqy, p1x - q0x)
            and abs(o1 * o2) > _TINY_PRODUCT
            and abs(o3 * o4) > _TINY_PRODUCT
        )
        ends = _nan_min(
            _nan_min(
                _np_point_segment(p0x, p0y, q0x, q0y, q1x, q1y),
                _np_point_segment(p1x, p1y, q0x, q0y, q1x, q1y),
            ),
            _nan_min(
                _np_point_segment(q0x, q0y, p0x, p0y, p1x, p1y),
                _np_point_segment(q1x, q1y, p0x, p0y, p1x, p1y),
            ),
        )
        d = 0.0 if (o1 * o2 < 0) and (o3 * o4 < 0) else ends
        b = bound[k]
        size = max(max(abs(p0x), abs(p0y)), max(abs(p1x), abs(p1y)))
        size = max(size, max(max(abs(q0x), abs(q0y)), max(abs(q1x), abs(q1y))))
        s = slack * (1.0 + size)
        if sure:
            # A NaN distance fails both tests: 2.
            out[k] = 1 if d <= b - s else 0 if d > b + s else 2
        else:
            # Crossing or not, the distance is at most the ends' (collinear segments
            # along each other are common: lanes, obstacle sides), so "within" holds.
            out[k] = 1 if ends <= b - s else 2
    return out


@njit(cache=True)
def _point_pairs(
    qa: FloatArray,
    qb: FloatArray,
    pts: FloatArray,
    qi: IntArray,
    ti: IntArray,
    bound: FloatArray,
    slack: float,
) -> Any:
    out = np.empty(qi.shape[0], dtype=np.int8)
    for k in range(qi.shape[0]):
        q, t = qi[k], ti[k]
        px, py, ax, ay, bx, by = pts[t, 0], pts[t, 1], qa[q, 0], qa[q, 1], qb[q, 0], qb[q, 1]
        d = _np_point_segment(px, py, ax, ay, bx, by)
        b = bound[k]
        size = max(max(abs(px), abs(py)), max(max(abs(ax), abs(ay)), max(abs(bx), abs(by))))
        s = slack * (1.0 + size)
        out[k] = 1 if d <= b - s else 0 if d > b + s else 2
    return out


def screen_pairs(
    qa: FloatArray,
    qb: FloatArray,
    ta: FloatArray,
    tb: FloatArray | None,
    qi: IntArray,
    ti: IntArray,
    bound: FloatArray,
    slack: float,
) -> NDArray[np.int8]:
    """Screen pairs against per-pair bounds on numpy's distances: 1 within, 0 beyond, 2 unsure.

    The distances are those of :func:`nipath.geometry.segment_distance` (``tb`` given:
    segments ``ta[t] tb[t]``) or :func:`nipath.geometry.point_segment_distance`
    (``tb`` None: points ``ta[t]``), computed the same way; pairs within ``slack`` of
    their bound, and segment pairs whose crossing test is too near a tie, get 2, for
    numpy to decide.  (The arithmetic is numpy's, so the distances should be its to the
    bit; the slack only makes the answer independent of that.)

    Parameters
    ----------
    qa, qb : (m, 2) ndarray of float
        Query segments.
    ta : (n, 2) ndarray of float
    tb : (n, 2) ndarray of float or None
    qi, ti : (k,) ndarray of int
        The pairs.
    bound : (k,) ndarray of float
        Each pair's bound (inclusive).
    slack : float
        Relative: a pair's slack is ``slack * (1 + its largest coordinate)``, more than
        the rounding error of its distance.

    Returns
    -------
    (k,) ndarray of int8

    Examples
    --------
    >>> a = np.array([[0., 0.]]); b = np.array([[1., 0.]])
    >>> c = np.array([[0., 1.], [0., 3.]]); d = np.array([[1., 1.], [1., 3.]])
    >>> pair = np.zeros(2, int), np.arange(2)
    >>> screen_pairs(a, b, c, d, *pair, np.array([2., 2.]), 1e-9).tolist()
    [1, 0]
    >>> screen_pairs(a, b, c, None, *pair, np.array([1., 2.]), 1e-9).tolist()
    [2, 0]
    """
    qa = np.ascontiguousarray(qa, dtype=float)
    qb = np.ascontiguousarray(qb, dtype=float)
    ta = np.ascontiguousarray(ta, dtype=float)
    qi = np.ascontiguousarray(qi, dtype=np.int64)
    ti = np.ascontiguousarray(ti, dtype=np.int64)
    bound = np.ascontiguousarray(bound, dtype=float)
    if tb is None:
        out: NDArray[np.int8] = _point_pairs(qa, qb, ta, qi, ti, bound, float(slack))
    else:
        tb = np.ascontiguousarray(tb, dtype=float)
        out = _segment_pairs(qa, qb, ta, tb, qi, ti, bound, float(slack))
    return out


@njit(cache=True)
def _split_quadratics(sub: FloatArray, parts: int) -> Any:
    k = sub.shape[0]
    out = np.empty((k * parts, 3, 2), dtype=np.float64)
    for r in range(k):
        for j in range(parts):
            # numpy's ``j / parts`` and ``(j + 1) / parts`` on float ``j``.
            fj = float(j)
            u0 = fj / parts
            u1 = (fj + 1.0) / parts
            row = r * parts + j
            for e, (u, v) in enumerate(((u0, u0), (u0, u1), (u1, u1))):
                # The polar form, operation for operation as ``collision._blossom``:
                # ((1-u)(1-v) c0 + ((1-u) v + u (1-v)) c1) + u v c2, no reassociation.
                w0 = (1.0 - u) * (1.0 - v)
                w1 = (1.0 - u) * v + u * (1.0 - v)
                w2 = u * v
                for x in range(2):
                    out[row, e, x] = w0 * sub[r, 0, x] + w1 * sub[r, 1, x] + w2 * sub[r, 2, x]
    return out


@njit(cache=True)
def cut_quadratics(
    quads: FloatArray,
    line: BoolArray,
    steps: IntArray,
    first: IntArray,
    err_of: FloatArray,
    edge_of: IntArray,
) -> tuple[Coords, Coords, FloatArray, IntArray, FloatArray, FloatArray, FloatArray]:
    """Cut pieces into sample segments, for :func:`nipath.collision.sample_smoothed`.

    Piece ``p`` (control points ``quads[p]``, a line's middle one its midpoint) gives
    ``steps[p]`` samples from index ``first[p]``, at the parameters of
    ``numpy.linspace(0, 1, n + 1)`` (``k * (1 / n)``, the last exactly 1), evaluated
    as ``s s q0 + 2 s t q1 + t t q2`` in that order (plain IEEE operations, no fused
    multiply-adds): the bits of the array version this replaced.  A line's sample is
    its own two points.  Every sample carries its piece's chord error ``err_of[p]``
    and control points, and the reference edge it follows: ``edge_of[p, 0]`` for a
    line and an arc's first half, ``edge_of[p, 1]`` for the rest.

    Returns
    -------
    a, b : (k, 2) ndarray of float
        Sample segment ends.
    err : (k,) ndarray of float
    edge : (k,) ndarray of int
    piece : (k, 3, 2) ndarray of float
    t0, t1 : (k,) ndarray of float
        Parameter range of each sample on its piece.
    """
    total = first[-1] + steps[-1] if steps.shape[0] else 0
    a = np.empty((total, 2))
    b = np.empty((total, 2))
    errs = np.empty(total)
    edge = np.empty(total, dtype=np.int64)
    c = np.empty((total, 3, 2))
    t0 = np.empty(total)
    t1 = np.empty(total)
    for p in range(steps.shape[0]):
        n = steps[p]
        step = 1.0 / float(n)
        for j in range(n):
            k = first[p] + j
            u = float(j) * step
            v = 1.0 if j + 1 == n else float(j + 1) * step
            t0[k], t1[k] = u, v
            errs[k] = err_of[p]
            edge[k] = edge_of[p, 0] if line[p] or j < n // 2 else edge_of[p, 1]
            for d in range(2):
                q0, q1, q2 = quads[p, 0, d], quads[p, 1, d], quads[p, 2, d]
                c[k, 0, d], c[k, 1, d], c[k, 2, d] = q0, q1, q2
                if line[p]:
                    a[k, d], b[k, d] = q0, q2
                    continue
                s = 1.0 - u
                a[k, d] = s * s * q0 + 2.0 * s * u * q1 + u * u * q2
                s = 1.0 - v
                b[k, d] = s * s * q0 + 2.0 * s * v * q1 + v * v * q2
    return a, b, errs, edge, c, t0, t1


@njit(cache=True)
def _as_quadratics(
    points: Coords, line: BoolArray, chord_error: float, midpoint: bool
) -> tuple[FloatArray, IntArray, IntArray, FloatArray]:
    n = line.shape[0]
    quads = np.empty((n, 3, 2))
    steps = np.empty(n, dtype=np.int64)
    first = np.empty(n, dtype=np.int64)
    err = np.empty(n)
    at = 0
    total = 0
    for p in range(n):
        for d in range(2):
            if line[p]:
                e0, e1 = points[at, d], points[at + 1, d]
                quads[p, 0, d] = e0
                quads[p, 1, d] = (e0 + e1) / 2.0 if midpoint else e1
                quads[p, 2, d] = e1
            else:
                for r in range(3):
                    quads[p, r, d] = points[at + r, d]
        at += 2 if line[p] else 3
        first[p] = total
        if line[p]:
            steps[p] = 1
            err[p] = 0.0
        else:
            # numpy's ``q0 - 2.0 * q1 + q2``, ``hypot`` (the C library's) and
            # ``maximum(2, ceil(sqrt(size / 4.0 / e)))``, evened up.
            bx = quads[p, 0, 0] - 2.0 * quads[p, 1, 0] + quads[p, 2, 0]
            by = quads[p, 0, 1] - 2.0 * quads[p, 1, 1] + quads[p, 2, 1]
            size = math.hypot(bx, by)
            m = int(max(2.0, np.ceil(np.sqrt(size / 4.0 / chord_error))))
            m += m % 2
            steps[p] = m
            nf = float(m)
            err[p] = size / (4.0 * nf * nf)
        total += steps[p]
    return quads, steps, first, err


def pieces_as_quadratics(
    points: Coords, line: BoolArray, chord_error: float, *, midpoint: bool
) -> tuple[FloatArray, IntArray, IntArray, FloatArray]:
    """Every piece of a path as a quadratic, with its sampling steps and chord error.

    The arithmetic of :func:`nipath.pieces.steps_for` and
    :func:`~nipath.geometry.quad_chord_error`, element by element (plain IEEE
    operations in numpy's order, the C library's ``hypot``), in one compiled call
    where the array version made a dozen numpy calls per path.

    Parameters
    ----------
    points : (m, 2) ndarray of float
        The pieces' points, one piece after another (2 for a line, 3 for an arc).
    line : (n,) ndarray of bool
        Which pieces are lines.
    chord_error : float
    midpoint : bool
        A line's middle control point is the midpoint of its ends (else its end).

    Returns
    -------
    quads : (n, 3, 2) ndarray of float
    steps : (n,) ndarray of int
        The even number of steps, at least 2, of each arc; 1 for a line.
    first : (n,) ndarray of int
        Index of each piece's first step among all steps.
    err : (n,) ndarray of float
        Chord error of each piece's steps (0 for a line).

    Examples
    --------
    >>> pts = np.array([[0., 0.], [1., 0.], [0., 0.], [1., 1.], [2., 0.]])
    >>> q, steps, first, err = pieces_as_quadratics(
    ...     pts, np.array([True, False]), 0.01, midpoint=True)
    >>> q[0].tolist(), steps.tolist(), first.tolist()
    ([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]], [1, 8], [0, 1])
    """
    out: tuple[FloatArray, IntArray, IntArray, FloatArray] = _as_quadratics(
        np.ascontiguousarray(points, dtype=float),
        np.ascontiguousarray(line, dtype=np.bool_),
        float(chord_error),
        bool(midpoint),
    )
    return out


@njit(cache=True)
def _sample(quads: FloatArray, line: BoolArray, steps: IntArray, first: IntArray) -> Coords:
    n = steps.shape[0]
    total = first[n - 1] + steps[n - 1]
    out = np.empty((total + 1, 2))
    out[0, 0], out[0, 1] = quads[0, 0, 0], quads[0, 0, 1]
    for p in range(n):
        for j in range(steps[p]):
            k = first[p] + j + 1
            if line[p]:
                out[k, 0], out[k, 1] = quads[p, 2, 0], quads[p, 2, 1]
                continue
            # numpy's ``k / n`` on integers, then ``s s q0 + 2 s t q1 + t t q2``.
            t = float(j + 1) / float(steps[p])
            s = 1.0 - t
            for d in range(2):
                out[k, d] = (
                    s * s * quads[p, 0, d] + 2.0 * s * t * quads[p, 1, d] + t * t * quads[p, 2, d]
                )
    return out


def sample_quadratics(
    quads: FloatArray, line: BoolArray, steps: IntArray, first: IntArray
) -> Coords:
    """Sample pieces at ``steps`` equal parameter steps, for :func:`nipath.pieces.sample_path`.

    The first piece's start, then piece by piece the points at ``k / n``,
    ``k = 1 .. n``, as ``s s q0 + 2 s t q1 + t t q2`` in that order (plain IEEE
    operations, no fused multiply-adds: the bits of the array version this
    replaced); a line's one sample is its end.

    Parameters
    ----------
    quads : (n, 3, 2) ndarray of float
    line : (n,) ndarray of bool
    steps, first : (n,) ndarray of int
        As :func:`pieces_as_quadratics` gives them (``n >= 1``).

    Returns
    -------
    (sum(steps) + 1, 2) ndarray of float

    Examples
    --------
    >>> q = np.array([[[0., 0.], [1., 1.], [2., 0.]]])
    >>> one = np.ones(1, dtype=np.int64)
    >>> sample_quadratics(q, np.array([False]), 2 * one, 0 * one).tolist()
    [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]
    """
    out: Coords = _sample(
        np.ascontiguousarray(quads, dtype=float),
        np.ascontiguousarray(line, dtype=np.bool_),
        np.ascontiguousarray(steps, dtype=np.int64),
        np.ascontiguousarray(first, dtype=np.int64),
    )
    return out


def split_quadratics(sub: FloatArray, parts: int) -> FloatArray:
    """Split quadratic arcs into equal-parameter pieces, as numpy's polar form does.

    Every arc ``sub[r]`` (control points, (3, 2)) gives ``parts`` arcs, pieces
    ``j / parts .. (j + 1) / parts``, with the arithmetic of the checker's numpy
    ``_split`` operation for operation (plain IEEE products and sums in the same
    order, no fused multiply-adds), so the numbers are the same to the bit.

    Parameters
    ----------
    sub : (k, 3, 2) ndarray of float
    parts : int

    Returns
    -------
    (k * parts, 3, 2) ndarray of float

    Examples
    --------
    >>> arc = np.array([[[0., 0.], [1., 2.], [2., 0.]]])
    >>> split_quadratics(arc, 2)[:, [0, 2]].tolist()
    [[[0.0, 0.0], [1.0, 1.0]], [[1.0, 1.0], [2.0, 0.0]]]
    """
    out: FloatArray = _split_quadratics(np.ascontiguousarray(sub, dtype=float), int(parts))
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel here, so no request pays for it.

    Examples
    --------
    >>> warm_up()
    """
    scalar_hypot(3.0, 4.0)
    a = np.array([[0.0, 0.0], [1.0, 1.0]])
    b = np.array([[1.0, 0.0], [2.0, 1.0]])
    q, t = BoxGrid.build(a, b).query(a - 0.5, b + 0.5)
    BoxGrid.build(a, b).query_near(a, b, 0.5)
    points_within(a, b, a, q, t, 0.5, 1e-9)
    bound = np.full(len(q), 0.5)
    screen_pairs(a, b, a, b, q, t, bound, 1e-9)
    screen_pairs(a, b, a, None, q, t, bound, 1e-9)
    split_quadratics(np.array([[[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]]), 2)
    quad = np.array([[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]], [[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]]])
    one = np.ones(2, dtype=np.int64)
    cut_quadratics(quad, np.array([True, False]), 2 * one, np.array([0, 2]), np.zeros(2),
                   np.zeros((2, 2), dtype=np.int64))  # fmt: skip
    for midpoint in (True, False):
        quads, steps, first, _ = pieces_as_quadratics(
            np.concatenate([a, quad[1]]), np.array([True, False]), 0.1, midpoint=midpoint
        )
        sample_quadratics(quads, np.array([True, False]), steps, first)
