"""Constructive geometry: merged obstacles, erosion, convex hull (over shapely/GEOS).

This module and :mod:`nipath.geometry.index` are the only places in the planner that
talk to shapely, so that the engine underneath stays swappable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from nipath._types import BoolArray, Coords, FloatArray, IntArray
from nipath.geometry.measurement import cross

__all__ = [
    "MergedObstacle",
    "Region",
    "boundary_segments",
    "convex_hull",
    "EnvelopeIndex",
    "erode",
    "grow_obstacles",
    "hull_hits",
    "merge_obstacles",
    "obstacles_from_geometry",
    "polygons",
    "shrink",
]


@dataclass(frozen=True, slots=True)
class MergedObstacle:
    """One connected piece of material after touching or overlapping inputs were merged.

    Attributes
    ----------
    rings : tuple of (k, 2) ndarray
        The outer ring (counter-clockwise) followed by the holes (clockwise), without
        closing points and without collinear vertices: the material is on the left of
        every directed edge.
    sources : tuple of int
        Indices of the input obstacles that make up this one.
    walls : bool
        Whether this piece is (or has merged with) the outside of the bounds; its
        first hole is then the boundary of the free region.
    """

    rings: tuple[Coords, ...]
    sources: tuple[int, ...]
    walls: bool = False


def _clean_ring(coords: FloatArray, *, tolerance: float) -> Coords:
    """Drop the closing point, repeated points and collinear vertices of a ring."""
    pts = np.asarray(coords, dtype=float)
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    changed = True
    while changed and len(pts) > 3:
        # np.roll by slicing: the same arrays without its per-call overhead.
        prev = np.concatenate((pts[-1:], pts[:-1]))
        nxt = np.concatenate((pts[1:], pts[:1]))
        base = np.hypot(*(nxt - prev).T)
        dist = np.abs(cross(pts - prev, nxt - prev)) / np.where(base > 0, base, 1.0)
        keep = dist > tolerance
        changed = not bool(keep.all())
        if changed:
            # Drop one vertex at a time so that two neighbours never vanish together.
            drop = int(np.argmin(np.where(keep, np.inf, dist)))
            pts = np.delete(pts, drop, axis=0)
    return pts


def _settled(rings: list[FloatArray], *, tolerance: float) -> list[bool]:
    """Tell which closed rings :func:`_clean_ring` returns as they are, less the closing point.

    The first pass of its loop for all rings at once: the same element-wise arithmetic,
    so the same verdicts, without its per-ring overhead (a union of corridors hands
    back dozens of rings, and most have nothing to drop).  A ring whose closing point
    is not a repeat of its first is reported unsettled and left to the loop.
    """
    if not rings:
        return []
    closed = [len(r) > 1 and np.array_equal(r[0], r[-1]) for r in rings]
    pts = [r[:-1] for r in rings]
    size = np.array([len(p) for p in pts], dtype=np.int64)
    start = np.cumsum(size) - size
    xy = np.concatenate(pts)
    k = np.arange(len(xy))
    nxt_i, prev_i = k + 1, k - 1
    nxt_i[start + size - 1] = start
    prev_i[start] = start + size - 1
    prev, nxt = xy[prev_i], xy[nxt_i]
    base = np.hypot(*(nxt - prev).T)
    dist = np.abs(cross(xy - prev, nxt - prev)) / np.where(base > 0, base, 1.0)
    ring = np.repeat(np.arange(len(pts)), size)
    bad = np.bincount(ring[~(dist > tolerance)], minlength=len(pts))
    return [
        c and (n <= 3 or b == 0)
        for c, n, b in zip(closed, size.tolist(), bad.tolist(), strict=True)
    ]


def _signed_area(ring: FloatArray) -> float:
    # Relative to the first vertex: far from the origin the shoelace products of the
    # raw coordinates cancel catastrophically and the sign (the orientation) is lost.
    local = ring - ring[0]
    x, y = local[:, 0], local[:, 1]
    x1, y1 = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))
    return 0.5 * float(np.sum(x * y1 - x1 * y))


def merge_obstacles(
    obstacles: Sequence[Coords | Polygon],
    *,
    tolerance: float,
    bounds: tuple[float, float, float, float] | None = None,
) -> tuple[MergedObstacle, ...]:
    """Merge obstacles that overlap, touch or nearly touch into connected polygons.

    Parameters
    ----------
    obstacles : sequence of (k, 2) ndarray or shapely Polygon
        Simple polygons, any orientation, without closing points (or polygons with
        holes, as :func:`grow_obstacles` makes of a room whose door the growth closes).
    tolerance : float
        Pieces closer than this count as touching (a corner on a corner, a vertex on an
        edge, a gap narrower than the tolerance): they are joined by a bridge no wider
        than the tolerance, so no path can pass between them.  Collinear vertices
        within this distance of the line through their neighbours are dropped.
    bounds : tuple of four float, optional
        ``(xmin, ymin, xmax, ymax)``: the outside of the bounds is material too (a
        frame with a rectangular hole), and obstacles touching or crossing the bounds
        merge into it.

    Returns
    -------
    tuple of MergedObstacle
        Sorted by the smallest input index they contain (the walls first), so the
        order is deterministic.

    Examples
    --------
    >>> a = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> merged = merge_obstacles([a, a + 1.0], tolerance=1e-9)
    >>> len(merged), len(merged[0].rings[0]), merged[0].sources
    (1, 8, (0, 1))
    >>> corner = merge_obstacles([a, a + 2.0], tolerance=1e-9)   # one shared corner
    >>> len(corner), corner[0].sources
    (1, (0, 1))
    >>> walls = merge_obstacles([a], tolerance=1e-9, bounds=(0.0, 0.0, 10.0, 10.0))
    >>> len(walls), walls[0].walls, walls[0].sources, len(walls[0].rings)
    (1, True, (0,), 2)
    """
    polys = _as_polygons(obstacles)
    frame = None
    if bounds is not None:
        x0, y0, x1, y1 = bounds
        pad = max(x1 - x0, y1 - y0)
        frame = shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad).difference(
            shapely.box(x0, y0, x1, y1)
        )
    material = polys + ([frame] if frame is not None else [])
    if not material:
        return ()
    union = _join_contacts(shapely.unary_union(material), tolerance)
    return obstacles_from_geometry(union, tolerance=tolerance, sources=polys, walls=frame)


def obstacles_from_geometry(
    geom: BaseGeometry,
    *,
    tolerance: float,
    sources: list[Polygon] | None = None,
    walls: BaseGeometry | None = None,
    memo: dict[bytes, Coords] | None = None,
) -> tuple[MergedObstacle, ...]:
    """Split a polygonal geometry into oriented, cleaned :class:`MergedObstacle` pieces.

    Parameters
    ----------
    geom : shapely Polygon or MultiPolygon
        Pieces that do not overlap.
    tolerance : float
        Collinear vertices within this distance of their neighbours' line are dropped.
    sources : list of Polygon, optional
        The input polygons, to record which make up each piece.
    walls : shapely geometry, optional
        The outside of the bounds, to flag the piece that contains it.
    memo : dict, optional
        Rings already cleaned, by their exact oriented coordinates and whether they
        are an outer ring; read and filled.  Ignored with ``sources`` or
        ``walls``.  The lanes roadmap splits a growing union after every corridor, and
        GEOS hands back most of its rings (the holes between corridors, the pieces the
        corridor did not touch) unchanged.

    Returns
    -------
    tuple of MergedObstacle
        Sorted by the smallest input index they contain (the walls first).

    Examples
    --------
    >>> pieces = obstacles_from_geometry(shapely.box(0, 0, 1, 1).union(shapely.box(2, 0, 3, 1)),
    ...                                  tolerance=1e-9)
    >>> len(pieces), [len(p.rings[0]) for p in pieces]
    (2, [4, 4])
    """
    if geom.is_empty:
        return ()
    # Every part oriented, matched to its sources and tested against the walls in one
    # call each (the same GEOS operations as part by part: a floor of racks has a part
    # per rack).
    parts = shapely.orient_polygons(
        np.array(list(getattr(geom, "geoms", [geom])), dtype=object), exterior_cw=False
    )
    members_of: list[list[int]] = [[] for _ in parts]
    if sources:
        qi, ti = shapely.STRtree(sources).query(parts, predicate="intersects")
        for q, t in zip(qi.tolist(), ti.tolist(), strict=True):
            members_of[q].append(t)
    walled = (
        shapely.intersects(parts, walls) if walls is not None else np.zeros(len(parts), dtype=bool)
    )
    if sources or walls is not None:
        memo = None
    result: list[MergedObstacle] = []
    cleaned: list[list[Coords]] = []
    if memo is None:
        # Every ring of every part in one pass: the rings with nothing to drop (most of
        # a floor of racks) are settled by the batched first pass, the rest cleaned one
        # by one, as each part's rings were.
        rings, owner = shapely.get_rings(parts, return_index=True)
        sizes = shapely.get_num_coordinates(rings)
        coords = np.split(shapely.get_coordinates(rings), np.cumsum(sizes)[:-1])
        done = _settled(coords, tolerance=tolerance)
        cleaned = [[] for _ in parts]
        for k, xy, ok in zip(owner.tolist(), coords, done, strict=True):
            cleaned[k].append(xy[:-1] if ok else _clean_ring(xy, tolerance=tolerance))
    for p, (part, found, on_walls) in enumerate(
        zip(parts, members_of, walled.tolist(), strict=True)
    ):
        members = sorted(found)
        is_walls = bool(on_walls)
        if memo is not None:
            # Without walls the rings keep their order, and each ring's result depends
            # on its oriented coordinates (and whether it is the outer one) only.
            rings_of = _oriented_rings(part)
            missing = [xy for key, xy in rings_of if key not in memo]
            settled = iter(_settled(missing, tolerance=tolerance))
            fixed = []
            for k, (key, xy) in enumerate(rings_of):
                ring = memo.get(key)
                if ring is None:
                    # A ring with nothing to drop is cleaned in the batched first pass.
                    clean = xy[:-1] if next(settled) else _clean_ring(xy, tolerance=tolerance)
                    ring = _fix_orientation(clean, k == 0)
                    memo[key] = ring
                fixed.append(ring)
            result.append(MergedObstacle(tuple(fixed), tuple(members), is_walls))
            continue
        rings = cleaned[p][:1]
        holes = cleaned[p][1:]
        if is_walls:
            # The free region's boundary first: it is the hole with the largest area.
            holes.sort(key=lambda h: -abs(_signed_area(h)))
        rings += holes
        # shapely's orient() guarantees the orientation; re-check after cleaning anyway.
        fixed = [_fix_orientation(ring, k == 0) for k, ring in enumerate(rings)]
        result.append(MergedObstacle(tuple(fixed), tuple(members), is_walls))
    result.sort(key=lambda m: (not m.walls, m.sources[0] if m.sources else -1))
    return tuple(result)


def _fix_orientation(ring: Coords, outer: bool) -> Coords:
    """Return ``ring`` counter-clockwise if ``outer``, else clockwise."""
    return ring if (_signed_area(ring) > 0) == outer else ring[::-1].copy()


def _oriented_rings(part: BaseGeometry) -> list[tuple[bytes, FloatArray]]:
    """Per ring of a polygon (outer first): a key (role, exact coordinates) and its points."""
    rings = shapely.get_rings(part)
    sizes = shapely.get_num_coordinates(rings)
    xy = shapely.get_coordinates(rings)
    cut = np.cumsum(sizes)[:-1]
    return [((b"o" if k == 0 else b"h") + c.tobytes(), c) for k, c in enumerate(np.split(xy, cut))]


#: How far (times the tolerance) a bridge at a contact reaches: well past the tolerance,
#: so that a segment through the contact properly crosses the bridge's sides (a speck
#: no wider than the tolerance is not "beyond the tolerance" for the visibility test).
_BRIDGE = 8.0


def _join_contacts(union: BaseGeometry, tolerance: float) -> BaseGeometry:
    """Bridge the pieces of ``union`` that touch or come within ``tolerance``.

    ``unary_union`` leaves two squares that share only a corner as two polygons, and a
    path through that corner would pass where two pieces of material meet.  Each close
    pair gets the overlap of the two pieces grown by :data:`_BRIDGE` tolerances (a speck
    at a point contact, a sliver along a near-touching edge), which joins them.  Then
    :func:`_close_pinches` does the same where one piece meets itself.
    """
    if tolerance <= 0:
        return union
    parts = list(getattr(union, "geoms", [union]))
    reach = _BRIDGE * tolerance
    bridges = _contact_overlaps(parts, tolerance, reach)
    joined = shapely.unary_union([*parts, *bridges]) if bridges else union
    return _close_pinches(joined, tolerance)


def _contact_overlaps(
    geoms: list[BaseGeometry], tolerance: float, reach: float
) -> list[BaseGeometry]:
    """For each pair of ``geoms`` within ``tolerance``, the overlap of both grown by ``reach``."""
    if len(geoms) < 2:
        return []
    tree = shapely.STRtree(geoms)
    qi, ti = tree.query(geoms, predicate="dwithin", distance=tolerance)
    grown: dict[int, BaseGeometry] = {}
    out = []
    for i, j in zip(qi.tolist(), ti.tolist(), strict=True):
        if i < j:
            for k in (i, j):
                if k not in grown:
                    grown[k] = shapely.buffer(geoms[k], reach, quad_segs=1, join_style="mitre")
            out.append(shapely.intersection(grown[i], grown[j]))
    return out


def _close_pinches(union: BaseGeometry, tolerance: float) -> BaseGeometry:
    """Fill the points where a piece's rings touch each other (or come within ``tolerance``).

    A valid polygon may have two holes that share a vertex, or a hole that touches its
    outer ring: two racks that meet corner to corner, each flush with a wall, leave the
    free space in two rooms that meet at one point, and a path through that point
    passed where the material meets.  Each such contact gets the overlap of the two
    rings grown by :data:`_BRIDGE` tolerances, as material.
    """
    reach = _BRIDGE * tolerance
    blobs = []
    for poly in getattr(union, "geoms", [union]):
        if isinstance(poly, Polygon) and poly.interiors:
            blobs += _contact_overlaps([poly.exterior, *poly.interiors], tolerance, reach)
    if not blobs:
        return union
    return shapely.unary_union([union, *blobs])


#: How far a grown obstacle's mitred corner may reach, in radii, before it is bevelled.
_MITRE_LIMIT = 2.0


def grow_obstacles(
    obstacles: list[Coords], radius: float, *, keep_out: Coords | None = None
) -> list[Coords | Polygon]:
    """Return each obstacle grown by ``radius`` (Minkowski sum with a disk), conservatively.

    Parameters
    ----------
    obstacles : list of (k, 2) ndarray
    radius : float
    keep_out : (m, 2) ndarray of float, optional
        Points farther than ``radius`` from every obstacle (robots' endpoints) that must
        stay outside the grown ones: an obstacle whose mitred corner would cover one is
        grown with round corners instead, circumscribed (so it still contains the
        round sum), with as many vertices as it takes, up to 64 a quarter circle.

    Returns
    -------
    list of (m, 2) ndarray or shapely Polygon
        Outer rings; each contains the true Minkowski sum.  An obstacle whose growth
        closes round free space comes back as a polygon with that hole.

    Notes
    -----
    Corners are mitred (sharp), and bevelled where the mitre would reach past
    :data:`_MITRE_LIMIT` times the radius (corners sharper than 60 degrees): the result
    contains the round sum, and a corner stays one vertex (or two), so a grown floor
    adds no graph nodes.  Round buffers would add a run of vertices per corner, each a
    node of the visibility graph, for a bulge of at most ``0.41 * radius`` saved at a
    right angle.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> grown = grow_obstacles([sq], 1.0)[0]
    >>> bool(Polygon(grown).contains(shapely.Point(2.7071, 2.7071))), len(grown)
    (True, 4)
    """
    if not obstacles:
        return []
    polys = np.array(_as_polygons(obstacles), dtype=object)
    start = np.full(len(polys), float(radius))
    grown = _buffer_keeping(polys, start, radius, join_style="mitre", mitre_limit=_MITRE_LIMIT)
    if keep_out is not None and len(keep_out):
        _round_where_needed(polys, grown, np.asarray(keep_out, dtype=float), radius)
    # A grown obstacle that closes round free space (a room whose door is narrower
    # than the robot) keeps that room as a hole: robots may stand and drive in it.
    # (The outer rings' coordinates read in one call.)
    holed = (shapely.get_num_interior_rings(grown) > 0).tolist()
    outer = shapely.get_exterior_ring(grown)
    cut = np.cumsum(shapely.get_num_coordinates(outer))[:-1]
    xy = np.split(shapely.get_coordinates(outer), cut)
    return [g if h else c[:-1] for g, h, c in zip(grown, holed, xy, strict=True)]


def _round_where_needed(polys: Any, grown: Any, points: Coords, radius: float) -> None:
    """Re-grow, with round corners, the obstacles whose mitre covers a point it must not.

    A point farther than ``radius`` from the bare obstacle lies outside the round sum,
    but may lie in a mitred (or bevelled) corner's wedge: a robot may stand there, and
    the mitre would refuse it.  The round buffer of radius ``radius / cos(pi / (4 q))``
    has its chords at ``radius`` at least, so it contains the round sum and, for ``q``
    large enough, leaves the point out.
    """
    pts = shapely.points(points)
    tree = shapely.STRtree(pts)
    for k in range(len(grown)):
        hit = tree.query(grown[k], predicate="contains_properly")
        if not len(hit):
            continue
        far = hit[shapely.distance(polys[k], pts[hit]) > radius]
        if not len(far):
            continue
        mitred = grown[k]
        for q in (4, 8, 16, 32, 64):
            start = np.array([radius / math.cos(math.pi / (4 * q))])
            g = _buffer_keeping(polys[k : k + 1], start, radius, quad_segs=q)[0]
            # Round corners only: the circumscribed buffer's faces stand out by
            # 1 / cos(pi / 4q) - 1 (2 % at q = 4) and refused endpoints just over the
            # radius from a face; the mitred faces lie at the radius itself.
            both = g.intersection(mitred)
            if both.geom_type == "Polygon" and not both.is_empty:
                g = both
            if not shapely.contains_properly(g, pts[far]).any():
                break
        grown[k] = g


def _buffer_keeping(polys: Any, start: FloatArray, radius: float, **style: Any) -> Any:
    """Buffer each polygon by ``start`` or more, until its ring keeps ``radius`` from it.

    GEOS may cut an arc into slightly longer chords than its quantum: how close each
    ring really comes is measured, and the short ones are grown again (8 rounds at
    most).  All polygons go in one GEOS call per round, the same operations element
    by element as one call per polygon.
    """
    grown = np.empty(len(polys), dtype=object)
    todo = np.arange(len(polys))
    r = np.array(start, dtype=float)
    for _ in range(8):
        g = shapely.buffer(polys[todo], r[todo], **style)
        grown[todo] = g
        reach = shapely.distance(shapely.get_exterior_ring(g), polys[todo])
        short = reach < radius
        if not short.any():
            break
        todo = todo[short]
        r[todo] *= radius / reach[short] * (1 + 1e-12)
    return grown


def erode(
    obstacles: tuple[MergedObstacle, ...],
    distance: float,
    origin: tuple[float, float] | None = None,
) -> list[BaseGeometry]:
    """Return each obstacle shrunk by ``distance`` (mitred joins), possibly empty.

    Parameters
    ----------
    obstacles : tuple of MergedObstacle
    distance : float
        Inward offset in map units.
    origin : tuple of two float, optional
        Shrink about this point (see :func:`shrink`).

    Returns
    -------
    list of shapely geometries

    Examples
    --------
    >>> sq = MergedObstacle((np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]]),), (0,))
    >>> round(erode((sq,), 0.5)[0].area, 9)
    1.0
    """
    if not obstacles:
        return []
    # All polygons and all buffers in one GEOS call each (a floor of racks has a piece
    # per rack; the same geometries as one Polygon and one buffer per piece).
    return list(shrink(_merged_polygons(obstacles), distance, origin=origin, mitre_limit=10.0))


def shrink(
    geom: BaseGeometry,
    distance: float,
    *,
    origin: tuple[float, float] | None = None,
    mitre_limit: float = 5.0,
) -> BaseGeometry:
    """Return ``geom`` shrunk by ``distance`` (mitred joins), possibly empty.

    Parameters
    ----------
    geom : shapely geometry, or an array of them (each shrunk, in one GEOS call)
    distance : float
        Inward offset in map units.
    origin : tuple of two float, optional
        Shrink in coordinates about this point, then move back.  Far from the origin
        GEOS loses its way when the distance is a few dozen units in the last place of
        the coordinates (the square below, shrunk in place, came back empty):
        pass a point of the map there (:attr:`Tolerance.noisy`).  Near the origin leave
        it out, so that the result is GEOS's own, to the bit.
    mitre_limit : float

    Returns
    -------
    shapely geometry

    Examples
    --------
    >>> far = shapely.box(1.005e10 - 32.78, -1.005e10 - 32.78, 1.005e10 + 61.38, -1.005e10 + 66.28)
    >>> round(shrink(far, 7.14e-5, origin=(1.005e10, -1.005e10)).area)
    9327
    """
    if origin is None:
        return shapely.buffer(geom, -distance, join_style="mitre", mitre_limit=mitre_limit)
    o = np.array(origin, dtype=float)
    # Differences of nearby floats are exact (Sterbenz), so the map moves to the origin
    # without loss; only the way back rounds, to the coordinates' own precision.
    local = shapely.transform(geom, lambda c: c - o)
    done = shapely.buffer(local, -distance, join_style="mitre", mitre_limit=mitre_limit)
    return shapely.transform(done, lambda c: c + o)


def polygons(rings: Sequence[Coords]) -> list[Polygon]:
    """Return ``[Polygon(r) for r in rings]``: the same geometries, in two GEOS calls.

    Parameters
    ----------
    rings : sequence of (k, 2) array_like of float
        Outer rings without holes, closed or not.

    Returns
    -------
    list of shapely.Polygon

    Notes
    -----
    A floor of racks has hundreds of obstacles; one ``Polygon`` per ring costs a
    Python round trip each, where ``shapely.linearrings`` with ``indices`` builds them
    all at once.

    Examples
    --------
    >>> [p.area for p in polygons([[[0, 0], [1, 0], [1, 1]], [[0, 0], [2, 0], [2, 2], [0, 2]]])]
    [0.5, 4.0]
    """
    if not len(rings):
        return []
    arrays = [np.asarray(r, dtype=float) for r in rings]
    owner = np.repeat(np.arange(len(arrays)), [len(r) for r in arrays])
    return list(shapely.polygons(shapely.linearrings(np.concatenate(arrays), indices=owner)))


def _as_polygons(obstacles: Sequence[Coords | Polygon]) -> list[Polygon]:
    """Polygons as they are, vertex arrays as ``Polygon(o)`` (built in one batch)."""
    out: list[Polygon | None] = [o if isinstance(o, Polygon) else None for o in obstacles]
    rings = [k for k, o in enumerate(out) if o is None]
    for k, poly in zip(rings, polygons([obstacles[k] for k in rings]), strict=True):
        out[k] = poly
    return out


def convex_hull(obstacles: Sequence[Coords]) -> BaseGeometry:
    """Return the convex hull of all obstacle vertices (an empty geometry if none).

    Parameters
    ----------
    obstacles : sequence of (k, 2) ndarray
        Polygon vertices.

    Returns
    -------
    shapely geometry

    Examples
    --------
    >>> convex_hull([np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])]).area
    4.0
    """
    if not len(obstacles):
        return shapely.geometry.GeometryCollection()
    pts = np.concatenate(list(obstacles))
    return shapely.MultiPoint(pts).convex_hull


def hull_hits(hull: BaseGeometry, source: FloatArray, destination: FloatArray) -> int:
    """Count the points where the closed segment meets the boundary of ``hull``.

    Parameters
    ----------
    hull : shapely geometry
        A convex polygon (or an empty / degenerate geometry, which is never hit).
    source, destination : (2,) array_like of float

    Returns
    -------
    int
        0, 1 or 2.  A segment that runs along a piece of the boundary counts the two
        ends of that piece.

    Examples
    --------
    >>> h = shapely.box(0, 0, 10, 10)
    >>> hull_hits(h, np.array([-1., 5.]), np.array([11., 5.]))
    2
    >>> hull_hits(h, np.array([-1., 5.]), np.array([5., 5.]))
    1
    >>> hull_hits(h, np.array([-1., -5.]), np.array([11., -5.]))
    0
    """
    if hull.is_empty or hull.geom_type != "Polygon":
        return 0
    inter = LineString([source, destination]).intersection(hull.exterior)
    if inter.is_empty:
        return 0
    points: set[tuple[float, float]] = set()
    for g in getattr(inter, "geoms", [inter]):
        if g.geom_type == "Point":
            points.add((g.x, g.y))
        else:
            coords = np.asarray(g.coords)
            points.add((float(coords[0][0]), float(coords[0][1])))
            points.add((float(coords[-1][0]), float(coords[-1][1])))
    return min(2, len(points))


def _merged_polygons(obstacles: tuple[MergedObstacle, ...]) -> NDArray[np.object_]:
    """Return each piece as a Polygon with its holes, all rings in one call.

    The same closed rings as ``Polygon(shell, holes)`` makes.
    """
    rings = [ring for ob in obstacles for ring in ob.rings]
    size = np.array([len(r) for r in rings], dtype=np.int64)
    per_ob = [len(ob.rings) for ob in obstacles]
    lr = shapely.linearrings(np.concatenate(rings), indices=np.repeat(np.arange(len(rings)), size))
    out: NDArray[np.object_] = shapely.polygons(
        lr, indices=np.repeat(np.arange(len(obstacles)), per_ob)
    )
    return out


class Region:
    """The union of the obstacles, prepared for fast point queries.

    Parameters
    ----------
    obstacles : tuple of MergedObstacle

    Examples
    --------
    >>> sq = MergedObstacle((np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]]),), (0,))
    >>> Region((sq,)).strictly_contains(np.array([[1., 1.], [2., 1.], [3., 1.]]),
    ...                                 tolerance=1e-9).tolist()
    [True, False, False]
    """

    def __init__(self, obstacles: tuple[MergedObstacle, ...]) -> None:
        self._geom: BaseGeometry | None = None
        self._boundary: BaseGeometry | None = None
        if not obstacles:
            return
        # All rings in one call (the same closed rings as Polygon(shell, holes) makes):
        # the lanes build a region for every corridor and for the union of them all.
        self._geom = shapely.multipolygons(_merged_polygons(obstacles))
        shapely.prepare(self._geom)

    def _edge(self) -> BaseGeometry:
        # The boundary only matters for points inside: many queries have none.
        if self._boundary is None:
            assert self._geom is not None  # noqa: S101 - only asked with obstacles
            self._boundary = self._geom.boundary
            shapely.prepare(self._boundary)
        return self._boundary

    @property
    def geometry(self) -> BaseGeometry | None:
        """The obstacles as one prepared MultiPolygon (None when there are none)."""
        return self._geom

    def strictly_contains(self, points: FloatArray, *, tolerance: float) -> BoolArray:
        """Return which points lie inside an obstacle, farther than ``tolerance`` from its edge.

        Parameters
        ----------
        points : (n, 2) ndarray of float
        tolerance : float

        Returns
        -------
        (n,) ndarray of bool
        """
        out = np.zeros(len(points), dtype=bool)
        if self._geom is None or len(points) == 0:
            return out
        inside = shapely.contains_xy(self._geom, points[:, 0], points[:, 1])
        idx = np.flatnonzero(inside)
        if len(idx):
            d = shapely.distance(self._edge(), shapely.points(points[idx]))
            out[idx] = d > tolerance
        return out


class EnvelopeIndex:
    """Find which obstacles' bounding boxes segments meet.

    Parameters
    ----------
    obstacles : tuple of MergedObstacle

    Examples
    --------
    >>> sq = MergedObstacle((np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]]),), (0,))
    >>> s, o = EnvelopeIndex((sq,)).pairs(np.array([[-1., 1.], [5., 5.]]),
    ...                                   np.array([[3., 1.], [6., 6.]]))
    >>> s.tolist(), o.tolist()
    ([0], [0])
    """

    def __init__(self, obstacles: tuple[MergedObstacle, ...]) -> None:
        boxes = [
            shapely.box(*np.min(ob.rings[0], axis=0), *np.max(ob.rings[0], axis=0))
            for ob in obstacles
        ]
        self._tree = shapely.STRtree(boxes) if boxes else None

    def pairs(self, a: FloatArray, b: FloatArray) -> tuple[IntArray, IntArray]:
        """Return pairs ``(segment, obstacle)`` whose bounding boxes intersect.

        Parameters
        ----------
        a, b : (n, 2) ndarray of float
            Segment endpoints.

        Returns
        -------
        segment, obstacle : (k,) ndarray of int
            In no particular order.
        """
        if self._tree is None or len(a) == 0:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        pairs = self._tree.query(lines)
        return pairs[0].astype(np.int64), pairs[1].astype(np.int64)


def boundary_segments(geoms: list[BaseGeometry]) -> tuple[FloatArray, FloatArray]:
    """Return the edges of the boundaries of polygonal geometries as endpoint arrays.

    Parameters
    ----------
    geoms : list of shapely geometries
        Polygons or multipolygons (empty ones are skipped).

    Returns
    -------
    a, b : (k, 2) ndarray of float

    Examples
    --------
    >>> a, b = boundary_segments([shapely.box(0, 0, 1, 1)])
    >>> len(a)
    4
    """
    a, b = [], []
    for g in geoms:
        if g.is_empty:
            continue
        for line in getattr(g.boundary, "geoms", [g.boundary]):
            c = np.asarray(line.coords)
            a.append(c[:-1])
            b.append(c[1:])
    if not a:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(a), np.concatenate(b)
