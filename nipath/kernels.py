"""Compiled kernels: exact segment visibility against polygon edges, over a uniform grid.

Why compiled: the visibility graph and the lanes' updates ask "does segment ``uv`` meet
the interior of an obstacle" hundreds of thousands of times.  Vectorised numpy must
test every segment against every edge of every obstacle whose bounding box it meets;
here each segment walks only the grid cells it passes through, stops at the first
proper crossing, and the cells hold only the edges that pass through them.  numba
compiles the loops (``cache=True``: once per machine, not per process); the service
warms them up when a worker starts (:func:`warm_up`).

The test is the same as :func:`nipath.visibility._blocked`'s: a segment is blocked if
it properly crosses an edge (beyond the linear tolerance); otherwise it meets the
boundary only at vertices lying on it and along edges it runs on, so it is cut at those
vertices and is blocked iff the midpoint of some piece lies inside the material,
farther than the tolerance from its boundary.  Rings are oriented with the material on
the left, and inside-ness is the even-odd rule over all rings (merged obstacles never
overlap, so the union's interior is exactly that).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from nipath._types import BoolArray, Coords, FloatArray, IntArray

__all__ = ["EdgeGrid", "warm_up"]

#: Grid cells per edge, on average: more cells, shorter walks, more memory.
_CELLS_PER_EDGE = 2.0
#: Most points a segment may be cut into at vertices lying on it.
_MAX_CUTS = 64


@njit(cache=True)
def _cell(x: float, lo: float, h: float, n: int) -> int:
    i = math.floor((x - lo) / h)
    if i < 0:
        return 0
    if i >= n:
        return n - 1
    return i


@njit(cache=True)
def _walk(
    px: float,
    py: float,
    qx: float,
    qy: float,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    pad: float,
    out: IntArray,
) -> int:
    """Write into ``out`` the cells within ``pad`` of segment pq (with repeats); count."""
    n = 0
    length = math.hypot(qx - px, qy - py)
    steps = int(length / (0.25 * h)) + 1
    for s in range(steps + 1):
        t = s / steps
        x = px + t * (qx - px)
        y = py + t * (qy - py)
        i0, i1 = _cell(x - pad, x0, h, nx), _cell(x + pad, x0, h, nx)
        j0, j1 = _cell(y - pad, y0, h, ny), _cell(y + pad, y0, h, ny)
        # A step of a quarter cell moves at most into a neighbour; widening by one cell
        # on each side covers the corner a diagonal step could cut.
        if s > 0:
            i0 = max(i0 - 1, 0)
            i1 = min(i1 + 1, nx - 1)
            j0 = max(j0 - 1, 0)
            j1 = min(j1 + 1, ny - 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                if n < out.shape[0]:
                    out[n] = j * nx + i
                n += 1
    return n


@njit(cache=True)
def _build(
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    pad: float,
) -> tuple[IntArray, IntArray]:
    """CSR lists of the edges passing within ``pad`` of each cell."""
    m = ax.shape[0]
    ncell = nx * ny
    stamp = np.full(ncell, -1, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    buf = np.empty(4096, dtype=np.int64)
    for e in range(m):
        k = _walk(ax[e], ay[e], bx[e], by[e], x0, y0, h, nx, ny, pad, buf)
        if k > buf.shape[0]:
            buf = np.empty(2 * k, dtype=np.int64)
            k = _walk(ax[e], ay[e], bx[e], by[e], x0, y0, h, nx, ny, pad, buf)
        for q in range(k):
            c = buf[q]
            if stamp[c] != e:
                stamp[c] = e
                count[c + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    stamp[:] = -1
    for e in range(m):
        k = _walk(ax[e], ay[e], bx[e], by[e], x0, y0, h, nx, ny, pad, buf)
        if k > buf.shape[0]:
            buf = np.empty(2 * k, dtype=np.int64)
            k = _walk(ax[e], ay[e], bx[e], by[e], x0, y0, h, nx, ny, pad, buf)
        for q in range(k):
            c = buf[q]
            if stamp[c] != e:
                stamp[c] = e
                items[fill[c]] = e
                fill[c] += 1
    return start, items


@njit(cache=True)
def _inside(
    px: float,
    py: float,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    start: IntArray,
    items: IntArray,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    tol: float,
    seen: IntArray,
    ticket: int,
) -> bool:
    """Whether the point lies in the material, farther than ``tol`` from every edge."""
    i = _cell(px, x0, h, nx)
    j = _cell(py, y0, h, ny)
    c = j * nx + i
    for q in range(start[c], start[c + 1]):
        e = items[q]
        dx, dy = bx[e] - ax[e], by[e] - ay[e]
        ll = dx * dx + dy * dy
        t = ((px - ax[e]) * dx + (py - ay[e]) * dy) / ll if ll > 0 else 0.0
        t = min(max(t, 0.0), 1.0)
        if math.hypot(px - ax[e] - t * dx, py - ay[e] - t * dy) <= tol:
            return False
    # Even-odd count of the edges crossing the ray from the point towards +x.
    odd = False
    for ii in range(i, nx):
        c = j * nx + ii
        for q in range(start[c], start[c + 1]):
            e = items[q]
            if seen[e] == ticket:
                continue
            seen[e] = ticket
            if (ay[e] > py) != (by[e] > py):
                xc = ax[e] + (py - ay[e]) * (bx[e] - ax[e]) / (by[e] - ay[e])
                if xc > px:
                    odd = not odd
    return odd


@njit(cache=True)
def _segment_blocked(
    px: float,
    py: float,
    qx: float,
    qy: float,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    start: IntArray,
    items: IntArray,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    tol: float,
    seen: IntArray,
    seen_ray: IntArray,
    tickets: IntArray,
    cuts: FloatArray,
) -> bool:
    """Whether segment pq meets the interior of the material (see the module docstring)."""
    dx, dy = qx - px, qy - py
    length = math.hypot(dx, dy)
    if length <= tol:
        return False
    tickets[0] += 1
    s = tickets[0]
    nxn, nyn = -dy / length, dx / length
    ncut = 0
    # Visit the cells the segment passes through in order (Amanatides & Woo), and stop
    # at the first proper crossing.  An edge within the tolerance of the segment is
    # filed in every cell within twice the tolerance of it, so the segment's own cells
    # are enough.
    i, j = _cell(px, x0, h, nx), _cell(py, y0, h, ny)
    i_end, j_end = _cell(qx, x0, h, nx), _cell(qy, y0, h, ny)
    step_i = 1 if dx > 0 else -1
    step_j = 1 if dy > 0 else -1
    if dx != 0.0:
        t_max_x = (x0 + (i + (1 if dx > 0 else 0)) * h - px) / dx
        t_delta_x = h / abs(dx)
    else:
        t_max_x, t_delta_x = math.inf, math.inf
    if dy != 0.0:
        t_max_y = (y0 + (j + (1 if dy > 0 else 0)) * h - py) / dy
        t_delta_y = h / abs(dy)
    else:
        t_max_y, t_delta_y = math.inf, math.inf
    for _ in range(nx + ny + 2):
        c = j * nx + i
        for r in range(start[c], start[c + 1]):
            e = items[r]
            if seen[e] == s:
                continue
            seen[e] = s
            oa = (ax[e] - px) * nxn + (ay[e] - py) * nyn
            ob = (bx[e] - px) * nxn + (by[e] - py) * nyn
            if (oa > tol and ob < -tol) or (oa < -tol and ob > tol):
                ex, ey = bx[e] - ax[e], by[e] - ay[e]
                el = math.hypot(ex, ey)
                mx, my = -ey / el, ex / el
                ou = (px - ax[e]) * mx + (py - ay[e]) * my
                ov = (qx - ax[e]) * mx + (qy - ay[e]) * my
                if (ou > tol and ov < -tol) or (ou < -tol and ov > tol):
                    return True
            if abs(oa) <= tol:
                ta = (ax[e] - px) * dx / length + (ay[e] - py) * dy / length
                if tol < ta < length - tol and ncut < _MAX_CUTS:
                    cuts[ncut] = ta / length
                    ncut += 1
        if i == i_end and j == j_end:
            break
        if t_max_x < t_max_y:
            if t_max_x > 1.0:
                break
            i += step_i
            t_max_x += t_delta_x
        else:
            if t_max_y > 1.0:
                break
            j += step_j
            t_max_y += t_delta_y
        if i < 0 or i >= nx or j < 0 or j >= ny:
            break
    cuts[ncut] = 0.0
    cuts[ncut + 1] = 1.0
    order = np.sort(cuts[: ncut + 2])
    for w in range(order.shape[0] - 1):
        if order[w + 1] - order[w] <= 0.0:
            continue
        t = 0.5 * (order[w] + order[w + 1])
        tickets[1] += 1
        if _inside(
            px + t * dx,
            py + t * dy,
            ax,
            ay,
            bx,
            by,
            start,
            items,
            x0,
            y0,
            h,
            nx,
            ny,
            tol,
            seen_ray,
            tickets[1],
        ):
            return True
    return False


@njit(cache=True)
def _blocked_many(
    ux: FloatArray,
    uy: FloatArray,
    vx: FloatArray,
    vy: FloatArray,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    start: IntArray,
    items: IntArray,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    tol: float,
) -> BoolArray:
    k = ux.shape[0]
    m = ax.shape[0]
    out = np.zeros(k, dtype=np.bool_)
    seen = np.full(m, -1, dtype=np.int64)
    seen_ray = np.full(m, -1, dtype=np.int64)
    tickets = np.zeros(2, dtype=np.int64)
    cuts = np.empty(_MAX_CUTS + 2, dtype=np.float64)
    for s in range(k):
        out[s] = _segment_blocked(
            ux[s],
            uy[s],
            vx[s],
            vy[s],
            ax,
            ay,
            bx,
            by,
            start,
            items,
            x0,
            y0,
            h,
            nx,
            ny,
            tol,
            seen,
            seen_ray,
            tickets,
            cuts,
        )
    return out


@njit(cache=True)
def _side(ux: float, uy: float, vx: float, vy: float, px: float, py: float, ld: float) -> float:
    return ((vx - ux) * (py - uy) - (vy - uy) * (px - ux)) / ld


@njit(cache=True)
def _tangent_at(
    ux: float,
    uy: float,
    vx: float,
    vy: float,
    px: float,
    py: float,
    qx: float,
    qy: float,
    ld: float,
    tol: float,
) -> bool:
    """Whether line uv leaves u's ring neighbours p and q on one (closed) side."""
    sp = _side(ux, uy, vx, vy, px, py, ld)
    sq = _side(ux, uy, vx, vy, qx, qy, ld)
    return not ((sp < -tol and sq > tol) or (sp > tol and sq < -tol))


