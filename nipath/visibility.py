"""The reduced visibility graph over obstacle corners and robot endpoints (docs/design.md §2.1-2.2).

Why it is built this way:

* Only *convex* obstacle corners can be turning points of a shortest path, and an edge
  ending at a corner is useful only if it is tangent to the obstacle there.  Both tests
  are cheap and vectorised, and they discard most of the O(n^2) pairs before any
  intersection test runs.
* A segment is visible iff it does not meet the interior of any obstacle.  It is
  tested exactly (up to the problem's linear tolerance): it is blocked if it properly
  crosses an obstacle edge; otherwise it meets each obstacle's boundary only at
  vertices lying on it and along edges it runs on, so it is cut at those vertices and
  blocked iff the midpoint of some piece lies strictly inside an obstacle.  This is
  right for concave and holed obstacles, collinear vertices, segments through vertices
  or along sides, and endpoints on a boundary.
* Edges at a robot endpoint belong to that robot alone: no robot routes through
  another robot's source or destination.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from shapely.geometry.base import BaseGeometry

from nipath._types import BoolArray, Coords, FloatArray, IntArray
from nipath.geometry import EnvelopeIndex, MergedObstacle, Region, Tolerance, cross
from nipath.kernels import EdgeGrid, chain_pairs

__all__ = [
    "MapGraph",
    "ObstacleEdges",
    "ObstacleSet",
    "VisibilityGraph",
    "build_visibility_graph",
    "map_graph",
    "obstacle_edges",
    "tangent_pairs",
]

_CHUNK = 8192


@dataclass(frozen=True)
class ObstacleEdges:
    """All directed obstacle edges (material on the left) and the corners between them."""

    a: Coords
    b: Coords
    #: The vertex ``a[k]`` with its ring neighbours ``prev`` / ``b[k]``.
    prev: Coords
    convex: BoolArray
    #: Rings per obstacle and vertices per ring, for the per-obstacle arrays below.
    per_ob: IntArray
    ring_len: IntArray

    # The per-obstacle arrays serve only the vectorised reference test
    # (:meth:`ObstacleSet.blocked_numpy`): made when it asks, not for every corridor.
    @cached_property
    def poly(self) -> IntArray:
        """Per edge: its obstacle."""
        rings_of = np.repeat(np.arange(len(self.per_ob), dtype=np.int64), self.per_ob)
        out: IntArray = np.repeat(rings_of, self.ring_len)
        return out

    @cached_property
    def poly_count(self) -> IntArray:
        """Per obstacle: its number of edges."""
        out: IntArray = np.bincount(self.poly, minlength=len(self.per_ob)).astype(np.int64)
        return out

    @cached_property
    def poly_start(self) -> IntArray:
        """Per obstacle: its first edge."""
        out: IntArray = np.cumsum(self.poly_count) - self.poly_count
        return out

    @cached_property
    def normal(self) -> Coords:
        """Unit normal of every edge (pointing to the material side)."""
        f = self.b - self.a
        out: Coords = np.stack([-f[:, 1], f[:, 0]], axis=1) / np.hypot(f[:, 0], f[:, 1])[:, None]
        return out

    @cached_property
    def _outer(self) -> tuple[IntArray, IntArray]:
        # Each obstacle's outer ring is its first ring: its first vertex and length.
        ring_start = np.cumsum(self.ring_len) - self.ring_len
        outer = np.cumsum(self.per_ob) - self.per_ob
        return ring_start[outer], self.ring_len[outer]

    @cached_property
    def centre(self) -> Coords:
        """Per obstacle: the centre of a circle that contains it."""
        o_start, _ = self._outer
        ea = self.a
        out: Coords = (np.minimum.reduceat(ea, o_start) + np.maximum.reduceat(ea, o_start)) / 2
        return out

    @cached_property
    def radius(self) -> FloatArray:
        """Per obstacle: the radius of that circle."""
        o_start, o_len = self._outer
        o_poly = np.repeat(np.arange(len(self.per_ob)), o_len)
        o_first = np.cumsum(o_len) - o_len
        o_pts = self.a[np.repeat(o_start - o_first, o_len) + np.arange(int(o_len.sum()))]
        dist = np.hypot(*(o_pts - self.centre[o_poly]).T)
        out: FloatArray = np.maximum.reduceat(dist, o_first)
        return out

    @cached_property
    def padded(self) -> FloatArray:
        """Per obstacle: all its corners, padded to one length by repeating the last."""
        count, start = self.poly_count, self.poly_start
        width = int(count.max())
        col = np.minimum(np.arange(width)[None, :], count[:, None] - 1)
        out: FloatArray = self.a[start[:, None] + col]
        return out


def obstacle_edges(obstacles: tuple[MergedObstacle, ...], *, tolerance: float) -> ObstacleEdges:
    """Flatten the obstacles' rings into edge arrays grouped by obstacle.

    Parameters
    ----------
    obstacles : tuple of MergedObstacle
    tolerance : float
        A corner that turns by less than this (as a distance) is not convex.

    Returns
    -------
    ObstacleEdges
    """
    rings = [ring for ob in obstacles for ring in ob.rings]
    per_ob = np.array([len(ob.rings) for ob in obstacles], dtype=np.int64)
    if not rings:
        z = np.zeros((0, 2))
        zi = np.zeros(0, dtype=np.int64)
        return ObstacleEdges(z, z, z, np.zeros(0, dtype=bool), per_ob, zi)
    # One concatenation and index arithmetic instead of two np.roll per ring: a union
    # of corridors has dozens of rings, and it is flattened once per accepted path.
    ring_len = np.array([len(r) for r in rings], dtype=np.int64)
    ring_start = np.cumsum(ring_len) - ring_len
    ring_end = ring_start + ring_len - 1
    ea = np.concatenate(rings)
    k = np.arange(len(ea))
    nxt = k + 1
    nxt[ring_end] = ring_start
    prv = k - 1
    prv[ring_start] = ring_end
    eb, ep = ea[nxt], ea[prv]
    base = np.hypot(*(eb - ep).T)
    turn = cross(ea - ep, eb - ea) / np.where(base > 0, base, 1.0)
    return ObstacleEdges(ea, eb, ep, turn > tolerance, per_ob, ring_len)


@dataclass(frozen=True)
class VisibilityGraph:
    """The visibility graph: nodes, undirected weighted edges, and edge ownership.

    Attributes
    ----------
    coords : (n, 2) ndarray
        Node positions.  Nodes ``0 .. n_corners - 1`` are obstacle corners; robot ``r``
        has its source at node ``n_corners + 2 r`` and destination at ``n_corners + 2 r + 1``.
    edges : (m, 2) ndarray of int
        Node pairs ``i < j``, sorted.
    weights : (m,) ndarray of float
        Euclidean lengths.
    owner : (m,) ndarray of int
        ``-1`` for corner-corner edges, else the robot whose endpoint the edge touches.
    n_corners : int
    prev, next : (n, 2) ndarray or None
        The ring neighbours of each corner node (NaN for robot endpoints), which the
        tangency test of new edges needs.
    """

    coords: Coords
    edges: IntArray
    weights: FloatArray
    owner: IntArray
    n_corners: int
    prev: Coords | None = None
    next: Coords | None = None

    def source_node(self, robot: int) -> int:
        """Return the node of robot ``robot``'s source."""
        return self.n_corners + 2 * robot

    def destination_node(self, robot: int) -> int:
        """Return the node of robot ``robot``'s destination."""
        return self.n_corners + 2 * robot + 1


