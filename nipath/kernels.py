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

Most of a big floor's pairs are hidden far behind obstacles, so the pair loop
(:func:`_cross_edges`) culls them first: each source floods the grid from its own cell
and skips the partners that the obstacle edges it has met certainly hide (a proper
crossing beyond the tolerance, with margins for rounding), and the flood stops where
everything is hidden.  Only pairs the exact test would reject are skipped, so the edges
are the same, and the work per source follows what it sees instead of the map.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nipath._types import BoolArray, Coords, FloatArray, IntArray

#: The screen's verdicts: 1 within, 0 beyond, 2 for an exact test.
Int8Array = NDArray[np.int8]
#: Vertical slabs (abscissae, CSR starts, edges from the lowest up), then horizontal.
Slabs = tuple[FloatArray, IntArray, IntArray, FloatArray, IntArray, IntArray]

__all__ = [
    "EdgeGrid",
    "chain_pairs",
    "extend_rows",
    "path_edges",
    "runs_within",
    "segments_within",
    "warm_up",
]

#: Grid cells per edge, on average: more cells, shorter walks, more memory.
_CELLS_PER_EDGE = 2.0
#: ... but never fewer cells than this.  A corridor's few edges lie in a small part of
#: the floor: in cells sized for their number over the whole floor, each cell it
#: touched held many of them, all tested by every sight line through that cell (a
#: lanes plan on 50 or 400 racks costs 4-8 % less; 4096 cells are 32 KB).
_MIN_CELLS = 4096.0
#: How near (times the tolerance) a node must lie to a segment's line to stop it.
_STOP_OF_TOL = 2.0**-10
#: Most points a segment may be cut into at vertices lying on it.
_MAX_CUTS = 64
#: Angular bins round a source in the occlusion cull of :func:`_cross_edges`: more
#: bins, narrower ones that a single edge can span far away, but more work per source.
_BINS = 1024
#: Side of the cull's flood cells, in grid cells.
_FLOOD = 2
#: From how many partners to try on a source's cull pays for its flood (random convex
#: floors: the flood costs a source about as much as trying 1000 partners).
_CULL_MIN_POINTS = 1000
#: The same for sources that are no corner (robots' endpoints, waypoints): with no
#: tangency test at the source, every partner tangent at its own end takes the exact
#: test, so the flood pays from fewer (the lanes' waypoints on aisles floors of 100 and
#: 200 racks: a third and a half less time; random floors of 50 lose 10 %).
_CULL_MIN_FREE = 350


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
    # Even-odd count of the edges crossing a ray from the point to the nearest side of
    # the grid (the border cells hold every edge beyond it): any ray gives the same
    # parity for a point this far from every edge, and the shortest walks the fewest
    # cells (towards +x always, it crossed the whole floor from its left side).
    right, left, up, down = nx - 1 - i, i, ny - 1 - j, j
    along_x = min(right, left) <= min(up, down)
    if along_x:
        di, dj = (1 if right <= left else -1), 0
        ps, pt = py, px  # the ray keeps y = py and runs along x
    else:
        di, dj = 0, (1 if up <= down else -1)
        ps, pt = px, py
    forward = di + dj > 0
    odd = False
    ii, jj = i, j
    while 0 <= ii < nx and 0 <= jj < ny:
        c = jj * nx + ii
        for q in range(start[c], start[c + 1]):
            e = items[q]
            if seen[e] == ticket:
                continue
            seen[e] = ticket
            # (s, t): the edge's coordinates across and along the ray.
            if along_x:
                as_, at, bs, bt = ay[e], ax[e], by[e], bx[e]
            else:
                as_, at, bs, bt = ax[e], ay[e], bx[e], by[e]
            if (as_ > ps) != (bs > ps):
                tc = at + (ps - as_) * (bt - at) / (bs - as_)
                if (tc > pt) if forward else (tc < pt):
                    odd = not odd
        ii += di
        jj += dj
    return odd


@njit(cache=True, inline="always")
def _clean_pass(
    px: float,
    py: float,
    nxn: float,
    nyn: float,
    rx: float,
    ry: float,
    sx: float,
    sy: float,
    tol: float,
) -> bool:
    """Whether a line (through p, unit normal n) passes a node with neighbours r, s cleanly.

    Each neighbour lies on the line (within a quarter of the tolerance) or clearly off
    it (beyond four tolerances), and those off it on one side: every line within
    rounding of this one then finds the node tangent too, so the two shorter pairs
    through it get the verdicts the long one would.  Slivers that merging leaves, with
    a neighbour near the tolerance, are not passed through.
    """
    a = (rx - px) * nxn + (ry - py) * nyn
    b = (sx - px) * nxn + (sy - py) * nyn
    lo, hi = 0.25 * tol, 4.0 * tol
    if lo < abs(a) < hi or lo < abs(b) < hi:
        return False
    return not ((a >= hi and b <= -hi) or (a <= -hi and b >= hi))


#: Slabs: at most this many distinct vertex abscissae (and at most this share of the
#: edges), and this many slab-edge incidences per edge, or that axis has no slabs and
#: the grid walk decides alone.
_SLAB_MAX = 4096
_SLAB_SHARE = 0.25
_SLAB_PER_EDGE = 64
#: How deep (times the tolerance) a segment may dip into a slab's bounding edge and
#: still count as inside its trapezoid: rounding at the corners it starts from.
_SLAB_DIP = 2.0**-10
#: How far (times the tolerance) it must pass from every other edge and vertex.
_SLAB_MARGIN = 4.0
#: Slabs a segment may cross only if it rises at most this much per unit along them.
_SLAB_STEEP = 1000.0
#: A segment tries the slabs when it crosses at most this many per grid cell it would
#: walk (plus a few): a slab costs a binary search, a cell its edges and, on a line of
#: corners, a cut and an inside test per vertex.
_SLAB_OF_CELLS = 4.0
#: A segment shorter than this many cells walks them: the walk is cheap, and most
#: pairs in a graph are blocked, which the slabs cannot tell (a blocked pair pays for
#: both).  At 6 cells every pair of a 50-rack floor tried the slabs first, and its
#: sight-line kernels took a fifth longer than with none; at 96 they take a tenth to a
#: quarter less than at 6 on floors of 50 to 400 racks and no more at 1600, where
#: sight lines down the aisles cross hundreds of cells (``bench/scale.py``).
_SLAB_MIN_CELLS = 96.0


def _build_slabs(ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray) -> Slabs:
    """Vertical and horizontal slabs of the edges (:func:`_axis_slabs` both ways)."""
    return (*_axis_slabs(ax, ay, bx, by), *_axis_slabs(ay, ax, by, bx))


def _axis_slabs(
    ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray
) -> tuple[FloatArray, IntArray, IntArray]:
    """Cut the plane at every vertex abscissa; list the edges crossing each slab by y.

    Returns ``(xs, start, edges)``: slab ``s`` is ``xs[s] <= x <= xs[s + 1]``, and
    ``edges[start[s]:start[s + 1]]`` are the non-vertical edges spanning it, from the
    lowest up (edges never cross, so the order holds across the slab).  Empty arrays
    when the map has too many distinct abscissae for slabs to pay.
    """
    none = (np.zeros(0), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64))
    if len(ax) == 0:
        return none
    # Every distinct abscissa, even a rounding apart (merging leaves such pairs): a
    # slab of no width costs a step, but an edge hidden inside a merged one is missed.
    xs = np.unique(np.concatenate([ax, bx]))
    # Slabs pay where many vertices share abscissae (racks in rows); where nearly all
    # differ (random floors) a sight line crosses about as many slabs as cells.
    if len(xs) - 1 > min(_SLAB_MAX, _SLAB_SHARE * len(ax)):
        return none
    lo = np.searchsorted(xs, np.minimum(ax, bx))
    hi = np.searchsorted(xs, np.maximum(ax, bx))
    live = np.flatnonzero(hi > lo)
    first = lo[live]
    last = hi[live]  # exclusive: the slabs first .. last - 1
    span = last - first
    total = int(span.sum())
    if total > _SLAB_PER_EDGE * len(ax):
        return none
    who = np.repeat(live, span)
    slab = np.repeat(first - np.cumsum(span) + span, span) + np.arange(total)
    mid = 0.5 * (xs[slab] + xs[slab + 1])
    t = (mid - ax[who]) / (bx[who] - ax[who])
    y = ay[who] + t * (by[who] - ay[who])
    order = np.lexsort((y, slab))
    count = np.bincount(slab, minlength=len(xs) - 1)
    start = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
    return xs, start, who[order].astype(np.int64)


