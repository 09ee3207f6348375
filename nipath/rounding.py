"""Round the corners of a reference path with turning circles (``curvature`` smoothing).

Why this construction, rather than shifting each corner along its bisector and laying
one Bezier arc over it (which ``thesis`` smoothing does):

* Each turning point ``v`` gets a circle of radius ``rho >= R`` that contains ``v``
  with a margin ``delta`` to spare, its centre on the inward bisector.  The path is the
  chain of common tangents between consecutive circles (and the two endpoints), with
  the arcs of the circles between them.  Every arc is drawn as quadratic Bezier pieces
  spanning at most :data:`MAX_PIECE_TURN` each, whose control points sit on the
  circle's tangents; such a piece lies between the circle and its tangents, outside
  the circle, so it keeps ``delta`` from ``v``, and its least radius of curvature is
  ``rho cos(beta / 2) >= R``.  Clearance and curvature hold by construction; nothing
  is found by iteration.
* Turning points closer together than their arcs need (the rounded corner of an
  obstacle grown by the robot's radius, a run of nearly collinear vertices) merge: a
  corner that lies inside the previous circle with the margin to spare needs no circle
  of its own, and where two circles' arcs would run backwards one larger circle
  containing both corners replaces them.  So attempts are not burnt on corners that
  one wider arc clears.
* Sharp corners (a small interior angle) are no special case: the arc simply turns
  further, in more pieces, around a circle that still contains the corner.

The collision check of the smoothed path stays the judge: the construction only
guarantees clearance from the corners it rounds.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from nipath._types import Coords, FloatArray
from nipath.geometry import Tolerance, quad_min_radius
from nipath.geometry.bezier import quad_min_radii
from nipath.geometry.grid import scalar_hypot
from nipath.pieces import Piece
from nipath.smoothing import Misfit, Smoothed, deflections

__all__ = ["FINE_PIECE_TURN", "MAX_PIECE_TURN", "round_corners"]

#: Largest turn of one Bezier piece (radians).  The circle radius is
#: ``R / cos(MAX_PIECE_TURN / 2)``, 8 % over ``R`` at 45 degrees.
MAX_PIECE_TURN = math.pi / 4
#: Largest turn of one piece where the default pieces leave no arc room: the circles
#: are then only 0.5 % over ``R`` (four times as many pieces).
FINE_PIECE_TURN = MAX_PIECE_TURN / 4.0
#: An arc turning further than this is taken to run backwards (a misfit), not to loop.
_MAX_ARC = 1.5 * math.pi
#: Radius slack so that rounding of the control points never puts a piece below R.
_RADIUS_SLACK = 1e-6
#: Arcs turning less than this (radians) are left out: the kink is far below what G1
#: checks can see, and a flatter arc's radius could not be certified from its points.
_MIN_ARC = 1e-8
#: Arcs whose control points lie closer to their chords than this many units of
#: rounding have their stored radius measured (rounding can cost them a third of it).
_FLAT_ROUNDINGS = 4096.0
#: Angle steps (radians) by which a turning circle's centre may swing round its corner
#: to get off an endpoint that lies inside it.
_SWING = math.radians(7.5)
_SWING_STEPS = 24
#: An endpoint this close to a circle (relative to its radius) lies on it.
_ON_CIRCLE = 1e-9
#: How often two circles may be merged into one while rounding one path.
_MAX_MERGES = 64


@dataclass
class _Circle:
    """A turning circle: centre, radius, turn direction (+1 left) and corners covered."""

    centre: FloatArray
    radius: float
    turn: float
    covers: list[int] = field(default_factory=list)


#: A point or direction: plain floats, or a 2-vector.
_XY = tuple[float, float] | FloatArray


def _left(u: FloatArray) -> FloatArray:
    return np.array([-u[1], u[0]])


def _tangent(a: _Circle, b: _Circle) -> tuple[_XY, _XY, _XY] | None:
    """Return the common tangent leaving ``a`` and reaching ``b`` in their turn senses.

    A circle turning left has its centre on the left of the travel direction ``u``, so
    the tangent points are ``c - turn * r * left(u)``; the segment between them must be
    parallel to ``u``, which fixes ``u`` up to the one branch that travels forward.
    Returns ``(start, end, direction)``, or None when no such tangent exists (one
    circle inside the other, or an S-turn between overlapping circles).
    """
    # Plain floats, not 2-vectors: the merge loop asks for hundreds of tangents per
    # path, and numpy's per-call overhead was most of their cost (the arithmetic is
    # the same, operation for operation, so the results are the same to the bit).
    ax, ay = a.centre.tolist()
    bx, by = b.centre.tolist()
    dx, dy = bx - ax, by - ay
    dist = scalar_hypot(dx, dy)
    k = b.turn * b.radius - a.turn * a.radius
    for point, circle in ((a, b), (b, a)):
        # An endpoint on a circle (see _through_endpoint): the path starts or ends on
        # the arc itself, heading along it; an endpoint has no heading of its own.
        if point.radius == 0.0 and circle.radius > 0.0:
            off = float(np.hypot(*(point.centre - circle.centre)))
            if abs(off - circle.radius) <= _ON_CIRCLE * circle.radius:
                u = circle.turn * _left((point.centre - circle.centre) / off)
                return point.centre.copy(), point.centre.copy(), u
    if dist <= abs(k) or dist == 0.0:
        return None
    psi = math.atan2(dy, dx)
    theta = psi - math.asin(k / dist)
    ux, uy = math.cos(theta), math.sin(theta)
    # n = left(u) = (-uy, ux); each end is centre - turn * radius * n.  Tuples, not
    # arrays: the pieces' arrays are built from them once, at the end.
    sa, sb = a.turn * a.radius, b.turn * b.radius
    start = (ax - sa * -uy, ay - sa * ux)
    end = (bx - sb * -uy, by - sb * ux)
    return start, end, (ux, uy)


def _floats(p: _XY) -> tuple[float, float]:
    """Return a point as two plain floats (numpy reads a list of them fastest)."""
    if isinstance(p, tuple):
        return p
    x, y = p.tolist()
    return x, y


def _arc_points(
    circle: _Circle, start: _XY, end: _XY, angle: float, piece_turn: float
) -> list[float]:
    """Control points of the quadratic pieces along ``circle`` from ``start`` to ``end``.

    Flat: six floats per piece, in order (consecutive pieces share values).
    """
    k = max(1, math.ceil(angle / piece_turn - 1e-12))
    beta = angle / k
    cx, cy = circle.centre.tolist()
    r = circle.radius
    t0 = math.atan2(start[1] - cy, start[0] - cx)
    # Points from plain floats (the same operations as centre + r * (cos, sin) on
    # 2-vectors, so the same bits, without numpy's per-call overhead).
    q = r / math.cos(beta / 2.0)
    out: list[float] = []
    px, py = _floats(start)
    for j in range(k):
        mid = t0 + circle.turn * beta * (j + 0.5)
        if j == k - 1:
            nx, ny = _floats(end)
        else:
            th = t0 + circle.turn * beta * (j + 1)
            nx, ny = cx + r * math.cos(th), cy + r * math.sin(th)
        out += (px, py, cx + q * math.cos(mid), cy + q * math.sin(mid), nx, ny)
        px, py = nx, ny
    return out


def _arc_pieces(
    circle: _Circle, start: _XY, end: _XY, angle: float, piece_turn: float
) -> list[Piece]:
    """Quadratic pieces along ``circle`` from ``start`` turning ``angle`` to ``end``."""
    pts = np.array(_arc_points(circle, start, end, angle, piece_turn)).reshape(-1, 3, 2)
    return [Piece("quadratic", p) for p in pts]


def _enclosing(
    a: _Circle, b: _Circle, coords: list[list[float]], rho: float, delta: float
) -> _Circle:
    """One circle (radius >= rho) that contains the corners of ``a`` and ``b`` with margin."""
    covers = a.covers + b.covers
    # Plain floats: the same element-wise operations as on 2-vectors, so the same bits.
    ax, ay = a.centre.tolist()
    bx, by = b.centre.tolist()
    na, nb, n = len(a.covers), len(b.covers), len(covers)
    cx, cy = (ax * na + bx * nb) / n, (ay * na + by * nb) / n
    dists = [scalar_hypot(x - cx, y - cy) for x, y in (coords[j] for j in covers)]
    # As ndarray.max, a NaN distance makes the reach NaN.
    reach = math.nan if any(math.isnan(d) for d in dists) else max(dists)
    return _Circle(np.array([cx, cy]), max(rho, reach + delta), a.turn, covers)


def _through_endpoint(end: _Circle, circle: _Circle, points: Coords, delta: float) -> bool:
    """Move (and if need be widen) ``circle`` so that the endpoint ``end`` lies on it.

    An endpoint inside the first (or last) turning circle has no tangent to it: a robot
    parked close to the corner it must round.  It needs no heading of its own, so the
    path can start on the arc: the centre moves away from the endpoint until the
    endpoint is on the circle, and the radius grows until the circle still holds its
    corners with the margin.  If no such circle exists the circle is left as it was
    (and the corner is a misfit).
    """
    s, c0 = end.centre, circle.centre
    gap = float(np.hypot(*(c0 - s)))
    if gap >= circle.radius or gap == 0.0:
        return False
    if len(circle.covers) == 1:
        # First choice: swing the centre round its corner, away from the endpoint,
        # until the endpoint is outside: the path then reaches the arc along a
        # tangent (a robot parked by a rack drives along it before it turns).
        v = points[circle.covers[0]]
        arm = c0 - v
        for k in range(1, _SWING_STEPS + 1):
            for sign in (1.0, -1.0):
                a = sign * k * _SWING
                rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
                centre = v + rot @ arm
                if float(np.hypot(*(centre - s))) >= circle.radius * (1.0 + 1e-6):
                    circle.centre = centre
                    return True
    w = (c0 - s) / gap
    corners = points[circle.covers]
    radius = circle.radius
    for v in corners:
        reach = float(w @ (v - s))
        if reach <= delta:
            return False
        need = (float((v - s) @ (v - s)) - delta * delta) / (2.0 * (reach - delta))
        radius = max(radius, need)
    centre = s + radius * w
    off = corners - centre
    if (np.hypot(off[:, 0], off[:, 1]) <= radius - delta * 0.999).all():
        circle.centre, circle.radius = centre, radius
        return True
    return False


def _through_both(
    circles: list[_Circle], points: Coords, rho: float, delta: float, *, major: bool
) -> bool:
    """Put both endpoints on the one turning circle, which must still hold its corners.

    ``circles`` is ``[source, circle, destination]``.  The circles through both
    endpoints have their centres on the chord's perpendicular bisector, at a signed
    distance ``t`` on the far side from the corners; the region between the chord and
    the arc on the corners' side grows with ``t``, so the flattest arc that holds
    every corner with the margin ``delta`` and has a radius of at least ``rho`` is the
    one with the least such ``t``.  A radius of ``rho`` may need ``t >= 0``, an arc of
    half a turn or more (it swings out past the endpoints), taken only if ``major``.
    Returns False (the circle left as it was) if there is none: a corner on the chord
    or beyond it.
    """
    first, circle, last = circles
    s, e = first.centre, last.centre
    length = float(np.hypot(*(e - s)))
    if length == 0.0:
        return False
    half = length / 2.0
    d = (e - s) / length
    # The corners lie on the side the path bulges to: left of the chord when it turns
    # right (clockwise), right of it when it turns left.
    n = -circle.turn * _left(d)
    mid: FloatArray = (s + e) / 2.0
    corners = points[circle.covers]
    rel = corners - mid
    h = rel @ n
    if (h <= delta).any():
        return False

    def holds(t: float) -> bool:
        off = corners - (mid + t * n)
        return bool((np.hypot(off[:, 0], off[:, 1]) <= math.hypot(half, t) - delta).all())

    # Without the margin a corner v is inside for t >= (|v - mid|^2 - half^2) / (2 h);
    # the margin then costs a few bisection steps above that.
    lo = float(np.max((np.einsum("ij,ij->i", rel, rel) - half * half) / (2.0 * h)))
    step = max(delta, 1e-9 * (abs(lo) + half))
    hi = lo + step
    while not holds(hi):
        step *= 2.0
        hi = lo + step
        if step > 1e6 * (abs(lo) + half):
            return False
    for _ in range(60):
        m = (lo + hi) / 2.0
        if holds(m):
            hi = m
        else:
            lo = m
    t = hi
    # A radius of at least rho: |t| >= sqrt(rho^2 - half^2).
    least = math.sqrt(max(rho * rho - half * half, 0.0)) * (1.0 + 1e-12)
    if -least < t < least:
        if not major:
            return False
        t = least
    radius = math.hypot(half, t)
    centre = mid + t * n
    if radius < rho or not holds(t):
        return False
    circle.centre, circle.radius = centre, radius
    return True


def _covered(circle: _Circle, corners: list[list[float]], delta: float) -> bool:
    # Usually one or two corners: a loop over plain floats (scalar_hypot is the
    # function np.hypot is on arrays) costs less than four array operations.
    cx, cy = circle.centre.tolist()
    limit = circle.radius - delta
    return all(scalar_hypot(x - cx, y - cy) <= limit for x, y in corners)


def round_corners(
    points: Coords,
    *,
    turning_radius: float,
    tolerance: Tolerance,
    piece_turn: float = MAX_PIECE_TURN,
    single_arc: bool = False,
) -> Smoothed | Misfit:
    """Replace the corners of a reference path by turning arcs of radius >= ``turning_radius``.

    Parameters
    ----------
    points : (m + 1, 2) ndarray of float
        The reference path (source, turning points, destination).
    turning_radius : float
        ``R > 0``.
    tolerance : Tolerance
        ``tolerance.margin`` is the clearance kept from every turning point.
    piece_turn : float, default MAX_PIECE_TURN
        Largest turn of one Bezier piece.  The circles are ``R / cos(piece_turn / 2)``
        wide, so finer pieces (more of them) let tighter arcs fit: 8 % over ``R`` at
        the default, 0.5 % at ``FINE_PIECE_TURN``.
    single_arc : bool, default False
        Where one circle rounds every corner and an endpoint lies inside it, try the
        circle through both endpoints that holds the corners: the whole path one arc
        (under half a turn at the default pieces, any arc with finer ones).

    Returns
    -------
    Smoothed or Misfit
        A :class:`Misfit` names the reference edge where no arc of radius ``R`` fits
        (an endpoint inside the first or last circle, or an S-turn between circles
        that overlap).

    Examples
    --------
    >>> p = np.array([[0., 0.], [10., 0.], [10., 10.]])
    >>> s = round_corners(p, turning_radius=2.0, tolerance=Tolerance(10.0))
    >>> [piece.kind for piece in s.pieces], s.min_radius >= 2.0
    (['line', 'quadratic', 'quadratic', 'quadratic', 'line'], True)
    >>> round_corners(p, turning_radius=20.0, tolerance=Tolerance(10.0))
    Misfit(edge=0)
    """
    m = len(points) - 1
    rho = turning_radius / math.cos(piece_turn / 2.0) * (1.0 + _RADIUS_SLACK)
    delta = tolerance.margin
    phi = deflections(points)
    seg = points[1:] - points[:-1]
    units = seg / np.hypot(seg[:, 0], seg[:, 1])[:, None]
    # Every corner's turn sense and first circle centre at once (the same element-wise
    # operations as per corner; straight-on corners are skipped below, so their 0 / 0
    # is never used).
    u_in, u_out = units[:-1], units[1:]
    turns = np.where(u_in[:, 0] * u_out[:, 1] - u_in[:, 1] * u_out[:, 0] > 0, 1.0, -1.0).tolist()
    bend = u_out - u_in
    with np.errstate(invalid="ignore", divide="ignore"):
        inward = bend / np.hypot(bend[:, 0], bend[:, 1])[:, None]
    centres = points[1:m] + (rho - delta) * inward
    coords = points.tolist()
    circles: list[_Circle] = [_Circle(points[0].copy(), 0.0, 1.0, [0])]
    for k in range(1, m):
        if phi[k - 1] <= tolerance.angle:
            continue
        turn = turns[k - 1]
        circle = _Circle(centres[k - 1], rho, turn, [k])
        last = circles[-1]
        if len(circles) > 1 and last.turn == turn:
            if _covered(last, [coords[k]], delta):
                last.covers.append(k)
                continue
            while (
                len(circles) > 1
                and circles[-1].turn == turn
                and _covered(circle, [coords[j] for j in circles[-1].covers], delta)
            ):
                circle.covers = circles.pop().covers + circle.covers
        circles.append(circle)
    circles.append(_Circle(points[m].copy(), 0.0, 1.0, [m]))
    if len(circles) > 2:
        _through_endpoint(circles[0], circles[1], points, delta)
        _through_endpoint(circles[-1], circles[-2], points, delta)
    # Each fix either merges two circles or moves one off an endpoint for good.

    # The tangent of every consecutive pair, kept up to date as circles merge: a merge
    # changes only the two links beside the new circle, so the others are not asked for
    # again (a tangent is a function of its two circles' values, nothing else).
    links = _links(circles)
    headings = [_heading(link) for link in links]
    # Arc angle of every turning circle, found when first needed (None until then),
    # and whether its arc has passed _first_bad's tests: both are functions of the
    # circle and its two links, so both are forgotten together when those change
    # (the tests were most of the merge loop's time, asked again of every arc).
    angles: list[float | None] = [None] * len(circles)
    passed = [False] * len(circles)
    both_tried = False
    # Arcs further round than this are taken to run backwards, except the one arc of a
    # circle put through both endpoints, which runs from one to the other by design.
    max_arc = _MAX_ARC
    for _ in range(_MAX_MERGES):
        bad = _first_bad(
            circles, links, headings, angles, passed, turning_radius, tolerance, piece_turn,
            max_arc, points if single_arc else None,
        )  # fmt: skip
        if bad is None:
            return _assemble(circles, tolerance, links, headings, angles, piece_turn)
        kind, i = bad
        if kind == "link":
            # No tangent from circle i to circle i + 1: only two turning circles of the
            # same sense can be replaced by one that contains both corners.
            j = i + 1 if _mergeable(circles, i, i + 1) else None
            blame = circles[i].covers[-1]
        else:
            # The arc on circle i would run backwards: its corners sit too close to a
            # neighbour's, so one circle must take both.
            j = next((j for j in (i + 1, i - 1) if _mergeable(circles, i, j)), None)
            blame = max(circles[i].covers[0] - 1, 0)
        if j is None and kind == "link" and len(circles) > 2:
            # An endpoint inside a (merged) circle: let the circle make room for it.
            end, ring = (circles[0], circles[1]) if i == 0 else (circles[-1], circles[-2])
            if i in (0, len(circles) - 2) and _through_endpoint(end, ring, points, delta):
                # Only the two links of the moved circle change.
                r = 1 if i == 0 else len(circles) - 2
                for q in (r - 1, r):
                    links[q] = _tangent(circles[q], circles[q + 1])
                    headings[q] = _heading(links[q])
                angles[r - 1] = angles[r] = angles[r + 1] = None
                passed[r - 1] = passed[r] = passed[r + 1] = False
                continue
        if j is None and kind == "link" and len(circles) == 3 and single_arc and not both_tried:
            # One circle rounds every corner and an endpoint still lies inside it (a
            # robot parked on each side of one rack, near it): a circle through both
            # endpoints that holds the corners is the whole path, a single arc.
            both_tried = True
            # The default pieces take the flattest arc only (under a half turn); the
            # finer ones, the last try, also the arc the long way round.
            if _through_both(circles, points, rho, delta, major=piece_turn < MAX_PIECE_TURN):
                links = _links(circles)
                headings = [_heading(link) for link in links]
                angles = [None] * 3
                passed = [False] * 3
                max_arc = 2.0 * math.pi
                continue
        if j is None:
            return Misfit(blame)
        lo, hi = min(i, j), max(i, j)
        merged = _enclosing(circles[lo], circles[hi], coords, rho, delta)
        circles[lo : hi + 1] = [merged]
        # Links lo - 1 .. hi become the two beside the merged circle (lo >= 1 and
        # hi <= len - 2 before the merge: both are turning circles).
        pair = [_tangent(circles[lo - 1], merged), _tangent(merged, circles[lo + 1])]
        links[lo - 1 : hi + 1] = pair
        headings[lo - 1 : hi + 1] = [_heading(link) for link in pair]
        angles[lo : hi + 1] = [None]
        angles[lo - 1] = angles[lo + 1] = None
        passed[lo : hi + 1] = [False]
        passed[lo - 1] = passed[lo + 1] = False
    return Misfit(0)


_Link = tuple[_XY, _XY, _XY] | None


def _heading(link: _Link) -> float:
    """Return the direction angle of a link's tangent (0 for a missing link)."""
    if link is None:
        return 0.0
    u = link[2]
    return math.atan2(u[1], u[0])