def _tangent(u: FloatArray, v: FloatArray, p: FloatArray, q: FloatArray, tol: float) -> BoolArray:
    """Tell where line ``uv`` has corner neighbours ``p`` and ``q`` on one (closed) side."""
    d = v - u
    ld = np.hypot(d[:, 0], d[:, 1])
    sp = cross(d, p - u) / ld
    sq = cross(d, q - u) / ld
    return ~(((sp < -tol) & (sq > tol)) | ((sp > tol) & (sq < -tol)))  # type: ignore[no-any-return]


def _blocked(
    u: FloatArray,
    v: FloatArray,
    boxes: EnvelopeIndex,
    edges: ObstacleEdges,
    region: Region,
    tol: float,
) -> BoolArray:
    """Tell where segment ``u[k] v[k]`` meets the interior of some obstacle."""
    k = len(u)
    blocked = np.zeros(k, dtype=bool)
    d = v - u
    ld = np.hypot(d[:, 0], d[:, 1])
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / ld[:, None]
    seg, pol = boxes.pairs(u, v)
    # Keep only obstacles whose bounding circle the segment comes near.
    rel = edges.centre[pol] - u[seg]
    along = np.einsum("ij,ij->i", rel, d[seg]) / ld[seg]
    reach = edges.radius[pol] + tol
    near = (np.abs(np.einsum("ij,ij->i", rel, normal[seg])) <= reach) & (along >= -reach)
    near &= along <= ld[seg] + reach
    seg, pol = seg[near], pol[near]
    # Keep only obstacles with corners strictly on both sides of the segment's line:
    # a line that leaves all corners on one (closed) side cannot enter the interior.
    proj = np.einsum("ijk,ik->ij", edges.padded[pol] - u[seg][:, None, :], normal[seg])
    straddle = (proj.max(axis=1) > tol) & (proj.min(axis=1) < -tol)
    seg, pol = seg[straddle], pol[straddle]
    if len(seg) == 0:
        return blocked
    counts = edges.poly_count[pol]
    rows = np.repeat(np.arange(len(seg)), counts)
    offsets = np.arange(len(rows)) - np.repeat(np.cumsum(counts) - counts, counts)
    e = edges.poly_start[pol][rows] + offsets
    s = seg[rows]
    uu, nn = u[s], normal[s]
    a = edges.a[e]
    oa = np.einsum("ij,ij->i", a - uu, nn)
    ob = np.einsum("ij,ij->i", edges.b[e] - uu, nn)
    m = edges.normal[e]
    ou = np.einsum("ij,ij->i", uu - a, m)
    ov = np.einsum("ij,ij->i", v[s] - a, m)
    proper = (((oa > tol) & (ob < -tol)) | ((oa < -tol) & (ob > tol))) & (
        ((ou > tol) & (ov < -tol)) | ((ou < -tol) & (ov > tol))
    )
    blocked[s[proper]] = True
    # Vertices lying on the open segment cut it into pieces (see module docstring).
    on = np.flatnonzero(np.abs(oa) <= tol)
    on = on[~blocked[s[on]]]
    ta = np.einsum("ij,ij->i", a[on] - uu[on], d[s[on]]) / ld[s[on]]
    inner = (ta > tol) & (ta < ld[s[on]] - tol)
    on, ta = on[inner], ta[inner]
    open_ = np.flatnonzero(~blocked)
    cut_seg = np.concatenate([s[on], open_, open_])
    cut_t = np.concatenate([ta / ld[s[on]], np.zeros(len(open_)), np.ones(len(open_))])
    order = np.lexsort((cut_t, cut_seg))
    cut_seg, cut_t = cut_seg[order], cut_t[order]
    same = cut_seg[1:] == cut_seg[:-1]
    mid_seg = cut_seg[1:][same]
    mid_t = 0.5 * (cut_t[1:][same] + cut_t[:-1][same])
    points = u[mid_seg] + mid_t[:, None] * d[mid_seg]
    inside = region.strictly_contains(points, tolerance=tol)
    blocked[mid_seg[inside]] = True
    return blocked


