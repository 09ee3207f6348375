"""Lanes: an accepted path's corridor becomes an obstacle, and the graph grows round it.

The thesis says that "the path which is created first will act as a new obstacle for
subsequent source-destination pairs".  Its Stage I deletes every graph edge near an
accepted path instead, which closes a whole aisle to everyone after the first robot
that used it, and leaves no node from which a later robot could go round the end of
an earlier path.  Here the path itself is the obstacle:

* The corridor holds every point within the spacing ``s`` of the exact smoothed path
  (``2 * robot_radius + clearance``, or :data:`LANE_GAP_REL` of the map when that is 0).
  It is the buffer of the path's samples, widened by their chord error and by the
  simplification that keeps its corners few, so it is conservative.  Its two ends are
  discs of radius ``R + s`` where there is room, so that a later robot can turn round
  them within its turning radius, and it never swallows another robot's endpoint: a
  pocket is cut round any endpoint it would reach, outside the true ``s``-band.
* The roadmap is updated in place: edges that enter the corridor die, nodes it covers
  die, and its convex corners become nodes with an edge to every node they see
  (tangent edges only, as in :mod:`nipath.visibility`).
* The collision check and the verifier remain the judges; lanes only change what the
  search sees.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from nipath._types import BoolArray, Coords, FloatArray, IntArray
from nipath.geometry import Tolerance, obstacles_from_geometry, point_segment_distance
from nipath.pieces import Piece, sample_path
from nipath.visibility import ObstacleSet, VisibilityGraph

__all__ = ["LANE_GAP_REL", "Roadmap", "corridor", "footprint", "lane_spacing"]

#: Spacing of lanes for point robots (robot_radius = clearance = 0), times the map's extent.
LANE_GAP_REL = 1e-3
#: Chord error of the path's samples and the corridor's simplification, times the spacing.
_SAMPLE_OF_SPACING = 0.02
_SIMPLIFY_OF_SPACING = 0.05
#: Vertices per quarter circle of the end discs: few, so that a corridor adds few
#: graph nodes.
_QUAD_SEGS = 2
_END_CHORD = float(np.cos(np.pi / (4 * _QUAD_SEGS)))
#: How far a corridor's mitred corner may reach, in buffer radii, before GEOS cuts it
#: square (still outside the round join it replaces: the cut is that far out).
_MITRE_LIMIT = 2.0
#: Where a pocket is cut round an endpoint, the corridor keeps the band of radius
#: ``(1 - _BAND_INSET) s`` round samples of the path within ``_BAND_OF_SPACING s``: it
#: reaches less than ``s`` from the path, so an endpoint at the spacing itself (two
#: robots may start exactly ``s`` apart) stays outside; the collision check judges the
#: sliver left open.
_BAND_INSET = 1e-3
_BAND_OF_SPACING = 1e-4
#: Vertices per quarter circle of that band's round ends.
_BAND_QUAD_SEGS = 4
#: Dead roadmap edges tolerated before they are dropped (and at least as many as live).
_COMPACT_MIN = 4096
#: Corridors asked about one by one before they are merged into one obstacle set.
_MERGE_EVERY = 8


#: A lane runs past a corridor's end where the end is nearer to it than to either of its
#: own endpoints, by this share.
_LANE_INSIDE = 1e-3
#: ... and runs alongside the path there: within this cosine of its heading.
_LANE_ALONG = 0.8


def lane_spacing(separation: float, tolerance: Tolerance) -> float:
    """Return the corridor half-width: the robots' separation, or a small gap if that is 0.

    Parameters
    ----------
    separation : float
        ``2 * robot_radius + clearance``.
    tolerance : Tolerance

    Returns
    -------
    float

    Examples
    --------
    >>> lane_spacing(0.0, Tolerance(1000.0)), lane_spacing(2.5, Tolerance(1000.0))
    (1.0, 2.5)
    """
    return separation if separation > 0 else LANE_GAP_REL * tolerance.scale


def corridor(
    pieces: tuple[Piece, ...],
    *,
    spacing: float,
    cap: float,
    keep_out: Coords,
    tolerance: Tolerance,
    material: BaseGeometry | None = None,
    keep_lines: FloatArray | None = None,
) -> Polygon:
    """Return the corridor of a path: a polygon holding every point within ``spacing``.

    Parameters
    ----------
    pieces : tuple of Piece
        The exact path.
    spacing : float
        ``s``: the corridor contains the closed ``s``-neighbourhood of the path.
    cap : float
        Radius of the discs at both ends (``R + s``), reduced where another robot's
        endpoint is nearer; never below ``spacing``.
    keep_out : (k, 2) ndarray of float
        Other robots' endpoints: the corridor never contains one.
    tolerance : Tolerance
    material : shapely geometry, optional
        The map's obstacles (and walls): an end disc stops short of them, so that it
        does not close the way round the end of the path.
    keep_lines : (k, 2, 2) ndarray of float, optional
        Straight lines (source to destination) of robots still to come.  One that
        runs past an end alongside the path (the end nearer to it than to its own
        endpoints, its direction within about 37 degrees of the path's there) and
        passes the path by (outside its band) is left a spacing clear by the end
        discs too, or as much as the band allows: a robot on a parallel lane beside
        the start of an earlier one goes straight on, where a disc of ``R + s`` across
        its lane sent it round, or nowhere.  A line that crosses the path, or runs
        across it near an end, keeps the disc, which is there for the way round the
        end.

    Returns
    -------
    shapely Polygon
        Without holes (a path that encloses free space encloses it for good).

    Examples
    --------
    >>> from nipath.pieces import Piece
    >>> line = (Piece("line", np.array([[0., 0.], [10., 0.]])),)
    >>> c = corridor(line, spacing=1.0, cap=1.0, keep_out=np.zeros((0, 2)),
    ...              tolerance=Tolerance(10.0))
    >>> c.contains(shapely.Point(5.0, 0.99)), c.contains(shapely.Point(5.0, 1.2))
    (True, False)
    """
    err = _SAMPLE_OF_SPACING * spacing
    simp = _SIMPLIFY_OF_SPACING * spacing
    pts = sample_path(pieces, err)
    line = LineString(pts) if len(pts) > 1 else shapely.Point(pts[0])
    # Douglas-Peucker moves the boundary by at most ``simp``, so buffering that much
    # further first keeps the whole (s + err)-band inside.  Mitred joins and square
    # caps lie outside the round ones, so the radius needs no allowance for chords
    # cutting inside circles (which made a corridor 16 % wider than the spacing along
    # its straight runs, and swallowed endpoints there a robot could leave from).
    reach = spacing + err + simp
    shape: BaseGeometry = line.buffer(
        reach, cap_style="flat", join_style="mitre", mitre_limit=_MITRE_LIMIT
    ).simplify(simp)
    ends = np.array([pts[0], pts[-1]])
    if len(keep_out):
        gap = np.min(
            np.hypot(*(ends[:, None, :] - keep_out[None, :, :]).transpose(2, 0, 1)), axis=1
        )
    else:
        gap = np.full(2, np.inf)
    # A disc of radius r at an end keeps another endpoint at distance g outside if
    # r < g - s: that endpoint's own robot must still have room to leave.
    if material is not None and not material.is_empty:
        room = shapely.distance(material, shapely.points(ends)) - 2.0 * spacing
        gap = np.minimum(gap, room + 2.0 * spacing)
    if keep_lines is not None and len(keep_lines):
        # Only lanes that run past an end (its nearest point inside the lane, not at
        # the lane's own endpoint, which keep_out already holds off) within a disc's
        # reach of it; vectorised first, since the path's distance to every lane of a
        # wave would cost a GEOS call each.
        a, b = keep_lines[None, :, 0], keep_lines[None, :, 1]
        at = ends[:, None, :]
        beside = point_segment_distance(at, a, b)
        tips = np.minimum(
            np.hypot(*(at - a).transpose(2, 0, 1)), np.hypot(*(at - b).transpose(2, 0, 1))
        )
        past = (beside < cap + 2.0 * spacing) & (beside < (1.0 - _LANE_INSIDE) * tips)
        # ... and alongside the path there (a lane across it, even clear of it, can
        # bend round the disc; one beside it has no room to).
        last = len(pts) - 1
        heading = np.array([pts[min(1, last)] - pts[0], pts[-1] - pts[max(last - 1, 0)]])
        lane_dir = keep_lines[:, 1] - keep_lines[:, 0]
        dot = np.abs(heading @ lane_dir.T)
        norms = np.hypot(*heading.T)[:, None] * np.hypot(*lane_dir.T)[None, :]
        past &= dot >= _LANE_ALONG * np.maximum(norms, np.finfo(float).tiny)
        near = np.flatnonzero(past.any(axis=0))
        if len(near):
            lanes = shapely.linestrings(keep_lines[near])
            passing = shapely.distance(lanes, line) > reach
            if passing.any():
                # The disc then reaches at most beside - s: a spacing short of the lane.
                exact = shapely.distance(shapely.points(ends)[:, None], lanes[passing][None, :])
                exact = np.where(past[:, near[passing]], exact, np.inf)
                gap = np.minimum(gap, exact.min(axis=1) + spacing)
    radii = np.clip(np.minimum(cap, gap - 2.0 * spacing), spacing, None)
    # The discs' chords cut inside their circles by cos(pi / (4 q)): no smaller than
    # that radius over the cosine, a disc holds the band's round end.
    radii = np.maximum(radii, reach / _END_CHORD)
    band = shape
    shape = _with_ends(band, ends, radii)
    if len(keep_out) and (radii > reach / _END_CHORD).any() and _encloses(shape, keep_out):
        # A wide end disc that closes the path's own loop would shut another robot's
        # endpoint in (the way round the end, which the disc is for, is then no way
        # out): the ends keep only what the band needs.
        shape = _with_ends(band, ends, np.full(2, reach / _END_CHORD))
    close: Coords = np.zeros((0, 2))
    if len(keep_out):
        close = keep_out[shapely.dwithin(shape, shapely.points(keep_out), 2.0 * spacing)]
    inner = (1.0 - _BAND_INSET) * spacing
    pocket = 2.0 * (err + simp) + tolerance.margin
    beside = _lanes_beside(line, keep_lines, inner - err, reach + pocket)
    if len(close) or len(beside):
        # The band from finer samples, a little inside the spacing: every endpoint (at
        # least about s from the path, or the path was not accepted) is left out, and
        # so is every lane of a robot still to come that passes the path by.
        fine = _BAND_OF_SPACING * spacing
        tight = sample_path(pieces, fine)
        trace = LineString(tight) if len(tight) > 1 else shapely.Point(tight[0])
        band = trace.buffer(inner, cap_style="flat", join_style="mitre", mitre_limit=_MITRE_LIMIT)
        # Round ends (a square one would reach 1.4 s out), inscribed in the inner
        # radius, with few vertices: where a pocket meets them they become the
        # corridor's boundary, and every convex vertex there a graph node.
        tips = shapely.points(np.array([tight[0], tight[-1]]))
        band = shapely.unary_union([band, *shapely.buffer(tips, inner, quad_segs=_BAND_QUAD_SEGS)])
        # Cut a pocket round each nearby endpoint, and a strip along each such lane,
        # but only outside the true band.  Few vertices: every convex one a pocket
        # leaves becomes a graph node.
        holes = list(shapely.buffer(shapely.points(close), pocket + spacing, quad_segs=_QUAD_SEGS))
        # A lane that runs at the spacing from the path (robots docked side by side at
        # the least pitch 2 r + c) lay inside the corridor's margin, and its robot,
        # whose straight line was free, went round, or nowhere.
        holes += list(
            shapely.buffer(
                shapely.linestrings(beside), pocket, cap_style="flat", quad_segs=_QUAD_SEGS
            )
        )
        shape = shape.difference(shapely.unary_union(holes).difference(band))
    parts = list(getattr(shape, "geoms", [shape]))
    main = max(parts, key=lambda g: g.area)
    return Polygon(main.exterior)


def _lanes_beside(
    line: BaseGeometry, lanes: FloatArray | None, least: float, most: float
) -> FloatArray:
    """Return the lanes (k, 2, 2) that come within ``most`` of ``line`` but not ``least``."""
    if lanes is None or not len(lanes):
        return np.zeros((0, 2, 2))
    # Boxes first: a wave's lanes are many, and most are far from any one path.
    x0, y0, x1, y1 = line.bounds
    lo, hi = lanes.min(axis=1), lanes.max(axis=1)
    box = (lo[:, 0] <= x1 + most) & (hi[:, 0] >= x0 - most)
    box &= (lo[:, 1] <= y1 + most) & (hi[:, 1] >= y0 - most)
    cand: FloatArray = lanes[box]
    if not len(cand):
        return cand
    d = shapely.distance(shapely.linestrings(cand), line)
    out: FloatArray = cand[(d >= least) & (d <= most)]
    return out


def _with_ends(band: BaseGeometry, ends: Coords, radii: FloatArray) -> BaseGeometry:
    """Return ``band`` with a disc of each radius round each end."""
    # One call for both discs: the same GEOS buffers, without two round trips each.
    discs = shapely.buffer(shapely.points(ends), radii, quad_segs=_QUAD_SEGS)
    return shapely.unary_union([band, *discs])


def _encloses(shape: BaseGeometry, points: Coords) -> bool:
    """Whether some point lies in a hole of ``shape`` (room it closes round)."""
    holes = [Polygon(ring) for part in getattr(shape, "geoms", [shape]) for ring in part.interiors]
    if not holes:
        return False
    return bool(shapely.contains_xy(shapely.unary_union(holes), points[:, 0], points[:, 1]).any())


def footprint(centre: Coords, spacing: float) -> Polygon:
    """Return a square holding every point within ``spacing`` of a robot standing still.

    Parameters
    ----------
    centre : (2,) array_like of float
    spacing : float

    Returns
    -------
    shapely Polygon
        Four corners, so that it adds few graph nodes.

    Examples
    --------
    >>> footprint(np.array([0.0, 0.0]), 1.0).bounds
    (-1.0, -1.0, 1.0, 1.0)
    """
    x, y = float(centre[0]), float(centre[1])
    return shapely.box(x - spacing, y - spacing, x + spacing, y + spacing)


class Roadmap:
    """The visibility graph of one wave, growing round the corridors of accepted paths.

    Parameters
    ----------
    graph : VisibilityGraph
        The graph of the map alone.
    static : ObstacleSet
        The map's obstacles (walls included).
    tolerance : Tolerance
    bounds : tuple of four float or None
        Where a robot's centre may go; corners outside are not nodes.
    """

    def __init__(
        self,
        graph: VisibilityGraph,
        static: ObstacleSet,
        tolerance: Tolerance,
        bounds: tuple[float, float, float, float] | None,
    ) -> None:
        n = len(graph.coords)
        nan = np.full((n, 2), np.nan)
        self.coords = graph.coords.copy()
        self.prev = graph.prev.copy() if graph.prev is not None else nan
        self.next = graph.next.copy() if graph.next is not None else nan.copy()
        self.n_corners = graph.n_corners
        #: Robot endpoint nodes are ``n_corners .. n_base - 1``; corridor corners follow.
        self.n_base = n
        self.node_alive = np.ones(n, dtype=bool)
        # The edge columns live in buffers with room to grow (views of their first
        # ``_m`` rows are the public arrays): a roadmap gains edges some forty times a
        # plan, and copying every column each time was a tenth of the lanes' upkeep.
        self._m = 0
        self._cols: dict[str, np.ndarray[Any, Any]] = {}
        self._reset_columns(
            graph.edges.copy(),
            graph.weights.copy(),
            graph.owner.copy(),
            np.ones(len(graph.edges), dtype=bool),
            _boxes(graph.coords, graph.edges),
        )
        self._static = static
        self._tol = tolerance
        self._bounds = bounds
        #: The material added so far, in levels: level 0 holds one set per call, and
        #: every :data:`_MERGE_EVERY` sets of a level are merged into one set of the
        #: next (their union, since overlapping pieces must be one obstacle for the
        #: even-odd test), so each shape is merged a logarithmic number of times, not
        #: once per merge (800 corridors: the whole union redrawn 100 times was most of
        #: the plan).  A segment is blocked by the union iff it is blocked by one of
        #: the sets (up to a segment running exactly along two touching pieces' shared
        #: boundary).  Beside each set, per edge, whether its start is a node: a new
        #: edge through such a node is left out, as through the map's corners
        #: (``_stop``), since the two edges through the node make the same way.
        self._levels: list[list[tuple[BaseGeometry, ObstacleSet, BoolArray]]] = [[]]
        self._material_box: tuple[float, float, float, float] | None = None
        #: Where every node lies (the map's bounds hold every node, so every set's grid
        #: covers every query); None without bounds, where the grids span ``_open``, a
        #: box half as large again as what they must cover, and are all drawn again
        #: (``_regrid``) only when something falls outside it.
        self._fixed_extent: tuple[float, float, float, float] | None = None
        self._open: tuple[float, float, float, float] | None = None
        self._regrid = False
        if bounds is not None:
            lo, hi = self.coords.min(axis=0), self.coords.max(axis=0)
            self._fixed_extent = (
                min(float(lo[0]), bounds[0]),
                min(float(lo[1]), bounds[1]),
                max(float(hi[0]), bounds[2]),
                max(float(hi[1]), bounds[3]),
            )
        #: Rings of corridors and of their union already cleaned (see
        #: ``obstacles_from_geometry``): most of the union is unchanged by a corridor.
        self._pieces: dict[bytes, Coords] = {}
        #: Every edge's bounding box (x0, y0, x1, y1), kept as edges are appended, so
        #: that finding the edges near a new corridor reads no coordinates.
        # The map's corners that are nodes: a new edge through one of them is left
        # out, as in the map's graph (the two edges through the corner make the way).
        se = static.edges
        self._stop = se.convex & self._in_bounds(se.a)
        self._stop.flags.writeable = False
        self.added_nodes = 0
        self.added_edges = 0
        #: Bumped whenever the edge arrays change, so a search knows its adjacency is stale.
        self.version = 0

    @property
    def edges(self) -> IntArray:
        """(m, 2) node pairs, ``lo < hi``."""
        return self._cols["edges"][: self._m]

    @property
    def weights(self) -> FloatArray:
        """(m,) Euclidean lengths."""
        return self._cols["weights"][: self._m]

    @property
    def owner(self) -> IntArray:
        """(m,) the only robot whose searches may use the edge, or -1 for everyone."""
        return self._cols["owner"][: self._m]

    @property
    def alive(self) -> BoolArray:
        """(m,) whether the edge is still in the graph (dead ones wait for compaction)."""
        return self._cols["alive"][: self._m]

    @property
    def _box(self) -> FloatArray:
        # Every edge's bounding box (x0, y0, x1, y1).
        return self._cols["box"][: self._m]

    def _reset_columns(
        self, edges: IntArray, weights: FloatArray, owner: IntArray, alive: BoolArray,
        box: FloatArray,
    ) -> None:  # fmt: skip
        m = len(edges)
        cap = max(64, 2 * m)
        cols: dict[str, np.ndarray[Any, Any]] = {}
        for name, col in (
            ("edges", edges), ("weights", weights), ("owner", owner), ("alive", alive),
            ("box", box),
        ):  # fmt: skip
            buf = np.empty((cap, *col.shape[1:]), dtype=col.dtype)
            buf[:m] = col
            cols[name] = buf
        self._cols, self._m = cols, m

    def source_node(self, robot: int) -> int:
        """Return the node of robot ``robot``'s source."""
        return self.n_corners + 2 * robot

    def destination_node(self, robot: int) -> int:
        """Return the node of robot ``robot``'s destination."""
        return self.n_corners + 2 * robot + 1

    def add_corridor(self, shape: Polygon) -> None:
        """Make ``shape`` an obstacle: kill what enters it, connect its convex corners.

        Parameters
        ----------
        shape : shapely Polygon
        """
        self.add_obstacles([shape])

    def add_obstacles(self, shapes: list[Polygon]) -> None:
        """Make several shapes obstacles at once (corridors, or robots standing still).

        Parameters
        ----------
        shapes : list of shapely Polygon
            They may overlap each other and earlier ones: what counts is their union.
        """
        if not shapes:
            return
        tol = self._tol.linear
        added = shapely.unary_union(shapes)
        ax0, ay0, ax1, ay1 = added.bounds
        before = self._material_box
        if before is not None:
            ax0, ay0 = min(ax0, before[0]), min(ay0, before[1])
            ax1, ay1 = max(ax1, before[2]), max(ay1, before[3])
        self._material_box = (ax0, ay0, ax1, ay1)
        extent = self._extent()
        memo = self._pieces
        new_set = ObstacleSet(obstacles_from_geometry(added, tolerance=tol, memo=memo), tol, extent)
        # 1. Edges that enter the new material, and nodes inside it, are gone for good.
        x0, y0, x1, y1 = added.bounds
        box = self._box
        near = self.alive & (box[:, 0] <= x1) & (box[:, 2] >= x0)
        near &= (box[:, 1] <= y1) & (box[:, 3] >= y0)
        cand = np.flatnonzero(near)
        if len(cand):
            e = self.edges[cand]
            hit = new_set.blocked(self.coords[e[:, 0]], self.coords[e[:, 1]])
            self.alive[cand[hit]] = False
        # A node strictly inside the new material lies inside its bounding box.
        c = self.coords
        live = np.flatnonzero(
            self.node_alive & (c[:, 0] >= x0) & (c[:, 0] <= x1) & (c[:, 1] >= y0) & (c[:, 1] <= y1)
        )
        inside = new_set.inside(c[live])
        self.node_alive[live[inside]] = False
        self._compact()
        old = self._material_sets(extent)
        # Filled in below with the corners that become nodes.
        own_stop = np.zeros(len(new_set.edges.a), dtype=bool)
        self._levels[0].append((added, new_set, own_stop))
        # 2. The new convex corners in free space become nodes.  The cheap tests go
        #    first.
        edges = new_set.edges
        corner = np.flatnonzero(edges.convex)
        corner = corner[self._in_bounds(edges.a[corner])]
        corner = corner[~self._static.inside(edges.a[corner])]
        for done, _ in old:
            if not len(corner):
                break
            corner = corner[~done.inside(edges.a[corner])]
        own_stop[corner] = True
        # Frozen: the set's queries then keep the vertices these flags pick out.
        own_stop.flags.writeable = False
        if not len(corner):
            return
        first = len(self.coords)
        self.coords = np.concatenate([self.coords, edges.a[corner]])
        self.prev = np.concatenate([self.prev, edges.prev[corner]])
        self.next = np.concatenate([self.next, edges.b[corner]])
        self.node_alive = np.concatenate([self.node_alive, np.ones(len(corner), dtype=bool)])
        self.added_nodes += len(corner)
        self.version += 1
        # 3. Each new node gets an edge to every live node it sees (tangency and the
        #    map's obstacles in one compiled loop, then the lanes).
        new = np.arange(first, len(self.coords))
        live = np.flatnonzero(self.node_alive)
        # Not to the robots' endpoints: an edge there serves only that robot, and it is
        # made when the robot's turn comes (connect_endpoints), round every corridor
        # laid by then.  Made now, each new corner would see every robot still to come
        # (n^2 edges on an open floor, nearly all of them killed by later corridors).
        live = live[(live < self.n_corners) | (live >= self.n_base)]
        c = self.coords
        qi, qj = self._static.cross_edges(
            c[new],
            self.prev[new],
            self.next[new],
            c[live],
            self.prev[live],
            self.next[live],
            stop=self._stop,
        )
        i, j = new[qi], live[qj]
        keep = (j != i) & ~((j >= first) & (j < i))  # new-new pairs once
        i, j = i[keep], j[keep]
        for done, stop in (*old, (new_set, own_stop)):
            visible = ~done.blocked(c[i], c[j], stop=stop)
            i, j = i[visible], j[visible]
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        self._append(lo, hi)

    def connect_endpoints(self, robot: int) -> None:
        """Join ``robot``'s endpoints to every corner node they see, before its searches.

        The edges :meth:`add_obstacles` leaves out: the same set it would have left
        alive by now (an edge is alive iff it is tangent at its corner and visible past
        the map and everything added so far), made once, when needed.

        Parameters
        ----------
        robot : int
        """
        ends = np.array([self.source_node(robot), self.destination_node(robot)])
        ends = ends[self.node_alive[ends]]
        corners = np.flatnonzero(self.node_alive[self.n_base :]) + self.n_base
        if not len(ends) or not len(corners):
            return
        c = self.coords
        nan = np.full((len(ends), 2), np.nan)
        qi, qj = self._static.cross_edges(
            c[ends], nan, nan, c[corners], self.prev[corners], self.next[corners],
            stop=self._stop,
        )  # fmt: skip
        i, j = ends[qi], corners[qj]
        for done, stop in self._material_sets(self._extent()):
            visible = ~done.blocked(c[i], c[j], stop=stop)
            i, j = i[visible], j[visible]
        self._append(np.minimum(i, j), np.maximum(i, j))

    def add_waypoints(self, points: Coords, robot: int) -> IntArray:
        """Add free-space nodes whose edges only ``robot``'s searches may use.

        Parameters
        ----------
        points : (k, 2) ndarray of float
            Candidates; those outside the bounds or inside the map's obstacles or a
            corridor are left out.
        robot : int
            Owner of every edge at the new nodes.

        Returns
        -------
        (k',) ndarray of int
            The new nodes (remove them with :meth:`drop_nodes`).
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        pts = pts[self._in_bounds(pts)]
        if len(pts):
            pts = pts[~self._static.inside(pts)]
        sets = self._material_sets(self._extent(pts))
        for done, _ in sets:
            if len(pts):
                pts = pts[~done.inside(pts)]
        if not len(pts):
            return np.zeros(0, dtype=np.int64)
        first = len(self.coords)
        nan = np.full((len(pts), 2), np.nan)
        self.coords = np.concatenate([self.coords, pts])
        self.prev = np.concatenate([self.prev, nan])
        self.next = np.concatenate([self.next, nan])
        self.node_alive = np.concatenate([self.node_alive, np.ones(len(pts), dtype=bool)])
        self.version += 1
        new = np.arange(first, len(self.coords))
        live = np.flatnonzero(self.node_alive)
        # Not to other robots' endpoints: no path of this robot may pass them (left out
        # before the visibility tests, which cost the most).
        other = (live >= self.n_corners) & (live < self.n_base)
        other &= (live - self.n_corners) // 2 != robot
        live = live[~other]
        c = self.coords
        qi, qj = self._static.cross_edges(
            c[new], self.prev[new], self.next[new], c[live], self.prev[live], self.next[live],
            stop=self._stop,
        )  # fmt: skip
        i, j = new[qi], live[qj]
        keep = (j != i) & ~((j >= first) & (j < i))
        i, j = i[keep], j[keep]
        for done, stop in sets:
            visible = ~done.blocked(c[i], c[j], stop=stop)
            i, j = i[visible], j[visible]
        self._append(np.minimum(i, j), np.maximum(i, j), owner=robot)
        return new

    def drop_nodes(self, nodes: IntArray) -> None:
        """Remove nodes and every edge at them for good."""
        if not len(nodes):
            return
        self.node_alive[nodes] = False
        self.alive[np.isin(self.edges, nodes).any(axis=1)] = False
        self.version += 1

    def _material_sets(
        self, extent: tuple[float, float, float, float], *, force: bool = False
    ) -> list[tuple[ObstacleSet, BoolArray]]:
        """Return the obstacle sets of the material added before this call, with their stops.

        Full levels are merged first.  When the grids' extent has grown (a map without
        bounds), or with ``force``, everything is merged into one set drawn over
        ``extent``.  Beside each set: per edge, whether its start is a live node.
        """
        levels = self._levels
        if self._regrid or force:
            self._regrid = False
            entries = [e for level in levels for e in level]
            if entries:
                geoms = [g for g, _, _ in entries]
                union = geoms[0] if len(geoms) == 1 else shapely.unary_union(geoms)
                self._levels = [[], [self._merged_entry(union, extent)]]
        else:
            k = 0
            while k < len(levels) and len(levels[k]) >= _MERGE_EVERY:
                union = shapely.unary_union([g for g, _, _ in levels[k]])
                levels[k] = []
                if k + 1 == len(levels):
                    levels.append([])
                levels[k + 1].append(self._merged_entry(union, extent))
                k += 1
        # The largest sets first: they reject the most pairs.
        return [(s, stop) for level in reversed(self._levels) for _, s, stop in level]

    def _merged_entry(
        self, union: BaseGeometry, extent: tuple[float, float, float, float]
    ) -> tuple[BaseGeometry, ObstacleSet, BoolArray]:
        pieces = obstacles_from_geometry(union, tolerance=self._tol.linear, memo=self._pieces)
        merged = ObstacleSet(pieces, self._tol.linear, extent)
        starts = self._node_starts(merged)
        starts.flags.writeable = False
        return union, merged, starts

    def _node_starts(self, shapes: ObstacleSet) -> BoolArray:
        """Per edge of ``shapes``: whether its start is a live corner node (same bits)."""
        a = shapes.edges.a
        nodes = np.flatnonzero(self.node_alive[self.n_base :]) + self.n_base
        if not len(a) or not len(nodes):
            return np.zeros(len(a), dtype=bool)
        key = a[:, 0] + 1j * a[:, 1]
        node = self.coords[nodes]
        return np.isin(key, node[:, 0] + 1j * node[:, 1])

    def _extent(self, points: Coords | None = None) -> tuple[float, float, float, float]:
        """Return a box round every node, the material added and ``points``.

        Every query segment starts and ends at one of them, and an obstacle set's grid
        must cover its queries (a segment's cell walk starts in the cell of its start).
        With bounds, the box of the map's nodes and bounds holds every node there can
        be.
        """
        box = self._fixed_extent
        if box is None:
            lo, hi = self.coords.min(axis=0), self.coords.max(axis=0)
            if points is not None and len(points):
                lo, hi = np.minimum(lo, points.min(axis=0)), np.maximum(hi, points.max(axis=0))
            box = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
        m = self._material_box
        if m is not None:
            box = (min(box[0], m[0]), min(box[1], m[1]), max(box[2], m[2]), max(box[3], m[3]))
        if self._fixed_extent is not None:
            return box
        # Without bounds: the open box, grown (and every grid drawn again) only when
        # what must be covered leaves it.  Redrawing the union's grid on every call
        # made a plan of many robots on an open floor quadratic.
        o = self._open
        if o is None or box[0] < o[0] or box[1] < o[1] or box[2] > o[2] or box[3] > o[3]:
            pad = 0.5 * max(box[2] - box[0], box[3] - box[1], self._tol.linear)
            o = (box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad)
            self._regrid = self._open is not None
            self._open = o
        return o

    def _compact(self) -> None:
        """Drop dead edges once they are the majority, keeping the live ones in order.

        Corridors kill most of the edges ever made (800 robots on a small floor: 8 000
        of 870 000 alive at the end), and every array here, the search's adjacency
        and each search's scratch space grow with all of them.  The live edges keep
        their order, so every search expands the same rows in the same order and
        finds the same path; only edge ids change, which nobody keeps from one robot
        to the next.
        """
        m = len(self.edges)
        live = int(np.count_nonzero(self.alive))
        if m - live <= max(_COMPACT_MIN, live):
            return
        keep = np.flatnonzero(self.alive)
        self._reset_columns(
            self.edges[keep], self.weights[keep], self.owner[keep],
            np.ones(len(keep), dtype=bool), self._box[keep],
        )  # fmt: skip
        self.version += 1

    def _in_bounds(self, pts: Coords) -> BoolArray:
        if self._bounds is None:
            return np.ones(len(pts), dtype=bool)
        x0, y0, x1, y1 = self._bounds
        return (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)

    def _append(self, lo: IntArray, hi: IntArray, owner: int | None = None) -> None:
        if not len(lo):
            return
        m, k = self._m, len(lo)
        cols = self._cols
        if m + k > len(cols["edges"]):
            # Doubling: earlier views keep the old buffers, which nobody writes again.
            cap = 2 * (m + k)
            for name, buf in cols.items():
                grown = np.empty((cap, *buf.shape[1:]), dtype=buf.dtype)
                grown[:m] = buf[:m]
                cols[name] = grown
        # Written into the buffers' new rows directly (this runs some sixty times a
        # plan, and the temporaries cost more than the arithmetic).
        rows = slice(m, m + k)
        cols["edges"][rows, 0] = lo
        cols["edges"][rows, 1] = hi
        a, b = self.coords[lo], self.coords[hi]
        d = b - a
        cols["weights"][rows] = np.hypot(d[:, 0], d[:, 1])
        own = cols["owner"][rows]
        own[:] = -1 if owner is None else owner
        if owner is None:
            # An edge at a robot's endpoint is that robot's (the lower end's robot if
            # both ends are endpoints: it is written last).
            for end in (hi, lo):
                mine = (end >= self.n_corners) & (end < self.n_base)
                own[mine] = (end[mine] - self.n_corners) // 2
        cols["alive"][rows] = True
        box = cols["box"]
        np.minimum(a, b, out=box[rows, :2])
        np.maximum(a, b, out=box[rows, 2:])
        self._m = m + k
        self.added_edges += len(lo)
        self.version += 1


def _boxes(coords: Coords, edges: IntArray) -> FloatArray:
    """Return the bounding box ``(x0, y0, x1, y1)`` of every edge."""
    a, b = coords[edges[:, 0]], coords[edges[:, 1]]
    return np.concatenate([np.minimum(a, b), np.maximum(a, b)], axis=1)