class EdgeGrid:
    """Directed polygon edges (material on the left) in a uniform grid, for exact queries.

    Parameters
    ----------
    a, b : (m, 2) ndarray of float
        Edge endpoints; every ring closed, material on the left.
    tolerance : float
        The problem's linear tolerance.
    extent : tuple of four float
        ``(xmin, ymin, xmax, ymax)`` where queries happen; edges outside are kept in
        the border cells.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> g = EdgeGrid(sq, np.roll(sq, -1, axis=0), 1e-9, (-5., -5., 5., 5.))
    >>> g.blocked(np.array([[-1., 1.], [-1., 3.], [0., 0.]]),
    ...           np.array([[3., 1.], [3., 3.], [2., 2.]])).tolist()
    [True, False, True]
    """

    def __init__(
        self, a: Coords, b: Coords, tolerance: float, extent: tuple[float, float, float, float]
    ) -> None:
        self.tolerance = tolerance
        self._ax, self._ay = np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1])
        self._bx, self._by = np.ascontiguousarray(b[:, 0]), np.ascontiguousarray(b[:, 1])
        x0, y0, x1, y1 = extent
        w, hgt = max(x1 - x0, tolerance), max(y1 - y0, tolerance)
        cells = max(1.0, _CELLS_PER_EDGE * max(len(a), 1))
        h = math.sqrt(w * hgt / cells)
        self._nx = max(1, min(2048, math.ceil(w / h)))
        self._ny = max(1, min(2048, math.ceil(hgt / h)))
        self._h = max(w / self._nx, hgt / self._ny)
        self._x0, self._y0 = x0, y0
        self._start, self._items = _build(
            self._ax, self._ay, self._bx, self._by,
            x0, y0, self._h, self._nx, self._ny, 2.0 * tolerance,
        )  # fmt: skip

    def cross_edges(
        self,
        u: Coords,
        u_prev: Coords,
        u_next: Coords,
        v: Coords,
        v_prev: Coords,
        v_next: Coords,
    ) -> tuple[IntArray, IntArray]:
        """Return every visible pair ``(i, j)`` of ``u[i]``, ``v[j]`` tangent at both ends.

        Parameters
        ----------
        u, u_prev, u_next, v, v_prev, v_next : (k, 2) ndarray of float
            Points and their ring neighbours (NaN for a point that is no corner).  Pass
            the same array as ``u`` and ``v`` for the pairs of one set (``i < j`` only).

        Returns
        -------
        i, j : (k,) ndarray of int
        """
        c = np.ascontiguousarray
        rest = (*_grid_args(self), u is v)
        return _cross_edges(c(u), c(u_prev), c(u_next), c(v), c(v_prev), c(v_next), *rest)

    def blocked(self, u: Coords, v: Coords) -> BoolArray:
        """Tell which segments ``u[k] v[k]`` meet the interior of the material.

        Parameters
        ----------
        u, v : (k, 2) ndarray of float

        Returns
        -------
        (k,) ndarray of bool
        """
        if len(u) == 0 or len(self._ax) == 0:
            return np.zeros(len(u), dtype=bool)
        return _blocked_many(
            np.ascontiguousarray(u[:, 0]), np.ascontiguousarray(u[:, 1]),
            np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]),
            self._ax, self._ay, self._bx, self._by, self._start, self._items,
            self._x0, self._y0, self._h, self._nx, self._ny, self.tolerance,
        )  # fmt: skip