def _links(circles: list[_Circle]) -> list[_Link]:
    """Return the tangent of every consecutive pair of circles (None where there is none)."""
    return [_tangent(a, b) for a, b in itertools.pairwise(circles)]


def _arc_angle(
    circles: list[_Circle], headings: list[float], angles: list[float | None], i: int
) -> float:
    """Return (and keep) the angle turned on circle ``i`` between its two links."""
    angle = angles[i]
    if angle is None:
        # The turn from heading in to heading out in the circle's sense, in [0, 2 pi).
        angle = (circles[i].turn * (headings[i] - headings[i - 1])) % (2.0 * math.pi)
        angles[i] = angle
    return angle


def _first_bad(
    circles: list[_Circle],
    links: list[_Link],
    headings: list[float],
    angles: list[float | None],
    passed: list[bool],
    radius: float,
    tolerance: Tolerance,
    piece_turn: float,
    max_arc: float,
    points: Coords | None,
) -> tuple[str, int] | None:
    """Find the first link without a tangent, else the first backward-running arc.

    An arc bent so little that its control points lie within a few thousand units of
    rounding of its chord counts as running backwards when its pieces, as they will be
    stored, turn tighter than ``radius``: far from the origin the rounding of the
    stored points, not the circle, sets such an arc's curvature (5e8 extents out an
    arc of 0.003 rad on a circle of 1.66 came back with radius 1.03).  One circle
    round both corners (a merge) has no such arc.  Arcs marked in ``passed`` are not
    tested again; those that pass are marked.

    Given the reference ``points``, an arc whose tangent to the next turning circle
    heads against the reference edge between their corners runs backwards too: two
    circles of nearly one centre (the corners of one face of a grown rack) are joined
    across their tops, and each arc, under the limit alone, makes a loop with the other.
    """
    if None in links:
        return ("link", links.index(None))
    for i in range(1, len(circles) - 1):
        if passed[i]:
            continue
        angle = _arc_angle(circles, headings, angles, i)
        if angle > max_arc:
            return ("arc", i)
        if _MIN_ARC < angle and _flat(circles[i], links, i, angle, radius, tolerance, piece_turn):
            return ("arc", i)
        link = links[i]
        if points is not None and i + 2 < len(circles) and link is not None:
            edge = points[circles[i + 1].covers[0]] - points[circles[i].covers[-1]]
            if link[2][0] * edge[0] + link[2][1] * edge[1] < 0.0:
                return ("arc", i)
        passed[i] = True
    return None