class ObstacleSet:
    """Obstacles prepared for exact "does this segment meet an interior" queries.

    Parameters
    ----------
    obstacles : tuple of MergedObstacle
    tolerance : float
        The problem's linear tolerance.
    extent : tuple of four float, optional
        Where segments will be asked about (default: the obstacles' bounding box).
    """

    def __init__(
        self,
        obstacles: tuple[MergedObstacle, ...],
        tolerance: float,
        extent: tuple[float, float, float, float] | None = None,
    ) -> None:
        self.obstacles = obstacles
        self.tolerance = tolerance
        self.edges = obstacle_edges(obstacles, tolerance=tolerance)
        if obstacles and extent is None:
            lo, hi = self.edges.a.min(axis=0), self.edges.a.max(axis=0)
            extent = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
        self._extent = extent
        self._stop_memo: tuple[BoolArray, FloatArray] | None = None

    def prepare(self) -> ObstacleSet:
        """Build the grid and the region now (a set shared by many plans); return it."""
        _ = self._grid, self._region
        return self

    # The region, the envelope index and the grid are built on first use: the lanes
    # make two sets per accepted corridor and ask each only some of the questions.
    @cached_property
    def _region(self) -> Region:
        return Region(self.obstacles)

    @cached_property
    def _boxes(self) -> EnvelopeIndex:
        return EnvelopeIndex(self.obstacles)

    @cached_property
    def _grid(self) -> EdgeGrid | None:
        if not self.obstacles or self._extent is None:
            return None
        return EdgeGrid(self.edges.a, self.edges.b, self.tolerance, self._extent)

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
        stop: BoolArray | None = None,
    ) -> tuple[IntArray, IntArray]:
        """Return the visible pairs ``(i, j)`` of ``u[i]``, ``v[j]``, tangent at both ends.

        Parameters
        ----------
        u, u_prev, u_next, v, v_prev, v_next : (k, 2) ndarray of float
            Points and their ring neighbours (NaN for a point that is no corner).  Pass
            the same array as ``u`` and ``v`` for the pairs of one set (``i < j`` only).
        cull : bool, optional
            Whether the kernel skips the pairs it finds certainly hidden before the exact
            test (:meth:`nipath.kernels.EdgeGrid.cross_edges`; the same result).
        stop : (m,) ndarray of bool, optional
            One flag per edge of :attr:`edges`, where its start vertex is a graph node:
            leave out a pair whose open segment passes such a node cleanly (on the
            segment's line to rounding, its neighbours clearly on one side or on it).

        Returns
        -------
        i, j : (k,) ndarray of int
        """
        if self._grid is None:
            i = np.repeat(np.arange(len(u)), len(v))
            j = np.tile(np.arange(len(v)), len(u))
            ok = np.hypot(*(u[i] - v[j]).T) > self.tolerance
            if u is v:
                ok &= j > i
            i, j = i[ok], j[ok]
            ok = tangent_pairs(
                u[i], u_prev[i], u_next[i], v[j], v_prev[j], v_next[j], self.tolerance
            )
            return i[ok].astype(np.int64), j[ok].astype(np.int64)
        before = None if stop is None else self._stop_vertices(stop)
        return self._grid.cross_edges(u, u_prev, u_next, v, v_prev, v_next, cull=cull, stop=before)

    def blocked(self, u: Coords, v: Coords, *, stop: BoolArray | None = None) -> BoolArray:
        """Tell which segments ``u[k] v[k]`` meet the interior of some obstacle.

        Parameters
        ----------
        u, v : (k, 2) ndarray of float
        stop : (m,) ndarray of bool, optional
            As in :meth:`cross_edges`: a segment whose open interior passes cleanly
            through the start vertex of a flagged edge (a graph node) counts as
            blocked too.

        Returns
        -------
        (k,) ndarray of bool
        """
        if self._grid is None:
            return np.zeros(len(u), dtype=bool)
        before = None if stop is None else self._stop_vertices(stop)
        if before is None or not len(before):
            return self._grid.blocked(u, v)
        return self._grid.blocked(u, v, stop=before)

    def _stop_vertices(self, stop: BoolArray) -> FloatArray:
        """Per edge, the ring vertex before its start where ``stop`` flags it (else NaN).

        The kernels test how cleanly a segment passes a node: they need the node's ring
        neighbours (the one after is its edge's end).  Empty when nothing is flagged.
        Read-only flags (the lanes freeze theirs once made, and ask with them again and
        again) keep their answer.
        """
        memo = self._stop_memo
        if memo is not None and memo[0] is stop:
            return memo[1]
        flags = np.asarray(stop, dtype=bool)
        if flags.any():
            before: FloatArray = np.where(flags[:, None], self.edges.prev, np.nan)
        else:
            before = np.zeros((0, 2))
        if isinstance(stop, np.ndarray) and not stop.flags.writeable:
            self._stop_memo = (stop, before)
        return before

    def blocked_numpy(self, u: Coords, v: Coords) -> BoolArray:
        """Run the same test vectorised over bounding-box pairs (the kernel's test oracle)."""
        out = np.zeros(len(u), dtype=bool)
        if not self.obstacles:
            return out
        for lo in range(0, len(u), _CHUNK):
            sl = slice(lo, lo + _CHUNK)
            out[sl] = _blocked(u[sl], v[sl], self._boxes, self.edges, self._region, self.tolerance)
        return out

    def region_geometry(self) -> BaseGeometry | None:
        """Return the obstacles as one shapely geometry (None if there are none)."""
        return self._region.geometry

    def inside(self, points: Coords) -> BoolArray:
        """Tell which points lie strictly inside an obstacle.

        Parameters
        ----------
        points : (k, 2) ndarray of float

        Returns
        -------
        (k,) ndarray of bool
        """
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        grid = self._grid
        if grid is None:
            return np.zeros(len(points), dtype=bool)
        # The grid's compiled even-odd test, which the segment queries build anyway:
        # preparing a GEOS polygon for each corridor's few questions cost more.  Only
        # points outside the grid's extent ask the region.
        verdict = grid.inside(points)
        out: BoolArray = verdict == 1
        far = np.flatnonzero(verdict < 0)
        if len(far):
            out[far] = self._region.strictly_contains(points[far], tolerance=self.tolerance)
        return out