@njit(cache=True, inline="always")
def _edge_y(
    e: int, x: float, ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray
) -> float:
    """Edge e's height at abscissa x (on its line; e is not vertical)."""
    return float(ay[e] + (x - ax[e]) * (by[e] - ay[e]) / (bx[e] - ax[e]))


@njit(cache=True)
def _slab_clear(
    px: float,
    py: float,
    qx: float,
    qy: float,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    slabs: Slabs,
    tol: float,
    most: float,
    strict: bool,
) -> bool:
    """Whether segment pq certainly lies in the closure of the free space (by slabs).

    In every slab it meets (vertical slabs, or horizontal ones for a steep segment),
    the segment stays between the same two consecutive edges, or along one, to
    :data:`_SLAB_DIP` tolerances, with an even number of edges below: in a free
    trapezoid's closure, so it meets no obstacle's interior.  False means "not known"
    (the segment meets material, passes too near an edge to tell, spans more than
    ``most`` slabs, or the map has no slabs): the grid walk decides then.

    ``strict`` (for walks with stop flags): the segment may touch the boundary only at
    its own ends, never run along it, so that no node lies on its open interior.
    """
    xs, xstart, xedge, ys, ystart, yedge = slabs
    # The way that crosses fewer slabs (a segment along an axis crosses none of the
    # other's).
    nx = _slab_span(xs, px, qx, abs(qy - py), tol)
    ny = _slab_span(ys, py, qy, abs(qx - px), tol)
    if nx <= ny:
        if nx > most:
            return False
        return _slab_clear_axis(px, py, qx, qy, ax, ay, bx, by, xs, xstart, xedge, tol, strict)
    if ny > most:
        return False
    return _slab_clear_axis(py, px, qy, qx, ay, ax, by, bx, ys, ystart, yedge, tol, strict)


@njit(cache=True, inline="always")
def _slab_span(xs: FloatArray, p: float, q: float, across: float, tol: float) -> float:
    """How many of the slabs ``xs`` the segment's run from p to q meets.

    Infinite if there are none, or if the segment runs almost along the slabs (its run
    ``across`` them more than :data:`_SLAB_STEEP` times the run along): its heights
    would be ill-conditioned.
    """
    if xs.shape[0] < 2 or abs(q - p) <= tol or abs(q - p) * _SLAB_STEEP < across:
        return math.inf
    lo, hi = min(p, q), max(p, q)
    s0 = max(int(np.searchsorted(xs, lo, side="right")) - 1, 0)
    s1 = min(int(np.searchsorted(xs, hi, side="left")) - 1, xs.shape[0] - 2)
    return float(s1 - s0 + 1)


@njit(cache=True)
def _slab_clear_axis(
    px: float,
    py: float,
    qx: float,
    qy: float,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    xs: FloatArray,
    sstart: IntArray,
    sedge: IntArray,
    tol: float,
    strict: bool,
) -> bool:
    """:func:`_slab_clear` over vertical slabs (pass y for x to use horizontal ones)."""
    ns = xs.shape[0] - 1
    if px > qx:
        px, py, qx, qy = qx, qy, px, py
    s0 = max(int(np.searchsorted(xs, px, side="right")) - 1, 0)
    s1 = min(int(np.searchsorted(xs, qx, side="left")) - 1, ns - 1)
    k_slope = (qy - py) / (qx - px)
    dip = _SLAB_DIP * tol
    margin = _SLAB_MARGIN * tol
    for s in range(s0, s1 + 1):
        a = max(xs[s], px)
        b = min(xs[s + 1], qx)
        if b <= a:
            continue
        xm = 0.5 * (a + b)
        ym = py + (xm - px) * k_slope
        lo_i, hi_i = sstart[s], sstart[s + 1]
        # Edges below the segment's midpoint in this slab: binary search (the edges
        # are in order from the lowest up, at every abscissa of the slab).
        left, right = lo_i, hi_i
        while left < right:
            mid = (left + right) // 2
            if _edge_y(sedge[mid], xm, ax, ay, bx, by) < ym:
                left = mid + 1
            else:
                right = mid
        ya = py + (a - px) * k_slope
        yb = py + (b - px) * k_slope
        # Where the slab ends at the segment's own end (a corner, on its edges) the
        # segment may touch them; elsewhere it must clear them by the margin, or the
        # walk decides (grazing corners and slivers, judged to the tolerance).
        # Along an edge: the same height as it at both ends and the middle, to the dip
        # (heights, not distances, which a steep edge would shrink): on the boundary,
        # which no obstacle's interior contains.
        on = -1
        for t in (left - 1, left):
            if lo_i <= t < hi_i and abs(ym - _edge_y(sedge[t], xm, ax, ay, bx, by)) <= dip:
                on = t
                break
        if on >= 0 and strict:
            return False
        if on >= 0:
            e = sedge[on]
            if abs(ya - _edge_y(e, a, ax, ay, bx, by)) > dip:
                return False
            if abs(yb - _edge_y(e, b, ax, ay, bx, by)) > dip:
                return False
            below, above = on - 1, on + 1
        else:
            if (left - lo_i) % 2 == 1:
                return False  # in the material (even-odd)
            below, above = left - 1, left
        # The edges below and above: on their side at both ends (to the dip), and at
        # the ends and the middle either touched (to the dip: through a corner on the
        # segment's line) or cleared by the margin.  Between the two (a corner or a
        # sliver a few tolerances off the line) the walk decides, to the tolerance.
        for t, sign in ((below, 1.0), (above, -1.0)):
            if not lo_i <= t < hi_i:
                continue
            e = sedge[t]
            ex, ey = bx[e] - ax[e], by[e] - ay[e]
            w = math.sqrt(ex * ex + ey * ey) / abs(ex)  # height per unit of distance
            for x, y in ((a, ya), (xm, ym), (b, yb)):
                rise = sign * (y - (ay[e] + (x - ax[e]) * ey / ex))
                if rise < -dip:
                    return False
                # Touching (the edge spans x, so its distance is at most the height)
                # or beyond the margin from its line: no need for the distance.
                if rise > margin * w:
                    continue
                d = 0.0 if rise <= dip else _point_segment(x, y, ax[e], ay[e], bx[e], by[e])
                if dip < d <= margin:
                    return False
                if d <= dip and strict and not (x == px or x == qx):
                    return False  # a corner on the open segment: perhaps a node
    return True


@njit(cache=True, inline="always")
def _in_box(px: float, py: float, x0: float, y0: float, h: float, nx: int, ny: int) -> bool:
    """Whether the point lies in the grid's box (its cells then hold every edge near it)."""
    return x0 <= px <= x0 + nx * h and y0 <= py <= y0 + ny * h


@njit(cache=True, inline="always")
def _far_from(
    mx: float,
    my: float,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    e: int,
    f: int,
    tol: float,
) -> bool:
    """Whether point m is farther than ``tol`` from edges e and f (-1: none; -2: unknown)."""
    for k in (e, f):
        if k == -2:
            return False
        if k >= 0 and _point_segment(mx, my, ax[k], ay[k], bx[k], by[k]) <= tol:
            return False
    return True