@njit(cache=True)
def _cross_edges(
    pu: FloatArray,
    pu_prev: FloatArray,
    pu_next: FloatArray,
    pv: FloatArray,
    pv_prev: FloatArray,
    pv_next: FloatArray,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    start: IntArray,
    items: IntArray,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    tol: float,
    same: bool,
) -> tuple[IntArray, IntArray]:
    """Find every pair (u in pu, v in pv) tangent at both ends and visible.

    A NaN neighbour means the point is no corner (no tangency test); pairs closer than
    ``tol`` are left out.  With ``same`` (pu is pv) each pair is tried once, j > i.
    Tangency, visibility and the output share one loop, so no candidate array is built
    and memory stays linear in the points.
    """
    m = ax.shape[0]
    seen = np.full(m, -1, dtype=np.int64)
    seen_ray = np.full(m, -1, dtype=np.int64)
    tickets = np.zeros(2, dtype=np.int64)
    cuts = np.empty(_MAX_CUTS + 2, dtype=np.float64)
    cap = 1024
    oi = np.empty(cap, dtype=np.int64)
    oj = np.empty(cap, dtype=np.int64)
    k = 0
    for i in range(pu.shape[0]):
        ux, uy = pu[i, 0], pu[i, 1]
        u_corner = not math.isnan(pu_prev[i, 0])
        for j in range(i + 1 if same else 0, pv.shape[0]):
            vx, vy = pv[j, 0], pv[j, 1]
            ld = math.hypot(vx - ux, vy - uy)
            if ld <= tol:
                continue
            if u_corner and not _tangent_at(
                ux, uy, vx, vy, pu_prev[i, 0], pu_prev[i, 1], pu_next[i, 0], pu_next[i, 1], ld, tol
            ):
                continue
            if not math.isnan(pv_prev[j, 0]) and not _tangent_at(
                vx, vy, ux, uy, pv_prev[j, 0], pv_prev[j, 1], pv_next[j, 0], pv_next[j, 1], ld, tol
            ):
                continue
            if m and _segment_blocked(
                ux,
                uy,
                vx,
                vy,
                ax,
                ay,
                bx,
                by,
                start,
                items,
                x0,
                y0,
                h,
                nx,
                ny,
                tol,
                seen,
                seen_ray,
                tickets,
                cuts,
            ):
                continue
            if k == cap:
                cap *= 2
                oi2 = np.empty(cap, dtype=np.int64)
                oj2 = np.empty(cap, dtype=np.int64)
                oi2[:k] = oi[:k]
                oj2[:k] = oj[:k]
                oi, oj = oi2, oj2
            oi[k] = i
            oj[k] = j
            k += 1
    return oi[:k], oj[:k]