def tangent_pairs(
    u: Coords, u_prev: Coords, u_next: Coords, v: Coords, v_prev: Coords, v_next: Coords, tol: float
) -> BoolArray:
    """Tell which segments ``u v`` are tangent at both ends (NaN neighbours: always).

    Parameters
    ----------
    u, u_prev, u_next, v, v_prev, v_next : (k, 2) ndarray of float
        The two ends and their corners' ring neighbours.
    tol : float

    Returns
    -------
    (k,) ndarray of bool
    """
    return _tangent(u, v, u_prev, u_next, tol) & _tangent(v, u, v_prev, v_next, tol)


@dataclass(frozen=True)
class MapGraph:
    """The part of the visibility graph that depends on the map alone.

    Built once per map (:mod:`nipath.mapcache` keeps it) and shared by every request:
    :func:`build_visibility_graph` adds the robots' endpoints to it and copies what it
    returns, so nothing here is ever changed.

    Attributes
    ----------
    static : ObstacleSet
        The obstacles, with a grid over the corners and the bounds (robots' endpoints
        lie in the bounds; without bounds, endpoints outside the corners' box take the
        kernel's plain loop: the same answers).
    keep : (m,) ndarray of bool
        Per obstacle edge, whether its start vertex is a node (convex, in the bounds).
    cv, cp, cq : (c, 2) ndarray of float
        The corner nodes and their ring neighbours before and after.
    ki, kj : (k,) ndarray of int
        The visible corner pairs, tangent at both ends.
    stop : (m,) ndarray of bool or None
        What the pairs were found with (see ``through_nodes`` and ``chains``).
    through_nodes, chains : bool
        The variant this is.
    """

    static: ObstacleSet
    keep: BoolArray
    cv: Coords
    cp: Coords
    cq: Coords
    ki: IntArray
    kj: IntArray
    stop: BoolArray | None
    through_nodes: bool
    chains: bool


