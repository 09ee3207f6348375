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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nipath._types import FloatArray, IntArray

__all__ = ["BoxGrid", "points_within"]

#: The most cells a grid has, whatever the number of items.
_MAX_CELLS = 1 << 20
#: Cell entries allowed per item before the grid is made coarser: items whose boxes
#: cover many cells are listed in each, and this keeps the lists linear in the items.
_ENTRIES_PER_ITEM = 8
#: Below this squared length a query segment is left to GEOS (which treats segments of
#: subnormal length in ways of its own); far above the subnormal range.
_TINY_SQUARED = 1e-250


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
    """Every pair ``(query, item)`` whose boxes meet (inclusive), each once."""
    m = qlo.shape[0]
    stamp = np.full(tlo.shape[0], -1, dtype=np.int64)
    cap = max(16, 4 * m)
    qi = np.empty(cap, dtype=np.int64)
    ti = np.empty(cap, dtype=np.int64)
    k = 0
    for q in range(m):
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
                        if k == cap:
                            cap *= 2
                            grown_q = np.empty(cap, dtype=np.int64)
                            grown_t = np.empty(cap, dtype=np.int64)
                            grown_q[:k] = qi[:k]
                            grown_t[:k] = ti[:k]
                            qi, ti = grown_q, grown_t
                        qi[k] = q
                        ti[k] = t
                        k += 1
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

    def query(self, qlo: FloatArray, qhi: FloatArray) -> tuple[IntArray, IntArray]:
        """Return every pair ``(query, item)`` whose boxes meet, boundaries included.

        Parameters
        ----------
        qlo, qhi : (m, 2) ndarray of float
            Query boxes.

        Returns
        -------
        query, item : (k,) ndarray of int
            Each pair once, in no particular order.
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