@njit(cache=True, inline="always")
def _face_at(
    vx: float,
    vy: float,
    dx: float,
    dy: float,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    e_in: int,
    e_out: int,
) -> int:
    """Whether direction d from ring vertex v enters the material there: 1, 0, or -1.

    ``e_in`` arrives at v and ``e_out`` leaves it, material on their left, so the
    material's wedge turns counter-clockwise from the edge out to the edge in reversed.
    Only asked when d keeps the other ends of both edges farther than the tolerance
    from its line, so the signs below are certain; -1 (ask the inside test) where the
    two edges are collinear.
    """
    ox, oy = bx[e_out] - vx, by[e_out] - vy
    wx, wy = ax[e_in] - vx, ay[e_in] - vy
    turn = ox * wy - oy * wx
    if turn == 0.0:
        return -1
    # cross(out, d) > 0 and cross(d, in reversed) > 0: between them, counter-clockwise.
    left_of_out = ox * dy - oy * dx > 0.0
    right_of_in = dx * wy - dy * wx > 0.0
    if turn > 0.0:
        return 1 if left_of_out and right_of_in else 0
    # A reflex vertex: the material is everywhere but the free wedge from in to out.
    return 0 if not left_of_out and not right_of_in else 1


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
    slabs: Slabs,
    slab_min: float,
    seen: IntArray,
    seen_ray: IntArray,
    tickets: IntArray,
    cuts: FloatArray,
    stop: FloatArray,
) -> bool:
    """Whether segment pq meets the interior of the material (see the module docstring).

    With a non-empty ``stop`` (per edge, the ring vertex before its start; NaN where
    the start is no graph node), a segment whose open interior passes a node cleanly
    counts as blocked too: the graph then keeps the two shorter edges through that
    node instead of the long one (:func:`_clean_pass`).
    """
    dx, dy = qx - px, qy - py
    length = math.hypot(dx, dy)
    if length <= tol:
        return False
    # A long sight line down an aisle walks many cells, but crosses few slabs: if it
    # certainly stays in free trapezoids it is visible.  With stop flags it must also
    # touch no corner on the way, where a node could lie.
    cells = (abs(dx) + abs(dy)) / h
    strict = stop.shape[0] > 0
    if cells >= slab_min and _slab_clear(
        px, py, qx, qy, ax, ay, bx, by, slabs, tol, _SLAB_OF_CELLS * cells + 8.0, strict
    ):
        return False
    tickets[0] += 1
    s = tickets[0]
    nxn, nyn = -dy / length, dx / length
    ncut = 0
    # Whether every edge met so far keeps clear of the segment (farther than the
    # tolerance, or meeting it only at an end, at a vertex of the segment's own end,
    # with its other end off the line): then the open segment lies in one face, and a
    # ring vertex at either end tells which (:func:`_face_at`), with no inside test.
    clear = _in_box(px, py, x0, y0, h, nx, ny) and _in_box(qx, qy, x0, y0, h, nx, ny)
    # Per end: the edge arriving at it and the edge leaving it (-1: none; -2: more).
    in_p = out_p = in_q = out_q = -1
    done = False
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
                # Straddling the line, but crossing it beyond an end of the segment.
                if clear and not ((ou > tol and ov > tol) or (ou < -tol and ov < -tol)):
                    clear = False
            elif clear and not ((oa > tol and ob > tol) or (oa < -tol and ob < -tol)):
                # Near the line: clear only as an edge of an end's own vertex, its
                # other end off the line (it meets the segment at that end alone).
                if ax[e] == px and ay[e] == py and abs(ob) > tol:
                    out_p = e if out_p == -1 else -2
                elif bx[e] == px and by[e] == py and abs(oa) > tol:
                    in_p = e if in_p == -1 else -2
                elif ax[e] == qx and ay[e] == qy and abs(ob) > tol:
                    out_q = e if out_q == -1 else -2
                elif bx[e] == qx and by[e] == qy and abs(oa) > tol:
                    in_q = e if in_q == -1 else -2
                else:
                    clear = False
            if abs(oa) <= tol:
                ta = (ax[e] - px) * dx / length + (ay[e] - py) * dy / length
                if tol < ta < length - tol:
                    # Only a node on the line itself (to rounding, far inside the
                    # tolerance): the two shorter pairs then get the same verdicts as
                    # this one.  A node merely within the tolerance, among the slivers
                    # that merging leaves, can fail a tangency test this pair passes.
                    if (
                        stop.shape[0]
                        and not math.isnan(stop[e, 0])
                        and abs(oa) <= _STOP_OF_TOL * tol
                        and _clean_pass(px, py, nxn, nyn, stop[e, 0], stop[e, 1], bx[e], by[e], tol)
                    ):
                        return True
                    if ncut < _MAX_CUTS:
                        cuts[ncut] = ta / length
                        ncut += 1
        if i == i_end and j == j_end:
            done = True
            break
        if t_max_x < t_max_y:
            if t_max_x > 1.0:
                done = True
                break
            i += step_i
            t_max_x += t_delta_x
        else:
            if t_max_y > 1.0:
                done = True
                break
            j += step_j
            t_max_y += t_delta_y
        if i < 0 or i >= nx or j < 0 or j >= ny:
            break
    if (
        clear
        and done
        and ncut == 0
        and _far_from(px + 0.5 * dx, py + 0.5 * dy, ax, ay, bx, by, in_p, out_p, tol)
        and _far_from(px + 0.5 * dx, py + 0.5 * dy, ax, ay, bx, by, in_q, out_q, tol)
    ):
        # The midpoint is then farther than the tolerance from every edge, so the
        # inside test below would find the face the vertex shows.
        if in_p >= 0 and out_p >= 0:
            face = _face_at(px, py, dx, dy, ax, ay, bx, by, in_p, out_p)
            if face >= 0:
                return face == 1
        if in_q >= 0 and out_q >= 0:
            face = _face_at(qx, qy, -dx, -dy, ax, ay, bx, by, in_q, out_q)
            if face >= 0:
                return face == 1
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


#: No stop flags (every segment judged by the material alone).
_NO_STOP = np.zeros((0, 2), dtype=np.float64)