def _flat(
    circle: _Circle,
    links: list[_Link],
    i: int,
    angle: float,
    radius: float,
    tolerance: Tolerance,
    piece_turn: float,
) -> bool:
    """Whether the stored pieces of circle ``i``'s arc turn tighter than ``radius``."""
    half = min(angle, piece_turn) / 2.0
    if circle.radius * math.tan(half) * math.sin(half) > _FLAT_ROUNDINGS * tolerance.rounding:
        return False
    start, end = links[i - 1], links[i]
    assert start is not None and end is not None  # noqa: S101 - no link is missing
    pieces = _arc_pieces(circle, start[1], end[0], angle, piece_turn)
    return min(quad_min_radius(*p.points) for p in pieces) < radius


def _mergeable(circles: list[_Circle], i: int, j: int) -> bool:
    """Whether circles i and j are both turning circles (not endpoints) of one sense."""
    inner = range(1, len(circles) - 1)
    return i in inner and j in inner and circles[i].turn == circles[j].turn


def _assemble(
    circles: list[_Circle],
    tolerance: Tolerance,
    links: list[_Link],
    headings: list[float],
    angles: list[float | None],
    piece_turn: float,
) -> Smoothed:
    # Every piece's points go into one list, made one array at the end, and each piece
    # is a view of its rows (the same values as an array apiece): the collision
    # samples then start from that array, not from dozens of pieces joined again.
    flat: list[float] = []
    arcs: list[int] = []  # the first row of each quadratic piece
    sizes: list[int] = []
    halves: list[tuple[int, int]] = []
    cursor: _XY = circles[0].centre
    for i, link in enumerate(links):
        assert link is not None  # noqa: S101 - _first_bad found none missing
        start, end, _ = link
        circle = circles[i]
        if i > 0:
            angle = _arc_angle(circles, headings, angles, i)
            if angle > _MIN_ARC:
                arc = _arc_points(circle, cursor, start, angle, piece_turn)
                n = len(arc) // 6
                # Blame the incoming reference edge for the first half of the turn and
                # the outgoing one for the second.
                first, second = circle.covers[0] - 1, circle.covers[-1]
                for j in range(n):
                    pos = 2 * j + 1 - n
                    halves.append(
                        (first, first)
                        if pos < 0
                        else (second, second)
                        if pos > 0
                        else (first, second)
                    )
                    arcs.append(len(flat) // 2 + 3 * j)
                flat += arc
                sizes += [3] * n
                cursor = start
        target = end if i + 1 < len(links) else circles[-1].centre
        if math.dist(cursor, target) > tolerance.snap:
            flat += (*_floats(cursor), *_floats(target))
            sizes.append(2)
            halves.append((circle.covers[-1], circle.covers[-1]))
        cursor = target
    if not flat:
        return Smoothed((), (), None)
    buf = np.array(flat).reshape(-1, 2)
    # The path ends exactly at the destination.
    if not np.array_equal(buf[-1], circles[-1].centre):
        buf[-1] = circles[-1].centre
    rows = list(itertools.accumulate(sizes, initial=0))
    pieces = tuple(
        Piece("line" if b - a == 2 else "quadratic", buf[a:b]) for a, b in itertools.pairwise(rows)
    )
    # All arcs in one call (the same radii as quad_min_radius of each).
    radii = quad_min_radii(buf[np.array(arcs)[:, None] + np.arange(3)]) if arcs else []
    return Smoothed(pieces, tuple(halves), min(radii) if radii else None, buf)