def _grid_args(g: EdgeGrid) -> tuple[Any, ...]:
    return (
        g._ax, g._ay, g._bx, g._by, g._start, g._items,
        g._x0, g._y0, g._h, g._nx, g._ny, g.tolerance,
    )  # fmt: skip


def warm_up() -> None:
    """Compile (or load from the cache) every kernel, so that no request pays for it.

    Examples
    --------
    >>> warm_up()
    """
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    grid = EdgeGrid(sq, np.roll(sq, -1, axis=0), 1e-9, (-1.0, -1.0, 2.0, 2.0))
    grid.blocked(np.array([[-0.5, 0.5]]), np.array([[1.5, 0.5]]))
    nan = np.full((1, 2), np.nan)
    prev, nxt = np.roll(sq, 1, axis=0), np.roll(sq, -1, axis=0)
    grid.cross_edges(sq, prev, nxt, sq, prev, nxt)
    grid.cross_edges(sq[:1] - 1.0, nan, nan, sq, np.roll(sq, 1, axis=0), np.roll(sq, -1, axis=0))


@njit(cache=True)
def _heap_push(keys: FloatArray, vals: IntArray, size: int, key: float, val: int) -> int:
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] < keys[i] or (keys[parent] == keys[i] and vals[parent] <= vals[i]):
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        vals[parent], vals[i] = vals[i], vals[parent]
        i = parent
    return size + 1