def map_graph(
    obstacles: tuple[MergedObstacle, ...],
    *,
    bounds: tuple[float, float, float, float] | None,
    tolerance: Tolerance,
    through_nodes: bool = True,
    chains: bool = True,
) -> MapGraph:
    """Build the map's part of the visibility graph: corners and their visible pairs.

    Parameters
    ----------
    obstacles, bounds, tolerance, through_nodes, chains
        As for :func:`build_visibility_graph`.

    Returns
    -------
    MapGraph
        Read-only arrays.
    """
    tol = tolerance.linear
    edges = obstacle_edges(obstacles, tolerance=tol)
    keep = edges.convex.copy()
    if bounds is not None:
        x0, y0, x1, y1 = bounds
        ca = edges.a
        keep &= (ca[:, 0] >= x0) & (ca[:, 0] <= x1) & (ca[:, 1] >= y0) & (ca[:, 1] <= y1)
    corner = np.flatnonzero(keep)
    cp, cq, cv = edges.prev[corner], edges.b[corner], edges.a[corner]
    # The grid spans the corners and the bounds, where every endpoint of a request
    # lies: a map-only extent, so that the grid serves every request on the map.
    box = [cv] if len(cv) else []
    if bounds is not None:
        box.append(np.array([bounds[:2], bounds[2:]], dtype=float))
    extent = None
    if box:
        pts = np.concatenate(box)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        extent = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    static = ObstacleSet(obstacles, tol, extent)
    # Corner pairs: tangency and visibility in one compiled loop, memory linear.  The
    # pairs through a node come from chains of the others when asked (the kernel stops
    # a segment at the first node it passes cleanly, which costs nothing to reject).
    derive = through_nodes and chains
    stop = None if through_nodes and not derive else keep
    ki, kj = static.cross_edges(cv, cp, cq, cv, cp, cq, stop=stop)
    for arr in (keep, cv, cp, cq, ki, kj):
        arr.setflags(write=False)
    return MapGraph(static, keep, cv, cp, cq, ki, kj, stop, through_nodes, chains)