@njit(cache=True)
def _inside_many(
    px: FloatArray,
    py: FloatArray,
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
    box: FloatArray,
) -> IntArray:
    """Per point: 1 in the material (farther than ``tol`` from every edge), else 0.

    -1 for a point outside the grid's box, where its cells do not tell.
    """
    k = px.shape[0]
    out = np.zeros(k, dtype=np.int64)
    seen = np.full(ax.shape[0], -1, dtype=np.int64)
    for s in range(k):
        x, y = px[s], py[s]
        if x < box[0] or x > box[2] or y < box[1] or y > box[3]:
            continue  # beyond the material's box
        if not _in_box(x, y, x0, y0, h, nx, ny):
            out[s] = -1
        elif _inside(x, y, ax, ay, bx, by, start, items, x0, y0, h, nx, ny, tol, seen, s):
            out[s] = 1
    return out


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
    slabs: Slabs,
    slab_min: float,
    box: FloatArray,
    stop: FloatArray,
) -> BoolArray:
    k = ux.shape[0]
    m = ax.shape[0]
    out = np.zeros(k, dtype=np.bool_)
    seen = np.full(m, -1, dtype=np.int64)
    seen_ray = np.full(m, -1, dtype=np.int64)
    tickets = np.zeros(2, dtype=np.int64)
    cuts = np.empty(_MAX_CUTS + 2, dtype=np.float64)
    for s in range(k):
        # A segment whose box misses the material's (grown by twice the tolerance)
        # meets no edge and lies outside; the grid spans the whole floor even for one
        # corridor's set, so the walk is skipped, not merely empty.
        if (
            min(ux[s], vx[s]) > box[2]
            or max(ux[s], vx[s]) < box[0]
            or min(uy[s], vy[s]) > box[3]
            or max(uy[s], vy[s]) < box[1]
        ):
            continue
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
            slabs,
            slab_min,
            seen,
            seen_ray,
            tickets,
            cuts,
            stop,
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
        cells = max(_MIN_CELLS, _CELLS_PER_EDGE * len(a))
        h = math.sqrt(w * hgt / cells)
        self._nx = max(1, min(2048, math.ceil(w / h)))
        self._ny = max(1, min(2048, math.ceil(hgt / h)))
        self._h = max(w / self._nx, hgt / self._ny)
        self._x0, self._y0 = x0, y0
        # The material's box, grown as the cells file the edges (2 tolerances).
        pad = 2.0 * tolerance
        lo = np.minimum(a.min(axis=0), b.min(axis=0)) if len(a) else np.zeros(2)
        hi = np.maximum(a.max(axis=0), b.max(axis=0)) if len(a) else np.zeros(2)
        self._box = np.array([lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad])
        self._start, self._items = _build(
            self._ax, self._ay, self._bx, self._by,
            x0, y0, self._h, self._nx, self._ny, 2.0 * tolerance,
        )  # fmt: skip
        self._slabs = _build_slabs(self._ax, self._ay, self._bx, self._by)
        # Read when the grid is made (the kernels take it as an argument), so that
        # tests can make every segment try the slabs.
        self._slab_min = _SLAB_MIN_CELLS

    def cross_edges(
        self,
        u: Coords,
        u_prev: Coords,
        u_next: Coords,
        v: Coords,
        v_prev: Coords,
        v_next: Coords,
        *,
        cull: bool | None = None,
        stop: Coords | None = None,
    ) -> tuple[IntArray, IntArray]:
        """Return every visible pair ``(i, j)`` of ``u[i]``, ``v[j]`` tangent at both ends.

        Parameters
        ----------
        u, u_prev, u_next, v, v_prev, v_next : (k, 2) ndarray of float
            Points and their ring neighbours (NaN for a point that is no corner).  Pass
            the same array as ``u`` and ``v`` for the pairs of one set (``i < j`` only).
        cull : bool, optional
            Skip the pairs that obstacle edges near ``u[i]`` certainly hide, before the
            exact test (the same result; ``False`` tries every pair, the tests'
            reference).  By default only for sources with at least
            ``_CULL_MIN_POINTS`` partners to try (``_CULL_MIN_FREE`` when no point of
            ``u`` is a corner), below which trying them all is cheaper.
        stop : (m, 2) ndarray of float, optional
            Per grid edge, the ring vertex before its start where that start is a
            graph node (NaN rows elsewhere): a pair whose open segment passes such a
            node cleanly (on its line, both neighbours clearly on one side or on the
            line) is left out, since the two pairs through that node make the same way.

        Returns
        -------
        i, j : (k,) ndarray of int
        """
        c = np.ascontiguousarray
        if cull is None:
            free = len(u) > 0 and bool(np.isnan(np.asarray(u_prev, dtype=float)[:, 0]).all())
            least = _CULL_MIN_FREE if free else _CULL_MIN_POINTS
        else:
            least = 0 if cull else len(v) + 1
        flags = np.zeros((0, 2)) if stop is None else c(stop, dtype=np.float64).reshape(-1, 2)
        rest: tuple[Any, ...] = (*_grid_args(self), u is v, least, flags)
        return _cross_edges(c(u), c(u_prev), c(u_next), c(v), c(v_prev), c(v_next), *rest)

    def blocked(self, u: Coords, v: Coords, *, stop: Coords | None = None) -> BoolArray:
        """Tell which segments ``u[k] v[k]`` meet the interior of the material.

        Parameters
        ----------
        u, v : (k, 2) ndarray of float
        stop : (m, 2) ndarray of float, optional
            As in :meth:`cross_edges`: a segment whose open interior passes cleanly
            through a flagged edge's start (a graph node) counts as blocked too.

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
            self._x0, self._y0, self._h, self._nx, self._ny, self.tolerance, self._slabs,
            self._slab_min,
            self._box,
            _NO_STOP if stop is None else np.ascontiguousarray(stop, dtype=np.float64),
        )  # fmt: skip

    def inside(self, points: Coords) -> IntArray:
        """Tell which points lie in the material, farther than the tolerance from its edges.

        Parameters
        ----------
        points : (k, 2) ndarray of float

        Returns
        -------
        (k,) ndarray of int
            1 inside, 0 not, -1 for a point outside the grid's extent (its cells do
            not tell: ask an exact point-in-polygon test).
        """
        if len(points) == 0 or len(self._ax) == 0:
            return np.zeros(len(points), dtype=np.int64)
        return _inside_many(
            np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1]),
            self._ax, self._ay, self._bx, self._by, self._start, self._items,
            self._x0, self._y0, self._h, self._nx, self._ny, self.tolerance, self._box,
        )  # fmt: skip


@njit(cache=True, inline="always")
def _pair_tangent(
    i: int,
    j: int,
    pu: FloatArray,
    pu_prev: FloatArray,
    pu_next: FloatArray,
    pv: FloatArray,
    pv_prev: FloatArray,
    pv_next: FloatArray,
    tol: float,
) -> bool:
    """Tell whether pu[i] and pv[j] are apart and their segment is tangent at both ends."""
    ux, uy = pu[i, 0], pu[i, 1]
    vx, vy = pv[j, 0], pv[j, 1]
    ld = math.hypot(vx - ux, vy - uy)
    if ld <= tol:
        return False
    if not math.isnan(pu_prev[i, 0]) and not _tangent_at(
        ux, uy, vx, vy, pu_prev[i, 0], pu_prev[i, 1], pu_next[i, 0], pu_next[i, 1], ld, tol
    ):
        return False
    if not math.isnan(pv_prev[j, 0]) and not _tangent_at(
        vx, vy, ux, uy, pv_prev[j, 0], pv_prev[j, 1], pv_next[j, 0], pv_next[j, 1], ld, tol
    ):
        return False
    return True


@njit(cache=True, inline="always")
def _pseudo(dx: float, dy: float) -> float:
    """Return the diamond angle of (dx, dy) in [0, 4), increasing counter-clockwise from +x.

    Cheaper than ``atan2``; its derivative by the true angle lies in [1/2, 1], so a gap
    of g in it is a gap of at least g radians.
    """
    s = abs(dx) + abs(dy)
    if s <= 0.0:
        return 0.0
    t = dx / s
    return 1.0 - t if dy >= 0.0 else 3.0 + t


@njit(cache=True, inline="always")
def _bin(dx: float, dy: float) -> int:
    """Return the angular bin of (dx, dy): bin k covers diamond angles [k, k + 1) 4 / bins."""
    k = math.floor(_pseudo(dx, dy) * (_BINS / 4.0))
    if k < 0:
        return 0
    if k >= _BINS:
        return _BINS - 1
    return k


@njit(cache=True)
def _occlude(
    px: float,
    py: float,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    marg: float,
    block: FloatArray,
) -> bool:
    """Lower ``block`` over the bins that edge ab, seen from p, certainly hides.

    A ray from p whose direction lies strictly inside ab's angular interval (by a slack
    that keeps a and b farther than ``4 marg`` from the ray's line) crosses ab at a
    point x with ``|px| <= max(|pa|, |pb|)``.  A point q on that ray farther than the
    returned distance lies, by similar triangles, farther than ``4 marg`` beyond ab's
    line, while p lies farther than ``4 marg`` before it: segment pq properly crosses
    ab beyond the tolerance, so :func:`_segment_blocked` finds the crossing and says
    blocked.  ``marg`` is the tolerance plus a bound on the rounding of those signed
    distances, so the conclusion holds for the computed values, not only the exact
    ones.  Returns whether some bin was lowered.
    """
    qax, qay = ax - px, ay - py
    qbx, qby = bx - px, by - py
    cr = qax * qby - qay * qbx
    # Only edges facing p (p off the material side, on their right): a ray from free
    # space that leaves the material through a back edge entered it through a nearer
    # front edge, which hides the same bins sooner.
    if cr >= 0.0:
        return False
    el = math.hypot(bx - ax, by - ay)
    # Distance of p from ab's line; edges through p (its own sides) or nearly so hide
    # nothing certain.
    d_p = -cr / el
    if d_p <= 4.0 * marg:
        return False
    ra, rb = math.sqrt(qax * qax + qay * qay), math.sqrt(qbx * qbx + qby * qby)
    # From b counter-clockwise to a (less than a half turn).  A diamond-angle slack of g
    # is a true one of at least g radians, and |pa| sin(g) >= (2 / pi) 4 marg > 2 marg:
    # a and b stay off every ray of the bins kept.
    far = max(ra, rb) * (1.0 + 4.0 * marg / d_p) + 2.0 * marg
    slack = 4.0 * marg / min(ra, rb)
    return _lower(_pseudo(qbx, qby), _pseudo(qax, qay), slack, far, block)


@njit(cache=True)
def _lower(lo: float, hi: float, slack: float, value: float, block: FloatArray) -> bool:
    """Lower to ``value`` the bins wholly inside diamond angles [lo + slack, hi - slack].

    The interval runs counter-clockwise from ``lo`` (in [0, 4), or that plus 4) and is
    shorter than a half turn; 1e-9 more slack covers the rounding of the angles and of
    the bin boundaries.  Returns whether some bin was lowered.
    """
    if hi < lo:
        hi += 4.0  # the interval wraps round +x
    slack += 1e-9
    scale = _BINS / 4.0
    k0 = math.ceil((lo + slack) * scale)
    k1 = math.floor((hi - slack) * scale) - 1
    lowered = False
    for k in range(k0, k1 + 1):
        kk = k % _BINS
        if value < block[kk]:
            block[kk] = value
            lowered = True
    return lowered


@njit(cache=True)
def _cell_hidden(
    px: float,
    py: float,
    cx0: float,
    cy0: float,
    cx1: float,
    cy1: float,
    marg: float,
    block: FloatArray,
) -> bool:
    """Whether every point of box [cx0, cx1] x [cy0, cy1] lies beyond its bin's distance.

    The box's angular interval seen from p (outside it) runs between two of its corners,
    picked by where p lies; it is widened by a bin on each side against rounding, and
    the box's nearest distance is lowered by ``marg``.
    """
    if px < cx0:
        if py < cy0:
            lx, ly, hx, hy = cx1, cy0, cx0, cy1
        elif py > cy1:
            lx, ly, hx, hy = cx0, cy0, cx1, cy1
        else:
            lx, ly, hx, hy = cx0, cy0, cx0, cy1
    elif px > cx1:
        if py < cy0:
            lx, ly, hx, hy = cx1, cy1, cx0, cy0
        elif py > cy1:
            lx, ly, hx, hy = cx0, cy1, cx1, cy0
        else:
            lx, ly, hx, hy = cx1, cy1, cx1, cy0
    elif py < cy0:
        lx, ly, hx, hy = cx1, cy0, cx0, cy0
    elif py > cy1:
        lx, ly, hx, hy = cx0, cy1, cx1, cy1
    else:
        return False  # p is in the box
    ex, ey = max(cx0 - px, px - cx1, 0.0), max(cy0 - py, py - cy1, 0.0)
    near = math.sqrt(ex * ex + ey * ey) - marg
    lo = _pseudo(lx - px, ly - py)
    hi = _pseudo(hx - px, hy - py)
    if hi < lo:
        hi += 4.0
    scale = _BINS / 4.0
    k0 = math.floor(lo * scale) - 1
    k1 = math.floor(hi * scale) + 1
    for k in range(k0, k1 + 1):
        kk = k % _BINS
        if block[kk] >= near:
            return False
    return True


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
    slabs: Slabs,
    slab_min: float,
    same: bool,
    cull_min: int,
    stop: FloatArray,
) -> tuple[IntArray, IntArray]:
    """Find every pair (u in pu, v in pv) tangent at both ends and visible.

    A NaN neighbour means the point is no corner (no tangency test); pairs closer than
    ``tol`` are left out.  With ``same`` (pu is pv) each pair is tried once, j > i.
    Tangency, visibility and the output share one loop, so no candidate array is built
    and memory stays linear in the points.

    A source with at least ``cull_min`` partners to try (issue 9: most pairs are
    hidden far behind obstacles) floods blocks of grid cells from its own, nearest
    first, and keeps per angular bin a distance beyond which the obstacle edges met so
    far certainly hide everything (:func:`_occlude`; 0 where no partner can be tangent
    at a corner u).  A point farther than its bin's distance is skipped, the others
    take the exact tests unchanged, and the flood stops at cells wholly hidden
    (:func:`_cell_hidden`), so the work per source follows what it sees, not the map.
    Only pairs the exact tests reject are skipped, so the output is the same, in the
    same order (each source's partners are sorted).  Other sources, and sources outside
    the grid, take the plain loop; partners outside it are always tried.  Memory stays
    linear.
    """
    m = ax.shape[0]
    nu, nv = pu.shape[0], pv.shape[0]
    seen = np.full(m, -1, dtype=np.int64)
    seen_ray = np.full(m, -1, dtype=np.int64)
    tickets = np.zeros(2, dtype=np.int64)
    cuts = np.empty(_MAX_CUTS + 2, dtype=np.float64)
    cap = 1024
    oi = np.empty(cap, dtype=np.int64)
    oj = np.empty(cap, dtype=np.int64)
    k = 0
    xa, ya = x0, y0
    xb, yb = x0 + nx * h, y0 + ny * h
    # Below cull_min partners, trying them all costs less than the flood.
    cull = m > 0 and (nv - 1 if same else nv) >= cull_min
    # The flood cells: blocks of _FLOOD x _FLOOD grid cells, so that each holds a few
    # points and a dozen edges (the grid's own cells are too small to pay for a visit).
    hf = h * _FLOOD
    fnx, fny = (nx + _FLOOD - 1) // _FLOOD, (ny + _FLOOD - 1) // _FLOOD
    # The points of pv inside the grid, bucketed by flood cell (CSR); the others (only
    # lanes corners can lie outside) are always tested.  Empty when not culling.
    ncell = fnx * fny if cull else 0
    nb = nv if cull else 0
    cell_of = np.full(nb, -1, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    outside = np.empty(nb, dtype=np.int64)
    n_out = 0
    for j in range(nb):
        qx, qy = pv[j, 0], pv[j, 1]
        if xa <= qx <= xb and ya <= qy <= yb:
            c = _cell(qy, y0, hf, fny) * fnx + _cell(qx, x0, hf, fnx)
            cell_of[j] = c
            count[c + 1] += 1
        else:
            outside[n_out] = j
            n_out += 1
    pstart = np.cumsum(count)
    fill = pstart[:-1].copy()
    pitems = np.empty(nb - n_out, dtype=np.int64)
    for j in range(nb):
        c = cell_of[j]
        if c >= 0:
            pitems[fill[c]] = j
            fill[c] += 1
    # The rounding of the kernel's signed distances (and of the cells' boxes) stays far
    # below 1e-11 of the largest coordinate.
    marg = tol + 1e-11 * max(abs(xa), abs(ya), abs(xb), abs(yb))
    block = np.empty(_BINS, dtype=np.float64)
    edge_seen = np.full(m if cull else 0, -1, dtype=np.int64)
    cell_seen = np.full(ncell, -1, dtype=np.int64)
    queue = np.empty(ncell, dtype=np.int64)
    for i in range(nu):
        px, py = pu[i, 0], pu[i, 1]
        k_first = k
        many = (nv - i - 1 if same else nv) >= cull_min
        if not cull or not many or not (xa <= px <= xb and ya <= py <= yb):
            u_corner = not math.isnan(pu_prev[i, 0])
            for j in range(i + 1 if same else 0, nv):
                vx, vy = pv[j, 0], pv[j, 1]
                ld = math.hypot(vx - px, vy - py)
                if ld <= tol:
                    continue
                if u_corner and not _tangent_at(
                    px, py, vx, vy, pu_prev[i, 0], pu_prev[i, 1], pu_next[i, 0], pu_next[i, 1],
                    ld, tol,
                ):  # fmt: skip
                    continue
                if not math.isnan(pv_prev[j, 0]) and not _tangent_at(
                    vx, vy, px, py, pv_prev[j, 0], pv_prev[j, 1], pv_next[j, 0], pv_next[j, 1],
                    ld, tol,
                ):  # fmt: skip
                    continue
                if m and _segment_blocked(
                    px, py, vx, vy, ax, ay, bx, by, start, items,
                    x0, y0, h, nx, ny, tol, slabs, slab_min, seen, seen_ray, tickets, cuts, stop,
                ):  # fmt: skip
                    continue
                if k == cap:
                    oi, oj, cap = _grow(oi, oj, k)
                oi[k] = i
                oj[k] = j
                k += 1
            continue
        block[:] = math.inf
        if not math.isnan(pu_prev[i, 0]):
            # A line from a corner strictly inside the angle its ring neighbours make
            # there, or inside the opposite angle, separates them: no partner in those
            # bins is tangent at u (by the same slack as in _occlude), so their
            # distance is 0 and the flood leaves them alone.
            rx, ry = pu_prev[i, 0] - px, pu_prev[i, 1] - py
            sx, sy = pu_next[i, 0] - px, pu_next[i, 1] - py
            lr, ls = math.sqrt(rx * rx + ry * ry), math.sqrt(sx * sx + sy * sy)
            turn = sx * ry - sy * rx
            # (Only where the angle's sign is certain.)
            if min(lr, ls) > 4.0 * marg and abs(turn) > 1e-6 * lr * ls:
                slack = 4.0 * marg / min(lr, ls)
                if turn > 0.0:
                    lo, hi = _pseudo(sx, sy), _pseudo(rx, ry)
                else:
                    lo, hi = _pseudo(rx, ry), _pseudo(sx, sy)
                _lower(lo, hi, slack, 0.0, block)
                _lower(lo + 2.0, hi + 2.0, slack, 0.0, block)
        # Flood the flood cells from p's through side neighbours, nearest first, and
        # stop at cells wholly hidden.  The unhidden set is star-shaped from p and only
        # shrinks; the closed cells met by the ray to an unhidden point are unhidden and
        # side neighbours in a row (through a vertex it meets all four round it), so the
        # flood reaches that point: every point skipped is certainly hidden.
        c0 = _cell(py, y0, hf, fny) * fnx + _cell(px, x0, hf, fnx)
        cell_seen[c0] = i
        queue[0] = c0
        head, tail = 0, 1
        while head < tail:
            c = queue[head]
            head += 1
            fi, fj = c % fnx, c // fnx
            cx0, cy0 = x0 + fi * hf, y0 + fj * hf
            if _cell_hidden(px, py, cx0, cy0, cx0 + hf, cy0 + hf, marg, block):
                continue
            # The cell's edges first, so that they already hide the cell's own points.
            for gj in range(fj * _FLOOD, min(fj * _FLOOD + _FLOOD, ny)):
                for gi in range(fi * _FLOOD, min(fi * _FLOOD + _FLOOD, nx)):
                    g = gj * nx + gi
                    for q in range(start[g], start[g + 1]):
                        e = items[q]
                        if edge_seen[e] != i:
                            edge_seen[e] = i
                            _occlude(px, py, ax[e], ay[e], bx[e], by[e], marg, block)
            for q in range(pstart[c], pstart[c + 1]):
                j = pitems[q]
                if same and j <= i:
                    continue
                # The cheap tangency tests first, then the cull, then the exact test.
                if not _pair_tangent(i, j, pu, pu_prev, pu_next, pv, pv_prev, pv_next, tol):
                    continue
                dx, dy = pv[j, 0] - px, pv[j, 1] - py
                bb = block[_bin(dx, dy)]
                if dx * dx + dy * dy > bb * bb:
                    continue  # certainly hidden: the exact test would say blocked
                if not _segment_blocked(
                    px, py, pv[j, 0], pv[j, 1], ax, ay, bx, by, start, items,
                    x0, y0, h, nx, ny, tol, slabs, slab_min, seen, seen_ray, tickets, cuts, stop,
                ):  # fmt: skip
                    if k == cap:
                        oi, oj, cap = _grow(oi, oj, k)
                    oi[k] = i
                    oj[k] = j
                    k += 1
            # The four side neighbours by direction: with one column of flood cells,
            # c + 1 is the cell above, and testing neighbours by value skipped it.
            for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                ni, nj = fi + di, fj + dj
                if ni < 0 or ni >= fnx or nj < 0 or nj >= fny:
                    continue
                d = nj * fnx + ni
                if cell_seen[d] != i:
                    cell_seen[d] = i
                    queue[tail] = d
                    tail += 1
        for q in range(n_out):
            j = outside[q]
            if same and j <= i:
                continue
            if _pair_tangent(
                i, j, pu, pu_prev, pu_next, pv, pv_prev, pv_next, tol
            ) and not _segment_blocked(
                px, py, pv[j, 0], pv[j, 1], ax, ay, bx, by, start, items,
                x0, y0, h, nx, ny, tol, slabs, slab_min, seen, seen_ray, tickets, cuts, stop,
            ):  # fmt: skip
                if k == cap:
                    oi, oj, cap = _grow(oi, oj, k)
                oi[k] = i
                oj[k] = j
                k += 1
        # The flood visits partners out of index order: sort them as the plain loop has.
        oj[k_first:k] = np.sort(oj[k_first:k])
    return oi[:k], oj[:k]


@njit(cache=True)
def _grow(oi: IntArray, oj: IntArray, k: int) -> tuple[IntArray, IntArray, int]:
    cap = 2 * oi.shape[0]
    oi2 = np.empty(cap, dtype=np.int64)
    oj2 = np.empty(cap, dtype=np.int64)
    oi2[:k] = oi[:k]
    oj2[:k] = oj[:k]
    return oi2, oj2, cap


def _grid_args(g: EdgeGrid) -> tuple[Any, ...]:
    return (
        g._ax, g._ay, g._bx, g._by, g._start, g._items,
        g._x0, g._y0, g._h, g._nx, g._ny, g.tolerance, g._slabs, g._slab_min,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    ll = dx * dx + dy * dy
    t = 0.0 if ll <= 0.0 else ((px - ax) * dx + (py - ay) * dy) / ll
    t = min(1.0, max(0.0, t))
    return math.hypot(ax + t * dx - px, ay + t * dy - py)


@njit(cache=True, inline="always")
def _segment_distance(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, dx: float, dy: float
) -> float:
    """Return the distance between segments ab and cd.

    0 at a proper crossing (each segment's ends strictly on both sides of the other),
    else the least of the four distances of an end to the other segment.
    """
    o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
        (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)
    ):
        return 0.0
    return min(
        _point_segment(ax, ay, cx, cy, dx, dy),
        _point_segment(bx, by, cx, cy, dx, dy),
        _point_segment(cx, cy, ax, ay, bx, by),
        _point_segment(dx, dy, ax, ay, bx, by),
    )


@njit(cache=True)
def _grown(a: IntArray, b: IntArray, k: int) -> tuple[IntArray, IntArray]:
    """Return copies of two full output arrays with twice the room, first ``k`` kept."""
    a2 = np.empty(2 * a.shape[0], dtype=np.int64)
    b2 = np.empty(2 * b.shape[0], dtype=np.int64)
    a2[:k] = a[:k]
    b2[:k] = b[:k]
    return a2, b2


@njit(cache=True)
def _segments_within(
    qa: FloatArray,
    qb: FloatArray,
    ta: FloatArray,
    tb: FloatArray,
    qi: IntArray,
    ti: IntArray,
    distance: float,
    slack: float,
) -> Any:
    out = np.empty(qi.shape[0], dtype=np.int8)
    for k in range(qi.shape[0]):
        q, t = qi[k], ti[k]
        ax, ay, bx, by = qa[q, 0], qa[q, 1], qb[q, 0], qb[q, 1]
        cx, cy, dx, dy = ta[t, 0], ta[t, 1], tb[t, 0], tb[t, 1]
        d = _segment_distance(ax, ay, bx, by, cx, cy, dx, dy)
        out[k] = 1 if d <= distance - slack else 0 if d > distance + slack else 2
    return out


def segments_within(
    qa: Coords,
    qb: Coords,
    ta: Coords,
    tb: Coords,
    qi: IntArray,
    ti: IntArray,
    distance: float,
    slack: float,
) -> Int8Array:
    """Screen segment pairs by distance: 1 within, 0 beyond, 2 too close to call.

    Parameters
    ----------
    qa, qb, ta, tb : (n, 2) ndarray of float
        Query segments ``qa[q] qb[q]`` and indexed segments ``ta[t] tb[t]``.
    qi, ti : (k,) ndarray of int
        The pairs to screen.
    distance : float
        The bound (inclusive).
    slack : float
        More than the rounding error of a distance: pairs whose distance lies within
        ``slack`` of the bound get 2, for an exact test to decide.

    Returns
    -------
    (k,) ndarray of int8

    Examples
    --------
    >>> a = np.array([[0., 0.]]); b = np.array([[1., 0.]])
    >>> c = np.array([[0., 1.], [0., 3.], [0., 2.]]); d = np.array([[1., 1.], [1., 3.], [1., 2.]])
    >>> segments_within(a, b, c, d, np.zeros(3, int), np.arange(3), 2.0, 1e-9).tolist()
    [1, 0, 2]
    """
    c = np.ascontiguousarray
    out: Int8Array = _segments_within(
        c(qa, dtype=float), c(qb, dtype=float), c(ta, dtype=float), c(tb, dtype=float),
        c(qi, dtype=np.int64), c(ti, dtype=np.int64), float(distance), float(slack),
    )  # fmt: skip
    return out


@njit(cache=True)
def _runs_within(
    qa: FloatArray,
    qb: FloatArray,
    ta: FloatArray,
    tb: FloatArray,
    start: IntArray,
    run_lo: FloatArray,
    run_hi: FloatArray,
    among: IntArray,
    distance: float,
    slack: float,
) -> tuple[BoolArray, IntArray, IntArray]:
    n_runs = start.shape[0] - 1
    x0, y0 = run_lo[:, 0].min(), run_lo[:, 1].min()
    x1, y1 = run_hi[:, 0].max(), run_hi[:, 1].max()
    sure = np.zeros(among.shape[0], dtype=np.bool_)
    uq = np.empty(64, dtype=np.int64)
    ut = np.empty(64, dtype=np.int64)
    n_unsure = 0
    for k in range(among.shape[0]):
        t = among[k]
        cx, cy, dx, dy = ta[t, 0], ta[t, 1], tb[t, 0], tb[t, 1]
        lx, hx, ly, hy = min(cx, dx), max(cx, dx), min(cy, dy), max(cy, dy)
        if hx < x0 or lx > x1 or hy < y0 or ly > y1:
            continue
        for c in range(n_runs):
            if hx < run_lo[c, 0] or lx > run_hi[c, 0] or hy < run_lo[c, 1] or ly > run_hi[c, 1]:
                continue
            for q in range(start[c], start[c + 1]):
                ax, ay, bx, by = qa[q, 0], qa[q, 1], qb[q, 0], qb[q, 1]
                # The pair's boxes, one grown by the distance, must meet (the pairs an
                # envelope query gives); any other pair is farther apart.
                if (
                    max(ax, bx) < lx - distance
                    or min(ax, bx) > hx + distance
                    or max(ay, by) < ly - distance
                    or min(ay, by) > hy + distance
                ):
                    continue
                d = _segment_distance(ax, ay, bx, by, cx, cy, dx, dy)
                if d <= distance - slack:
                    sure[k] = True
                    break
                if d <= distance + slack:
                    if n_unsure == uq.shape[0]:
                        uq, ut = _grown(uq, ut, n_unsure)
                    uq[n_unsure] = q
                    ut[n_unsure] = k
                    n_unsure += 1
            if sure[k]:
                break
    return sure, uq[:n_unsure].copy(), ut[:n_unsure].copy()


def runs_within(
    qa: Coords,
    qb: Coords,
    ta: Coords,
    tb: Coords,
    start: IntArray,
    among: IntArray,
    distance: float,
    slack: float,
) -> tuple[BoolArray, IntArray, IntArray]:
    """Screen segments against runs of query segments: which are surely within a distance.

    Parameters
    ----------
    qa, qb, ta, tb : (n, 2) ndarray of float
        Query segments ``qa[q] qb[q]`` and segments ``ta[t] tb[t]``.
    start : (c + 1,) ndarray of int
        Run ``c`` holds the query segments ``start[c] .. start[c + 1] - 1`` (each run
        is screened by its bounding box first).
    among : (k,) ndarray of int
        The segments ``t`` to screen.
    distance, slack : float
        As in :func:`segments_within`.

    Returns
    -------
    sure : (k,) ndarray of bool
        Per segment of ``among``: within ``distance - slack`` of some query segment.
    unsure_q, unsure_k : (u,) ndarray of int
        Pairs of a query segment and a position in ``among``, not surely within,
        whose distance lies within ``slack`` of the bound (for an exact test).

    Examples
    --------
    >>> a = np.array([[0., 0.], [1., 0.]]); b = np.array([[1., 0.], [2., 0.]])
    >>> c = np.array([[0., 1.], [0., 3.], [0., 2.]]); d = np.array([[1., 1.], [1., 3.], [1., 2.]])
    >>> s, uq, uk = runs_within(a, b, c, d, np.array([0, 2]), np.arange(3), 2.0, 1e-9)
    >>> s.tolist(), uq.tolist(), uk.tolist()
    ([True, False, False], [0, 1], [2, 2])
    """
    qa = np.ascontiguousarray(qa, dtype=float)
    qb = np.ascontiguousarray(qb, dtype=float)
    start = np.ascontiguousarray(start, dtype=np.int64)
    lo = np.minimum(qa, qb) - distance
    hi = np.maximum(qa, qb) + distance
    run_lo = np.minimum.reduceat(lo, start[:-1], axis=0)
    run_hi = np.maximum.reduceat(hi, start[:-1], axis=0)
    c = np.ascontiguousarray
    out: tuple[BoolArray, IntArray, IntArray] = _runs_within(
        qa, qb, c(ta, dtype=float), c(tb, dtype=float), start, run_lo, run_hi,
        c(among, dtype=np.int64), float(distance), float(slack),
    )  # fmt: skip
    return out


#: How far (radians) the way on from a corner may turn from the edge that reached it,
#: and still be the same line: a corner within ``2^-10`` of the tolerance of a line, its
#: edges longer than the tolerance, turns it by less than ``asin(2^-10)`` each side, and
#: the edge that reached it is within that of the line from the chain's start; the
#: exact test follows.
_CHAIN_WINDOW = 3.0 * math.asin(_STOP_OF_TOL) + 1e-9
#: A corner off a pair's line by less than this many times the stop test's bound, or on
#: it but not passed cleanly, is grey: the pair may still be visible (a long segment
#: through corners that drift round its line, as rounding leaves rows of racks far from
#: the origin and turned), and only testing every pair tells.
_CHAIN_GREY = 64.0


@njit(cache=True)
def _first_at_least(ang: FloatArray, lo: int, hi: int, theta: float) -> int:
    """Return the first index in ``lo .. hi - 1`` with ``ang >= theta`` (``hi`` if none)."""
    while lo < hi:
        m = (lo + hi) // 2
        if ang[m] < theta:
            lo = m + 1
        else:
            hi = m
    return lo


@njit(cache=True)
def _ways_on(indptr: IntArray, nbr: IntArray, ang: FloatArray) -> IntArray:
    """Per half-edge c -> w, the half-edges out of w within the window of its direction.

    Two ranges of positions in w's neighbours (sorted by angle), the second for the
    part of the window past +-pi.
    """
    out = np.empty((nbr.shape[0], 4), dtype=np.int64)
    for a in range(nbr.shape[0]):
        w = nbr[a]
        lo, hi = indptr[w], indptr[w + 1]
        theta = ang[a]
        out[a, 0] = _first_at_least(ang, lo, hi, theta - _CHAIN_WINDOW)
        out[a, 1] = _first_at_least(ang, lo, hi, theta + _CHAIN_WINDOW + 1e-300)
        out[a, 2] = lo
        out[a, 3] = lo
        if theta + _CHAIN_WINDOW > math.pi:
            out[a, 3] = _first_at_least(ang, lo, hi, theta + _CHAIN_WINDOW - 2.0 * math.pi)
        elif theta - _CHAIN_WINDOW < -math.pi:
            out[a, 2] = _first_at_least(ang, lo, hi, theta - _CHAIN_WINDOW + 2.0 * math.pi)
            out[a, 3] = hi
    return out


@njit(cache=True)
def _chain_pairs(
    coords: FloatArray,
    prev: FloatArray,
    nxt: FloatArray,
    indptr: IntArray,
    nbr: IntArray,
    ang: FloatArray,
    n_corners: int,
    tol: float,
) -> tuple[IntArray, IntArray, int]:
    n = coords.shape[0]
    ways = _ways_on(indptr, nbr, ang)
    oi = np.empty(1 << 12, dtype=np.int64)
    oj = np.empty(1 << 12, dtype=np.int64)
    k = 0
    # The chain from u: per depth the corner reached and the half-edges still to try on
    # from it.
    path = np.empty(n + 1, dtype=np.int64)
    ranges = np.empty((n + 1, 4), dtype=np.int64)
    grey = 0
    for u in range(n):
        ux, uy = coords[u, 0], coords[u, 1]
        for a in range(indptr[u], indptr[u + 1]):
            v = nbr[a]
            if v >= n_corners:
                continue  # only corners are passed through
            depth = 0
            path[0] = v
            ranges[0] = ways[a]
            while depth >= 0:
                if ranges[depth, 0] >= ranges[depth, 1]:
                    if ranges[depth, 2] < ranges[depth, 3]:
                        ranges[depth, 0], ranges[depth, 1] = ranges[depth, 2], ranges[depth, 3]
                        ranges[depth, 2] = ranges[depth, 3]
                        continue
                    depth -= 1
                    continue
                c = path[depth]
                b = ranges[depth, 0]
                ranges[depth, 0] += 1
                w = nbr[b]
                if w == u:
                    continue
                wx, wy = coords[w, 0], coords[w, 1]
                dx, dy = wx - ux, wy - uy
                length = math.hypot(dx, dy)
                if length <= tol:
                    continue
                # (u, c) is a pair found and (c, w) an edge: (u, w) is their union if
                # the stop test of _segment_blocked would stop the pair at c (on its
                # line, inside it, passed cleanly).
                cx, cy = coords[c, 0], coords[c, 1]
                nxn, nyn = -dy / length, dx / length
                oa = (cx - ux) * nxn + (cy - uy) * nyn
                ta = (cx - ux) * dx / length + (cy - uy) * dy / length
                if not (abs(oa) <= _STOP_OF_TOL * tol and tol < ta < length - tol):
                    if abs(oa) <= _CHAIN_GREY * _STOP_OF_TOL * tol:
                        grey += 1
                    continue
                if not _clean_pass(
                    ux, uy, nxn, nyn, prev[c, 0], prev[c, 1], nxt[c, 0], nxt[c, 1], tol
                ):
                    grey += 1
                    continue
                if k == oi.shape[0]:
                    oi, oj = _grown(oi, oj, k)
                oi[k] = min(u, w)
                oj[k] = max(u, w)
                k += 1
                if w < n_corners:
                    depth += 1
                    path[depth] = w
                    ranges[depth] = ways[b]
    return oi[:k].copy(), oj[:k].copy(), grey


def chain_pairs(
    coords: Coords,
    prev: Coords,
    nxt: Coords,
    edges: IntArray,
    n_corners: int,
    tol: float,
) -> tuple[IntArray, IntArray] | None:
    """Return the node pairs joined by a straight chain of edges through clean corners.

    The edges of a graph built with stop flags (``through_nodes=False``) end at the
    first corner their segment passes cleanly (:func:`_clean_pass`, on the line to
    ``2^-10`` of the tolerance); the pair beyond it is visible iff the edges along the
    chain are, since its segment is their union and the corners, tangent to it, are
    passed the same way.  From each node, along each edge and on through the corners
    whose edges continue its line, a pair ``(u, w)`` is found when ``(u, c)`` was and
    the stop test would stop the segment ``u w`` at ``c`` (``c w`` an edge).  Work and
    output grow with the pairs, not with the map.

    Parameters
    ----------
    coords : (n, 2) ndarray of float
        Nodes; ``0 .. n_corners - 1`` are corners.
    prev, nxt : (n, 2) ndarray of float
        Ring neighbours of the corners (anything for the other nodes).
    edges : (m, 2) ndarray of int
        The graph's edges.
    n_corners : int
    tol : float
        The linear tolerance.

    Returns
    -------
    (i, j) : tuple of (k,) ndarray of int, or None
        Pairs ``i < j``, with repeats, none of them an edge of the graph given.  None
        where some corner is grey (:data:`_CHAIN_GREY`): near a pair's line but not
        on it to the stop test, or on it and not passed cleanly; then only testing
        every pair gives the graph.

    Examples
    --------
    >>> sq = lambda x: np.array([[x, 0.], [x + 1, 0.], [x + 1, 1.], [x, 1.]])
    >>> pts = np.concatenate([sq(0), sq(3)])  # two squares in a row: corners on y = 0
    >>> prev, nxt = np.roll(pts.reshape(2, 4, 2), 1, 1), np.roll(pts.reshape(2, 4, 2), -1, 1)
    >>> e = np.array([[0, 1], [1, 4], [4, 5]])
    >>> [v.tolist() for v in chain_pairs(pts, prev.reshape(8, 2), nxt.reshape(8, 2), e, 8,
    ...                                  1e-9)]
    [[0, 0, 1, 0, 1, 0], [4, 5, 5, 4, 5, 5]]
    """
    n = len(coords)
    a = np.concatenate([edges[:, 0], edges[:, 1]]).astype(np.int64)
    b = np.concatenate([edges[:, 1], edges[:, 0]]).astype(np.int64)
    ang = np.arctan2(coords[b, 1] - coords[a, 1], coords[b, 0] - coords[a, 0])
    order = np.lexsort((ang, a))
    a, b, ang = a[order], b[order], ang[order]
    indptr = np.searchsorted(a, np.arange(n + 1)).astype(np.int64)
    c = np.ascontiguousarray
    i, j, grey = _chain_pairs(
        c(coords, dtype=float), c(prev, dtype=float), c(nxt, dtype=float), indptr, c(b),
        c(ang), int(n_corners), float(tol),
    )  # fmt: skip
    if grey:
        return None
    return i, j


@njit(cache=True)
def _extend_rows(
    indptr_old: IntArray,
    nbr_old: IntArray,
    eid_old: IntArray,
    fwd_old: IntArray,
    n: int,
    new_a: IntArray,
    new_b: IntArray,
    m0: int,
) -> tuple[IntArray, IntArray, IntArray, IntArray]:
    n0 = indptr_old.shape[0] - 1
    fwd_new = np.zeros(n, dtype=np.int64)
    rev_new = np.zeros(n, dtype=np.int64)
    for k in range(new_a.shape[0]):
        fwd_new[new_a[k]] += 1
        rev_new[new_b[k]] += 1
    indptr = np.zeros(n + 1, dtype=np.int64)
    for v in range(n):
        old = indptr_old[v + 1] - indptr_old[v] if v < n0 else 0
        indptr[v + 1] = indptr[v] + old + fwd_new[v] + rev_new[v]
    total = indptr[n]
    nbr = np.empty(total, dtype=np.int64)
    eid = np.empty(total, dtype=np.int64)
    fcur = np.empty(n, dtype=np.int64)
    rcur = np.empty(n, dtype=np.int64)
    fwd = np.zeros(n, dtype=np.int64)
    for v in range(n):
        base = indptr[v]
        if v < n0:
            s0, f = indptr_old[v], fwd_old[v]
            length = indptr_old[v + 1] - s0
            for t in range(f):
                nbr[base + t] = nbr_old[s0 + t]
                eid[base + t] = eid_old[s0 + t]
            # The old reverse part moves past the new forward entries.
            for t in range(f, length):
                nbr[base + fwd_new[v] + t] = nbr_old[s0 + t]
                eid[base + fwd_new[v] + t] = eid_old[s0 + t]
            fcur[v] = base + f
            rcur[v] = base + fwd_new[v] + length
            fwd[v] = f + fwd_new[v]
        else:
            fcur[v] = base
            rcur[v] = base + fwd_new[v]
            fwd[v] = fwd_new[v]
    # New edges in id order: each row gets them in the order a stable sort gives.
    for k in range(new_a.shape[0]):
        a, b = new_a[k], new_b[k]
        nbr[fcur[a]] = b
        eid[fcur[a]] = m0 + k
        fcur[a] += 1
        nbr[rcur[b]] = a
        eid[rcur[b]] = m0 + k
        rcur[b] += 1
    return indptr, nbr, eid, fwd


def extend_rows(
    indptr: IntArray,
    nbr: IntArray,
    eid: IntArray,
    forward: IntArray,
    n: int,
    new: IntArray,
    first_id: int,
) -> tuple[IntArray, IntArray, IntArray, IntArray]:
    """Merge new edges into a CSR adjacency (the layout of :class:`nipath.search.Adjacency`).

    Row ``v`` holds its forward entries (edges ``(v, w)``) by edge id, then its reverse
    entries (edges ``(w, v)``) by edge id; the new edges, ids ``first_id ..``, go at
    the end of each part, so the rows are those a stable sort of every edge gives.

    Parameters
    ----------
    indptr, nbr, eid, forward : ndarray of int
        The old rows, and the number of forward entries of each.
    n : int
        Nodes now (at least the old count).
    new : (k, 2) ndarray of int
        The new edges, in id order.
    first_id : int

    Returns
    -------
    indptr, nbr, eid, forward : ndarray of int

    Examples
    --------
    >>> ip, nb, ei, fw = extend_rows(np.array([0, 1, 2]), np.array([1, 0]), np.array([0, 0]),
    ...                              np.array([1, 0]), 3, np.array([[0, 2]]), 1)
    >>> ip.tolist(), nb.tolist(), ei.tolist(), fw.tolist()
    ([0, 2, 3, 4], [1, 2, 0, 0], [0, 1, 0, 1], [2, 0, 0])
    """
    c = np.ascontiguousarray
    pairs = np.asarray(new, dtype=np.int64).reshape(-1, 2)
    out: tuple[IntArray, IntArray, IntArray, IntArray] = _extend_rows(
        c(indptr, dtype=np.int64), c(nbr, dtype=np.int64), c(eid, dtype=np.int64),
        c(forward, dtype=np.int64), int(n), c(pairs[:, 0]), c(pairs[:, 1]), int(first_id),
    )  # fmt: skip
    return out


def warm_up() -> None:
    """Compile (or load from the cache) every kernel, so that no request pays for it.

    Examples
    --------
    >>> warm_up()
    """
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    grid = EdgeGrid(sq, np.roll(sq, -1, axis=0), 1e-9, (-1.0, -1.0, 2.0, 2.0))
    grid.blocked(np.array([[-0.5, 0.5]]), np.array([[1.5, 0.5]]))
    grid.inside(np.array([[0.5, 0.5], [3.0, 0.5]]))
    nan = np.full((1, 2), np.nan)
    prev, nxt = np.roll(sq, 1, axis=0), np.roll(sq, -1, axis=0)
    grid.cross_edges(sq, prev, nxt, sq, prev, nxt)
    grid.cross_edges(sq[:1] - 1.0, nan, nan, sq, np.roll(sq, 1, axis=0), np.roll(sq, -1, axis=0))
    grid.cross_edges(sq, prev, nxt, sq, prev, nxt, stop=prev)
    segments_within(sq, nxt, sq, prev, np.arange(4), np.arange(4), 0.5, 1e-9)
    runs_within(sq, nxt, sq, prev, np.array([0, 4]), np.arange(4), 0.5, 1e-9)
    chain_pairs(sq, prev, nxt, np.array([[0, 1], [1, 2]]), 4, 1e-9)
    extend_rows(np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64),
                np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64), 2,
                np.array([[0, 1]]), 0)  # fmt: skip
    # The search: two nodes, one edge.
    astar(np.array([0, 1, 2]), np.array([1, 0]), np.zeros(2, dtype=np.int64), np.ones(1),
          np.ones(1, dtype=np.bool_), sq[:2].copy(), 0, 1, 2, 2)  # fmt: skip
    path_edges(np.array([0, 1, 2]), np.array([1, 0]), np.zeros(2, dtype=np.int64),
               np.array([0, 1]))  # fmt: skip
    # The collision checker's grid kernels (imported here: nipath.geometry imports
    # this module).
    from nipath.geometry.grid import warm_up as warm_up_grid

    warm_up_grid()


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


@njit(cache=True)
def path_edges(indptr: IntArray, nbr: IntArray, eid: IntArray, nodes: IntArray) -> IntArray:
    """Return the id of the edge between each pair of consecutive ``nodes``.

    The first entry of ``nodes[k]``'s CSR row that leads to ``nodes[k + 1]`` gives the
    id; -1 where there is none (no such edge).
    """
    out = np.full(max(nodes.shape[0] - 1, 0), -1, dtype=np.int64)
    for k in range(out.shape[0]):
        a, b = nodes[k], nodes[k + 1]
        for r in range(indptr[a], indptr[a + 1]):
            if nbr[r] == b:
                out[k] = eid[r]
                break
    return out