@njit(cache=True)
def _heap_pop(keys: FloatArray, vals: IntArray, size: int) -> int:
    size -= 1
    keys[0] = keys[size]
    vals[0] = vals[size]
    i = 0
    while True:
        left, right, best = 2 * i + 1, 2 * i + 2, i
        for c in (left, right):
            if c < size and (
                keys[c] < keys[best] or (keys[c] == keys[best] and vals[c] < vals[best])
            ):
                best = c
        if best == i:
            break
        keys[best], keys[i] = keys[i], keys[best]
        vals[best], vals[i] = vals[i], vals[best]
        i = best
    return size


@njit(cache=True)
def astar(
    indptr: IntArray,
    nbr: IntArray,
    eid: IntArray,
    weights: FloatArray,
    usable: BoolArray,
    xy: FloatArray,
    src: int,
    dst: int,
    lo_reserved: int,
    hi_reserved: int,
) -> IntArray:
    """Shortest path from ``src`` to ``dst`` by A* with the straight-line heuristic.

    Edges are the CSR rows ``indptr``/``nbr`` with edge ids ``eid`` (for ``usable``
    and ``weights``); nodes ``lo_reserved <= v < hi_reserved`` other than ``dst`` are
    never entered (other robots' endpoints).  Ties go to the smaller node index, so the
    result is deterministic.  Returns the nodes, or an empty array.
    """
    n = indptr.shape[0] - 1
    g = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    keys = np.empty(nbr.shape[0] + 1, dtype=np.float64)
    vals = np.empty(nbr.shape[0] + 1, dtype=np.int64)
    tx, ty = xy[dst, 0], xy[dst, 1]
    g[src] = 0.0
    size = _heap_push(keys, vals, 0, math.hypot(xy[src, 0] - tx, xy[src, 1] - ty), src)
    while size > 0:
        u = vals[0]
        size = _heap_pop(keys, vals, size)
        if done[u]:
            continue
        done[u] = True
        if u == dst:
            break
        for r in range(indptr[u], indptr[u + 1]):
            if not usable[eid[r]]:
                continue
            v = nbr[r]
            if done[v] or (lo_reserved <= v < hi_reserved and v != dst):
                continue
            nd = g[u] + weights[eid[r]]
            if nd < g[v]:
                g[v] = nd
                pred[v] = u
                h = math.hypot(xy[v, 0] - tx, xy[v, 1] - ty)
                size = _heap_push(keys, vals, size, nd + h, v)
    if not done[dst]:
        return np.zeros(0, dtype=np.int64)
    count = 1
    v = dst
    while v != src:
        v = pred[v]
        count += 1
    out = np.empty(count, dtype=np.int64)
    v = dst
    for k in range(count - 1, -1, -1):
        out[k] = v
        v = pred[v]
    return out