def build_visibility_graph(
    obstacles: tuple[MergedObstacle, ...],
    sources: Coords,
    destinations: Coords,
    *,
    bounds: tuple[float, float, float, float] | None,
    tolerance: Tolerance,
    through_nodes: bool = True,
    chains: bool = True,
    base: MapGraph | None = None,
) -> VisibilityGraph:
    """Build the reduced visibility graph of docs/design.md §2.2.

    Parameters
    ----------
    obstacles : tuple of MergedObstacle
    sources, destinations : (r, 2) ndarray of float
        Robot endpoints, in robot order.
    bounds : tuple of four float or None
        Corners outside the bounds are not nodes.
    tolerance : Tolerance
    through_nodes : bool, default True
        Whether an edge may pass through a third node (corners in a row along an
        aisle).  ``False`` leaves such an edge out: the edges between consecutive
        nodes make the same way, shortest-path lengths are the same, and a floor of
        racks in rows has a third of the edges (the lanes strategy's graph).
    chains : bool, default True
        With ``through_nodes``, find the edges through nodes from that smaller graph
        (:func:`nipath.kernels.chain_pairs`: a pair beyond a corner passed cleanly is
        visible iff the edges along its line are) instead of testing each pair: the
        same edges, in the same order (``tests/property/test_graph_chains.py``), for
        a fraction of the cost where corners stand in rows; where a corner lies near
        a pair's line but not clearly on or off it, every pair is tested after all.
        False tests every pair.
    base : MapGraph, optional
        The map's part, from :func:`map_graph` with these same obstacles, bounds,
        tolerance, ``through_nodes`` and ``chains`` (a cache's); built here if not
        given.  The graph is the same either way.

    Returns
    -------
    VisibilityGraph

    Notes
    -----
    Corner pairs and endpoint-corner pairs are enumerated, tested for tangency and
    for visibility in one compiled loop (:meth:`nipath.kernels.EdgeGrid.cross_edges`):
    O(c^2 + r c) pairs (``c`` convex corners, ``r`` robots) on small maps, and on big
    ones each node tries only the nodes that obstacle edges near it do not certainly
    hide (the same edges; random convex floors grow as obstacles^1.4).  The corner
    pairs depend on the map alone (:func:`map_graph`).

    Examples
    --------
    >>> from nipath.geometry import merge_obstacles
    >>> sq = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> obs = merge_obstacles([sq], tolerance=1e-9)
    >>> g = build_visibility_graph(obs, np.array([[-1., 1.]]), np.array([[3., 1.]]),
    ...                            bounds=None, tolerance=Tolerance(10.0))
    >>> len(g.coords), len(g.edges)
    (6, 8)
    """
    tol = tolerance.linear
    if base is None:
        base = map_graph(
            obstacles, bounds=bounds, tolerance=tolerance, through_nodes=through_nodes,
            chains=chains,
        )  # fmt: skip
    static, stop = base.static, base.stop
    cv, cp, cq = base.cv, base.cp, base.cq
    derive = through_nodes and chains
    nc = len(cv)
    r = len(sources)
    robot_pts = np.empty((2 * r, 2))
    robot_pts[0::2] = sources
    robot_pts[1::2] = destinations
    coords = np.concatenate([cv, robot_pts])
    ki, kj = base.ki, base.kj
    cand_i: list[IntArray] = []
    cand_j: list[IntArray] = []
    if nc:
        # Robot endpoints to corners: tangency at the corner end, then visibility, in
        # the same compiled loop.
        nan = np.full_like(robot_pts, np.nan)
        # Writable copies: the kernels are compiled for writable arrays (a read-only
        # one is another type to numba, compiled again in the request).
        pi, ci = static.cross_edges(robot_pts, nan, nan, cv.copy(), cp.copy(), cq.copy(), stop=stop)
        ki = np.concatenate([ki, ci])
        kj = np.concatenate([kj, nc + pi])
    own = np.arange(r)
    cand_i.append(nc + 2 * own)
    cand_j.append(nc + 2 * own + 1)
    ci_all = np.concatenate(cand_i).astype(np.int64)
    cj_all = np.concatenate(cand_j).astype(np.int64)
    visible = ~static.blocked(coords[ci_all], coords[cj_all])
    ci_all = np.concatenate([ki, ci_all])
    cj_all = np.concatenate([kj, cj_all])
    visible = np.concatenate([np.ones(len(ki), dtype=bool), visible])
    ei, ej = ci_all[visible], cj_all[visible]
    nan = np.full((2 * r, 2), np.nan)
    prev, nxt = np.concatenate([cp, nan]), np.concatenate([cq, nan])
    if derive:
        found = chain_pairs(coords, prev, nxt, np.stack([ei, ej], axis=1), nc, tol)
        if found is None:
            # Corners drifting round a line (turned rows far from the origin): test
            # every pair.
            return build_visibility_graph(
                obstacles, sources, destinations, bounds=bounds, tolerance=tolerance,
                chains=False,
            )  # fmt: skip
        di, dj = found
        # As between the robots' endpoints there: a robot's own pair only.
        mine = (di < nc) | ((di - nc) // 2 == (dj - nc) // 2)
        n = len(coords)
        key = np.unique(np.concatenate([ei * n + ej, di[mine] * n + dj[mine]]))
        ei, ej = key // n, key % n
    order = np.lexsort((ej, ei))
    ei, ej = ei[order], ej[order]
    w = np.hypot(*(coords[ej] - coords[ei]).T)
    owner = np.where(ej >= nc, (ej - nc) // 2, -1).astype(np.int64)
    return VisibilityGraph(coords, np.stack([ei, ej], axis=1), w, owner, nc, prev, nxt)
