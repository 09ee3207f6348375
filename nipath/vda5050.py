"""VDA 5050 orders: one order per planned robot, its path as an exact degree-2 NURBS.

VDA 5050 (version 2.1.0) is the protocol between a fleet's master control and its
vehicles.  :func:`to_vda5050` turns a plan into one *order* per planned robot: two
nodes (source and destination) and one edge between them whose ``trajectory`` is the
robot's exact path.  A quadratic Bezier piece is a degree-2 B-spline segment, and a
line is one after degree elevation (its middle control point at the midpoint), so the
NURBS holds the path exactly: weights 1, a clamped knot vector in ``[0, 1]`` with a
double knot at each piece boundary (placed at the fraction of the path's length).

Units: VDA 5050 positions and lengths are metres, so map coordinates are divided by
the request's ``motion.units_per_meter`` (default 1).  Angles are radians,
counter-clockwise from the x axis.

The frame: a VDA 5050 map is right-handed (x right, y up, ``theta`` counter-clockwise),
and an SVG drawing is y down.  ``vda5050.frame`` says how map points become VDA 5050
points: ``{"y_up": bool, "origin": [ox, oy]}``, ``origin`` the map point that becomes
(0, 0).  With ``y_up``, ``x' = (x - ox) / upm`` and ``y' = (oy - y) / upm``; headings
become ``-theta``, NURBS control points convert as positions do, and a corridor's
``leftWidth`` and ``rightWidth`` swap (left of the drawn path is right of the mirrored
one).  Without ``y_up``, ``y' = (y - oy) / upm``.  The default for an SVG map is y up
with the origin at the drawing's bottom-left corner (the root ``viewBox``'s min-x and
min-y + height, in the request's ``map.units``; without a ``viewBox``, its ``height``,
then the top of the map's bounds), so that the orders are the drawing as seen, not its
mirror image; for other maps it is no change (y up already, origin (0, 0)).  The
response and the pictures are in map coordinates whatever the frame.

The edge's optional ``corridor`` says how far the vehicle may leave its trajectory to
either side (:func:`corridor_widths`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from nipath._types import Coords, FloatArray
from nipath.errors import InputError
from nipath.io import resolve_map
from nipath.io.svg_page import svg_page
from nipath.motion import Motion, parse_motion, pieces_from_segments, split_at, timing
from nipath.pieces import Piece

__all__ = [
    "VDA5050_VERSION",
    "OrderOptions",
    "corridor_widths",
    "map_frame",
    "nurbs",
    "parse_vda5050",
    "to_vda5050",
]

VDA5050_VERSION = "2.1.0"
_KEYS = {"manufacturer", "serial_numbers", "map_id", "order_id_prefix", "timestamp", "frame"}
#: Corridor sampling: about this many samples per path and per map extent.
_CORRIDOR_SAMPLES = 64
#: Sphere-tracing steps along each normal; every step is safe, so fewer only narrow it.
_TRACE_STEPS = 16
#: A ray stops once its step is below this fraction of the sample spacing.
_TRACE_STOP = 1e-2
#: Nearest path samples looked at to find one of another path.
_NEIGHBOURS = 12
#: Corridors heed the waits (pairs of samples never there at once) for fleets of up to
#: this many robots.
_WAIT_ROBOTS = 400


@dataclass(frozen=True, slots=True)
class OrderOptions:
    """The order header fields, from the request's optional ``vda5050`` object.

    Attributes
    ----------
    manufacturer : str
        The vehicles' manufacturer (``manufacturer`` field of every order).
    serial_numbers : mapping of str to str
        Robot id to the vehicle's ``serialNumber``; a robot not listed uses its id.
    map_id : str
        ``mapId`` of the node positions.
    order_id_prefix : str
        ``orderId`` is this prefix followed by the robot id.
    timestamp : str or None
        ISO 8601 time of the orders; ``None`` means now (a timing field: it changes from
        call to call).
    y_up : bool or None
        Mirror y into the VDA 5050 frame (``frame.y_up``); None: the map's default (y up
        for SVG maps).
    origin : tuple of float or None
        The map point that becomes (0, 0) (``frame.origin``); None: the map's default.
    """

    manufacturer: str = "nipath"
    serial_numbers: Mapping[str, str] = field(default_factory=dict)
    map_id: str = "map"
    order_id_prefix: str = "nipath-"
    timestamp: str | None = None
    y_up: bool | None = None
    origin: tuple[float, float] | None = None


def _frame(value: Any, where: str) -> tuple[bool | None, tuple[float, float] | None]:
    """Read ``vda5050.frame``: ``{"y_up": bool, "origin": [x, y]}``, both optional."""
    if value is None:
        return None, None
    if not isinstance(value, dict):
        raise InputError(where, 'must be an object: {"y_up": bool, "origin": [x, y]}')
    unknown = sorted(set(value) - {"y_up", "origin"})
    if unknown:
        raise InputError(f"{where}.{unknown[0]}", "unknown field; allowed: origin, y_up")
    y_up = value.get("y_up")
    if y_up is not None and not isinstance(y_up, bool):
        raise InputError(f"{where}.y_up", f"must be true or false, got {y_up!r}")
    origin = value.get("origin")
    if origin is None:
        return y_up, None
    ok = isinstance(origin, list | tuple) and len(origin) == 2
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)
    if not ok or not all(math.isfinite(float(v)) and abs(float(v)) <= 1e100 for v in origin):
        raise InputError(f"{where}.origin", f"must be a point [x, y] in map units, got {origin!r}")
    return y_up, (float(origin[0]), float(origin[1]))


def _string(value: Any, where: str) -> str:
    if not isinstance(value, str):
        raise InputError(where, f"must be a string, got {value!r}")
    return value


def parse_vda5050(
    value: Any, robot_ids: Sequence[str] = (), where: str = "vda5050"
) -> OrderOptions:
    """Validate the request's ``vda5050`` object.

    Parameters
    ----------
    value : dict or None
        ``manufacturer``, ``serial_numbers`` (robot id to serial number), ``map_id``,
        ``order_id_prefix``, ``timestamp`` and ``frame`` (``{"y_up", "origin"}``, see
        the module docstring), all optional.
    robot_ids : sequence of str
        The request's robot ids: ``serial_numbers`` may only name these.
    where : str, default "vda5050"
        Location used in error messages.

    Returns
    -------
    OrderOptions

    Raises
    ------
    InputError
        If a field is unknown or of the wrong type, ``serial_numbers`` names an unknown
        robot, or ``timestamp`` is not an ISO 8601 time.

    Examples
    --------
    >>> parse_vda5050({"manufacturer": "acme", "serial_numbers": {"r1": "AGV-7"}}, ["r1"])
    OrderOptions(manufacturer='acme', serial_numbers={'r1': 'AGV-7'}, map_id='map', \
order_id_prefix='nipath-', timestamp=None, y_up=None, origin=None)
    >>> parse_vda5050({"serial_numbers": {"r9": "x"}}, ["r1"])
    Traceback (most recent call last):
    ...
    nipath.errors.InputError: vda5050.serial_numbers.r9: is not a robot id of this request
    """
    if value is None:
        return OrderOptions()
    if not isinstance(value, dict):
        raise InputError(where, "must be an object")
    unknown = sorted(set(value) - _KEYS)
    if unknown:
        raise InputError(
            f"{where}.{unknown[0]}", f"unknown field; allowed: {', '.join(sorted(_KEYS))}"
        )
    serials = value.get("serial_numbers") or {}
    if not isinstance(serials, dict):
        raise InputError(f"{where}.serial_numbers", "must be an object: robot id -> serial number")
    known = set(robot_ids)
    for rid, serial in serials.items():
        if rid not in known:
            raise InputError(f"{where}.serial_numbers.{rid}", "is not a robot id of this request")
        _string(serial, f"{where}.serial_numbers.{rid}")
    stamp = value.get("timestamp")
    if stamp is not None:
        _string(stamp, f"{where}.timestamp")
        try:
            parsed = datetime.fromisoformat(stamp)
        except ValueError:
            parsed = None
        if parsed is None or "T" not in stamp or parsed.tzinfo is None:
            raise InputError(
                f"{where}.timestamp",
                f"must be an ISO 8601 date-time with a time zone, such as "
                f"2026-03-11T11:40:03.12Z, got {stamp!r}",
            )
    defaults = OrderOptions()
    y_up, origin = _frame(value.get("frame"), f"{where}.frame")
    return OrderOptions(
        manufacturer=_string(
            value.get("manufacturer", defaults.manufacturer), f"{where}.manufacturer"
        ),
        serial_numbers=dict(serials),
        map_id=_string(value.get("map_id", defaults.map_id), f"{where}.map_id"),
        order_id_prefix=_string(
            value.get("order_id_prefix", defaults.order_id_prefix), f"{where}.order_id_prefix"
        ),
        timestamp=stamp,
        y_up=y_up,
        origin=origin,
    )


def _controls(pieces: Sequence[Piece]) -> FloatArray:
    """Return the ``(n, 3, 2)`` quadratic control points of the pieces.

    A line is degree-elevated: its middle control point is its midpoint.
    """
    return np.stack(
        [
            p.points
            if p.kind == "quadratic"
            else np.array([p.points[0], 0.5 * (p.points[0] + p.points[1]), p.points[1]])
            for p in pieces
        ]
    )


def _lengths(ctrl: FloatArray) -> FloatArray:
    """Return the arc lengths of quadratic pieces ``(n, 3, 2)``, all at once.

    The closed form of :func:`nipath.geometry.quad_length`, vectorised: with
    ``a = p1 - p0``, ``c = p2 - 2 p1 + p0``, ``|B'| = 2 |c| sqrt(s^2 + h^2)``.
    """
    a = ctrl[:, 1] - ctrl[:, 0]
    c = ctrl[:, 2] - 2.0 * ctrl[:, 1] + ctrl[:, 0]
    cc = np.einsum("ij,ij->i", c, c)
    straight = 2.0 * np.hypot(a[:, 0], a[:, 1])
    # Nearly straight (an elevated line leaves rounding noise in c): the closed form
    # would cancel, and 2 |a| is then exact to far below rounding.
    curve = cc > 1e-18 * straight * straight
    safe = np.where(curve, cc, 1.0)
    h = np.abs(a[:, 0] * c[:, 1] - a[:, 1] * c[:, 0]) / safe
    s0 = np.einsum("ij,ij->i", a, c) / safe
    hs = np.where(h > 0.0, h, 1.0)

    def prim(s: FloatArray) -> FloatArray:
        tail = np.where(h > 0.0, h * h * np.arcsinh(s / hs), 0.0)
        return s * np.hypot(s, h) + tail  # type: ignore[no-any-return]

    curved = np.sqrt(safe) * (prim(s0 + 1.0) - prim(s0))
    return np.where(curve, curved, straight)


def nurbs(pieces: Sequence[Piece], units_per_meter: float = 1.0) -> dict[str, Any]:
    """Return a path as a VDA 5050 ``trajectory``: an exact degree-2 NURBS in metres.

    Parameters
    ----------
    pieces : sequence of Piece
        The exact path (map units).
    units_per_meter : float, default 1.0

    Returns
    -------
    dict
        ``degree`` 2, ``knotVector`` (``2 n + 4`` values for ``n`` pieces: a clamped
        vector with a double knot at each piece boundary, at its fraction of the path's
        length) and ``controlPoints`` (``2 n + 1`` points, ``weight`` 1).

    Examples
    --------
    >>> line = Piece("line", np.array([[0., 0.], [2., 0.]]))
    >>> arc = Piece("quadratic", np.array([[2., 0.], [3., 0.], [3., 1.]]))
    >>> t = nurbs([line, arc])
    >>> [round(k, 4) for k in t["knotVector"]]
    [0.0, 0.0, 0.0, 0.552, 0.552, 1.0, 1.0, 1.0]
    >>> [(p["x"], p["y"]) for p in t["controlPoints"]]
    [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (3.0, 1.0)]
    """
    ctrl = _controls(pieces)
    return _nurbs(ctrl, _lengths(ctrl), units_per_meter)


def _nurbs(ctrl: FloatArray, lengths: FloatArray, units_per_meter: float) -> dict[str, Any]:
    """:func:`nurbs` of pieces given as quadratic control points and their lengths."""
    total = float(lengths.sum())
    bounds = np.cumsum(lengths)[:-1] / total if total > 0 else np.zeros(0)
    if len(bounds) and (bounds[0] <= 0.0 or np.any(np.diff(bounds) <= 0.0) or bounds[-1] >= 1.0):
        # A piece of (numerically) zero length: fall back to equal spans.
        bounds = np.arange(1, len(ctrl)) / len(ctrl)
    knots = [0.0, 0.0, 0.0, *np.repeat(bounds, 2).tolist(), 1.0, 1.0, 1.0]
    points = np.concatenate([ctrl[0, :1], ctrl[:, 1:].reshape(-1, 2)]) / units_per_meter
    return {
        "degree": 2,
        "knotVector": knots,
        "controlPoints": [{"x": x, "y": y, "weight": 1.0} for x, y in points.tolist()],
    }


def _samples(ctrl: FloatArray, lengths: FloatArray, spacing: float) -> tuple[Coords, FloatArray]:
    """Points along a path about ``spacing`` apart (ends included) and their unit tangents.

    ``ctrl`` are the pieces as quadratics (``(n, 3, 2)``), ``lengths`` their lengths.
    """
    n = np.maximum(1, np.ceil(lengths / spacing)).astype(int)
    piece = np.concatenate([[0], np.repeat(np.arange(len(n)), n)])
    # Parameters 1/n, 2/n, ..., 1 on each piece, after t = 0 on the first.
    step = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1
    t = np.concatenate([[0.0], step / np.repeat(n, n)])[:, None]
    p0, p1, p2 = ctrl[piece, 0], ctrl[piece, 1], ctrl[piece, 2]
    s = 1.0 - t
    pts = s * s * p0 + 2.0 * s * t * p1 + t * t * p2
    tan = s * (p1 - p0) + t * (p2 - p1)
    norm = np.hypot(tan[:, 0], tan[:, 1])
    return pts, tan / np.where(norm > 0.0, norm, 1.0)[:, None]


def _bounds_distance(points: Coords, bounds: Sequence[float] | None) -> FloatArray:
    if bounds is None:
        return np.full(len(points), np.inf)
    x0, y0, x1, y1 = bounds
    x, y = points[:, 0], points[:, 1]
    return np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y])  # type: ignore[no-any-return]


def _extent(
    obstacles: Sequence[ArrayLike],
    bounds: Sequence[float] | None,
    paths: Mapping[str, FloatArray],
) -> float:
    """Return the largest extent of the obstacles, bounds and paths (1 if there is none)."""
    parts = [np.asarray(o, dtype=float).reshape(-1, 2) for o in obstacles]
    parts += [c.reshape(-1, 2) for c in paths.values()]
    if bounds is not None:
        parts.append(np.asarray(bounds, dtype=float).reshape(2, 2))
    xy = np.concatenate(parts)
    extent = float(np.max(np.ptp(xy, axis=0))) if len(xy) else 0.0
    return extent if extent > 0.0 else 1.0


def _ring_samples(obstacles: Sequence[ArrayLike], spacing: float) -> Coords:
    """Points along every obstacle's boundary, at most ``spacing`` apart."""
    out = [np.zeros((0, 2))]
    for ring in obstacles:
        a = np.asarray(ring, dtype=float)
        b = np.roll(a, -1, axis=0)
        n = np.maximum(1, np.ceil(np.hypot(*(b - a).T) / spacing)).astype(int)
        edge = np.repeat(np.arange(len(a)), n)
        # Position of each sample along its edge: 0, 1/n, ..., (n-1)/n.
        frac = (np.arange(len(edge)) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        out.append(a[edge] + frac[:, None] * (b - a)[edge])
    return np.concatenate(out)


def corridor_widths(
    paths: Mapping[str, Sequence[Piece]],
    waves: Mapping[str, int],
    *,
    obstacles: Sequence[ArrayLike],
    bounds: Sequence[float] | None,
    robot_radius: float,
    clearance: float,
    parked: Mapping[int, ArrayLike] | None = None,
) -> dict[str, tuple[float, float]]:
    """Return the free room ``(left, right)`` along each path, in map units.

    Parameters
    ----------
    paths : mapping of str to sequence of Piece
        Robot id to its exact path.
    waves : mapping of str to int
        Robot id to its wave; only paths of the same wave narrow each other.
    obstacles : sequence of (k, 2) array_like
        The obstacles as given (rings; a closing point does no harm).
    bounds : sequence of four float or None
        ``[xmin, ymin, xmax, ymax]``.
    robot_radius, clearance : float
        As in the request.
    parked : mapping of int to (m, 2) array_like, optional
        Wave to where the robots not driving in it stand (robots of earlier waves at
        their destinations, of later waves and discarded ones at their sources); the
        room keeps ``2 robot_radius + clearance`` from them.

    Returns
    -------
    dict of str to (float, float)
        How far the robot's centre may leave its path to the left and to the right
        (looking along the path) anywhere along it, and still keep ``robot_radius`` from
        every obstacle and the bounds, and the robots' separation from parked robots.
        Towards another path of the same wave the room is split: each robot may use half
        of the gap between their footprints, so both may deviate at once.

    Notes
    -----
    Sampled, and conservative.  Each path is sampled ``h`` apart, ``h`` the larger of
    1/64 of the map's extent and 1/64 of the path's length; obstacle boundaries and
    other paths are sampled too (``delta`` = 1/64 of the extent, and their own ``h``).
    From each sample the room along the normal is found by sphere tracing: step by the
    clearance left (distance to the nearest obstacle sample, less half its spacing, less
    the radius), so every point passed is free; a ray stops where its step falls below
    ``h / 100``, after 16 steps, or once it is wider than a finished ray of the same
    side (it can no longer lower the minimum).  Stopping early only narrows the
    corridor.  The radius (and the gap to other robots) is increased by ``h / 2``, so
    that the corridor between two samples is covered too, where the path is straight (on
    an arc of radius ``rho`` the rays spread apart by a further factor ``1 + w / rho`` at
    width ``w``).  The edge's width is the smallest over its samples, at most the map's
    extent.
    """
    ctrls = {r: _controls(pieces) for r, pieces in paths.items()}
    out = _corridor_trace(
        ctrls, {r: _lengths(c) for r, c in ctrls.items()}, waves, obstacles=obstacles,
        bounds=bounds, robot_radius=robot_radius, clearance=clearance, parked=parked,
    )  # fmt: skip
    return {r: (float(p.left.min()), float(p.right.min())) for r, p in out.items()}


@dataclass(frozen=True)
class _Profile:
    """The room along one path: per sample, its arc length and the widths either side."""

    station: FloatArray
    left: FloatArray
    right: FloatArray
    #: The samples' nominal spacing (the widths were traced to hold that far apart).
    spacing: float

    def cover(self) -> tuple[FloatArray, FloatArray]:
        """Return where each sample's widths hold: half-way to its neighbours."""
        mid = (self.station[1:] + self.station[:-1]) / 2.0
        return np.concatenate([[-np.inf], mid]), np.concatenate([mid, [np.inf]])

    def within(self, a: float, b: float) -> tuple[float, float]:
        """Return the least room either side over the arc lengths ``[a, b]``."""
        lo, hi = self.cover()
        keep = (lo < b) & (hi > a)
        if not keep.any():  # a stretch shorter than a sample's share, at its edge
            keep = (lo <= b) & (hi >= a)
        return float(self.left[keep].min()), float(self.right[keep].min())

    def changes(self, unit: float) -> list[float]:
        """Return the arc lengths where the room changes markedly, to cut the path at.

        The room (both sides together) is put in classes: none, then factors of two
        from ``unit``; a cut falls half-way between two samples of different classes
        where both runs are at least three samples long.
        """
        w = self.left + self.right
        cls = np.where(w <= 0.0, -1, np.clip(np.floor(np.log2(np.maximum(w, 1e-300) / unit)), 0, 8))
        runs: list[tuple[int, int, float]] = []
        start = 0
        for k in range(1, len(cls) + 1):
            if k == len(cls) or cls[k] != cls[start]:
                runs.append((start, k - 1, float(cls[start])))
                start = k
        out = []
        for (a0, a1, _), (b0, b1, _) in itertools.pairwise(runs):
            if a1 - a0 >= 2 and b1 - b0 >= 2:
                out.append(float((self.station[a1] + self.station[b0]) / 2.0))
        return out


def _corridor_trace(
    paths: Mapping[str, FloatArray],
    path_lengths: Mapping[str, FloatArray],
    waves: Mapping[str, int],
    *,
    obstacles: Sequence[ArrayLike],
    bounds: Sequence[float] | None,
    robot_radius: float,
    clearance: float,
    parked: Mapping[int, ArrayLike] | None,
    waits: Mapping[str, Sequence[tuple[str, float, float]]] | None = None,
    profile: bool = False,
) -> dict[str, _Profile]:
    """Trace the room along every path (see :func:`corridor_widths`).

    With ``profile`` every ray is traced to its end (the widths of every sample hold);
    without, a ray stops once it is wider than a finished ray of its side, which is
    all the least width needs.  ``waits[r]`` lists ``(other, at, distance)``: ``r``
    holds at arc length ``at`` until ``other`` is at ``distance``.  A sample of ``r``
    past ``at`` then never meets ``other`` short of ``distance``, and a sample of
    ``other`` short of ``distance`` never meets ``r`` past ``at``: such pairs of samples
    do not narrow each other (the two robots are never there at once).
    """
    if not paths:
        return {}
    scale = _extent(obstacles, bounds, paths)
    radius = robot_radius
    gap = 2.0 * radius + clearance
    ids = list(paths)
    ctrls = [paths[r] for r in ids]
    lengths = [path_lengths[r] for r in ids]
    spacing = np.array([max(scale, float(ln.sum())) / _CORRIDOR_SAMPLES for ln in lengths])
    sampled = [_samples(c, ln, float(h)) for c, ln, h in zip(ctrls, lengths, spacing, strict=True)]
    counts = np.array([len(s[0]) for s in sampled])
    owner = np.repeat(np.arange(len(ids)), counts)
    pts = np.concatenate([s[0] for s in sampled])
    tan = np.concatenate([s[1] for s in sampled])
    left = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    # Rays: every sample twice, to the left (group 2 i) and to the right (2 i + 1).
    origin = np.concatenate([pts, pts])
    normal = np.concatenate([left, -left])
    ray_owner = np.concatenate([owner, owner])
    group = 2 * ray_owner + np.repeat([0, 1], len(pts))
    h = spacing[ray_owner]
    wave_of = np.array([waves.get(r, 1) for r in ids])
    delta = scale / _CORRIDOR_SAMPLES
    ring = _ring_samples(obstacles, delta)
    obstacle_tree = cKDTree(ring) if len(ring) else None
    # Arc length of every sample (its chords, scaled to the exact length).
    station = np.zeros(len(pts))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    for k, (a, c) in enumerate(zip(starts.tolist(), counts.tolist(), strict=True)):
        seg = np.hypot(*np.diff(pts[a : a + c], axis=0).T)
        run = np.concatenate([[0.0], np.cumsum(seg)])
        total = float(lengths[k].sum())
        station[a : a + c] = run * (total / run[-1]) if run[-1] > 0 else run
    # One tree of path samples per wave with two or more paths; labelled by robot.
    wave_trees = {}
    for w in np.unique(wave_of):
        members = np.flatnonzero(wave_of == w)
        if len(members) > 1:
            sel = np.isin(owner, members)
            slack = float(spacing[members].max()) / 2.0
            wave_trees[int(w)] = (cKDTree(pts[sel]), owner[sel], slack, np.flatnonzero(sel))
    ray_wave = wave_of[ray_owner]
    parked_trees = {
        int(w): cKDTree(np.asarray(xy, dtype=float).reshape(-1, 2))
        for w, xy in (parked or {}).items()
        if len(np.asarray(xy).reshape(-1, 2))
    }
    # Per sample and robot, the arc lengths of that robot's path it may meet: at least
    # ``low``, at most ``high`` (rows: samples; columns: robots).  Only for fleets of
    # at most _WAIT_ROBOTS robots (the tables grow with samples times robots); larger
    # ones keep every other path, which only narrows the corridors.
    low = high = None
    # Where each sample's widths hold (half-way to the next, and a little more).
    eps = 1e-6 * max(float(ln.sum()) for ln in lengths)
    cover_lo = station - spacing[owner] / 2.0 - eps
    cover_hi = station + spacing[owner] / 2.0 + eps
    if waits and len(ids) <= _WAIT_ROBOTS:
        index = {r: k for k, r in enumerate(ids)}
        low = np.full((len(pts), len(ids)), -np.inf, dtype=np.float32)
        high = np.full((len(pts), len(ids)), np.inf, dtype=np.float32)
        for r, ws in waits.items():
            if r not in index:
                continue
            ra, rc = int(starts[index[r]]), int(counts[index[r]])
            for who, hold, dist in ws:
                if who not in index:
                    continue
                oa, oc = int(starts[index[who]]), int(counts[index[who]])
                k_r, k_o = index[r], index[who]
                # r past its hold (all of the sample's stretch): the other is at
                # ``dist`` or beyond.
                past = ra + np.flatnonzero(cover_lo[ra : ra + rc] > hold)
                low[past, k_o] = np.maximum(low[past, k_o], np.float32(dist))
                # The other short of ``dist``: r is at its hold or before.
                short = oa + np.flatnonzero(cover_hi[oa : oa + oc] < dist)
                high[short, k_r] = np.minimum(high[short, k_r], np.float32(hold))
        # float32 rounding must only ever keep a pair: widen by a few ulps of the path.
        ulp = np.float32(8.0 * np.spacing(np.float32(max(float(ln.sum()) for ln in lengths))))
        low -= ulp
        high += ulp
    ray_sample = np.concatenate([np.arange(len(pts)), np.arange(len(pts))])
    u = np.zeros(len(origin))
    best = np.full(2 * len(ids), np.inf)
    active = np.ones(len(origin), dtype=bool)
    for _ in range(_TRACE_STEPS):
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        q = origin[idx] + u[idx, None] * normal[idx]
        free = _bounds_distance(q, bounds)
        if obstacle_tree is not None:
            free = np.minimum(free, obstacle_tree.query(q)[0] - delta / 2.0)
        free = free - radius - h[idx] / 2.0
        for w, still in parked_trees.items():
            mine = np.flatnonzero(ray_wave[idx] == w)
            if len(mine):
                d_parked = still.query(q[mine])[0] - gap - h[idx[mine]] / 2.0
                free[mine] = np.minimum(free[mine], d_parked)
        # Only rays the obstacles let move need the (dearer) look at the other paths.
        moving = free > _TRACE_STOP * h[idx]
        for w, (tree, label, slack, which) in wave_trees.items():
            mine = np.flatnonzero((ray_wave[idx] == w) & moving)
            if not len(mine):
                continue
            k = min(_NEIGHBOURS, tree.n)
            d, j = tree.query(q[mine], k=k)
            d, j = d.reshape(len(mine), k), j.reshape(len(mine), k)
            foreign = label[np.minimum(j, tree.n - 1)] != ray_owner[idx[mine], None]
            foreign &= j < tree.n
            if low is not None and high is not None:
                rows = ray_sample[idx[mine], None]
                jj = which[np.minimum(j, tree.n - 1)]
                cols = owner[jj]
                foreign &= (cover_hi[jj] >= low[rows, cols]) & (cover_lo[jj] <= high[rows, cols])
            # The nearest sample of another path; if none is among the k nearest, the
            # k-th distance is still a lower bound on it.
            other = np.where(
                foreign.any(axis=1), np.where(foreign, d, np.inf).min(axis=1), d[:, -1]
            )
            room = (other - slack - h[idx[mine]] / 2.0 - gap - u[idx[mine]]) / 2.0
            free[mine] = np.minimum(free[mine], room)
        step = np.clip(free, 0.0, scale - u[idx])
        u[idx] += step
        done = idx[step <= _TRACE_STOP * h[idx]]
        np.minimum.at(best, group[done], u[done])
        active[done] = False
        if not profile:
            active &= u < best[group]
    n = len(pts)
    return {
        r: _Profile(
            station[starts[i] : starts[i] + counts[i]],
            u[starts[i] : starts[i] + counts[i]],
            u[n + starts[i] : n + starts[i] + counts[i]],
            float(spacing[i]),
        )
        for i, r in enumerate(ids)
    }


def _parked(request: dict[str, Any], waves: Mapping[str, int]) -> dict[int, Coords]:
    """Where the robots not driving in each wave stand while it drives."""
    out = {}
    for w in set(waves.values()):
        spots = [
            r["destination"] if waves.get(str(r["id"]), w) < w else r["source"]
            for r in request["robots"]
            if waves.get(str(r["id"])) != w
        ]
        spots += [p["position"] for p in request.get("parked") or []]
        out[w] = np.asarray(spots, dtype=float).reshape(-1, 2)
    return out


def _heading(a: FloatArray, b: FloatArray) -> float:
    return math.atan2(float(b[1] - a[1]), float(b[0] - a[0]))


def _end_headings(pieces: Sequence[Piece]) -> tuple[float, float]:
    first, last = pieces[0].points, pieces[-1].points
    start = _heading(first[0], first[1] if np.any(first[1] != first[0]) else first[-1])
    end = _heading(last[-2] if np.any(last[-2] != last[-1]) else last[0], last[-1])
    return start, end


def _timing(response: dict[str, Any], motion: Motion) -> dict[str, tuple[float, float]]:
    """Start and duration of each planned robot: as the response says, else computed."""
    planned = [
        f["properties"] for f in response["features"] if f["properties"].get("status") == "planned"
    ]
    if all(isinstance(p.get("start_s"), float) for p in planned) and all(
        isinstance(p.get("duration_s"), float) for p in planned
    ):
        # plan_json with ``motion`` has timed the plan already.
        return {str(p["robot_id"]): (p["start_s"], p["duration_s"]) for p in planned}
    found = timing(response, motion).robots
    return {rid: (r.start_s, r.duration_s) for rid, r in found.items()}


def map_frame(request: dict[str, Any], options: OrderOptions) -> tuple[bool, float, float]:
    """Return how map points become VDA 5050 points: ``(y_up, ox, oy)``.

    ``vda5050.frame`` as given; what it leaves out is the map's default: for an SVG map
    y up, with the origin at the drawing's bottom-left corner (its root ``viewBox``;
    without one its ``height``, then the top of the map's bounds or obstacles); for
    other maps no mirror and the origin (0, 0).

    Parameters
    ----------
    request : dict
        The request (its ``map`` is read).
    options : OrderOptions
        Its ``vda5050`` object, parsed.

    Returns
    -------
    tuple
        ``y_up`` and the origin ``(ox, oy)`` in map units.

    Examples
    --------
    >>> svg = ('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 120">'
    ...        '<rect x="10" y="10" width="5" height="5"/></svg>')
    >>> map_frame({"map": {"svg": svg}}, OrderOptions())
    (True, 0.0, 120.0)
    >>> map_frame({"map": {"obstacles": []}}, OrderOptions())
    (False, 0.0, 0.0)
    """
    map_ = request.get("map")
    svg = map_.get("svg") if isinstance(map_, dict) else None
    y_up = options.y_up if options.y_up is not None else isinstance(svg, str)
    if options.origin is not None:
        return y_up, options.origin[0], options.origin[1]
    if not isinstance(svg, str) or not isinstance(map_, dict):
        return y_up, 0.0, 0.0
    page = svg_page(svg, units=str(map_.get("units", "user")))
    if page is not None:
        return y_up, page[0], page[3]
    floor = resolve_map(request)[0]["map"]
    if floor.get("bounds") is not None:
        return y_up, 0.0, float(floor["bounds"][3])
    tops = [max(float(p[1]) for p in ring) for ring in floor.get("obstacles") or [] if ring]
    return y_up, 0.0, max(tops, default=0.0)


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-4] + "Z"


def _node(node_id: str, seq: int, xy: FloatArray, theta: float, upm: float, map_id: str) -> Any:
    return {
        "nodeId": node_id,
        "sequenceId": seq,
        "released": True,
        "nodePosition": {
            "x": float(xy[0]) / upm,
            "y": float(xy[1]) / upm,
            "theta": theta,
            "mapId": map_id,
        },
        "actions": [],
    }


def to_vda5050(request: dict[str, Any], response: dict[str, Any]) -> dict[str, Any]:
    """Return VDA 5050 orders for a plan: one per planned robot.

    Parameters
    ----------
    request : dict
        The request that was planned (its map, ``robot_radius``, ``clearance`` and the
        optional ``motion`` and ``vda5050`` objects are read).  Its map is not validated
        again: pass the request :func:`nipath.plan_json` accepted.
    response : dict
        Its response body from :func:`nipath.plan_json` (or over HTTP).

    Returns
    -------
    dict
        ``orders``: one entry per planned robot in request order,
        ``{"robot_id", "wave", "start_s", "duration_s", "order"}``, where ``order`` is
        the VDA 5050 order message and ``start_s`` / ``duration_s`` are ``null`` without
        ``motion``; ``discarded``: ``{"robot_id", "reason"}`` of the robots not planned.

    Raises
    ------
    InputError
        If the request's ``motion`` or ``vda5050`` object is invalid.
    ValueError
        If the response says its plan was not verified (such orders are not built), or
        its robots are not the request's.

    Examples
    --------
    >>> import nipath
    >>> req = {"map": {"obstacles": []}, "turning_radius": 0,
    ...        "robots": [{"id": "a", "source": [0, 0], "destination": [3, 4]}],
    ...        "vda5050": {"timestamp": "2026-01-01T00:00:00Z"}}
    >>> out = to_vda5050(req, nipath.plan_json(req))
    >>> edge = out["orders"][0]["order"]["edges"][0]
    >>> edge["length"], edge["trajectory"]["degree"], len(edge["trajectory"]["knotVector"])
    (5.0, 2, 6)
    """
    motion: Motion | None = parse_motion(request.get("motion"))
    robot_ids = [str(r["id"]) for r in request["robots"]]
    opts = parse_vda5050(request.get("vda5050"), robot_ids)
    if response["summary"].get("verified") is False:
        raise ValueError("the plan was not verified: no orders are built from it")
    # Robots already on the floor (committed, parked) follow the new ones; they have
    # orders of their own already and get none here.
    fleet = [str(c["id"]) for c in request.get("committed") or []]
    fleet += [str(p["id"]) for p in request.get("parked") or []]
    if [str(f["properties"]["robot_id"]) for f in response["features"]] != robot_ids + fleet:
        raise ValueError("the response's robots are not the request's")
    # The map as plain obstacles (SVG and GeoJSON maps are read again, not re-validated).
    floor = resolve_map(request)[0]["map"]
    upm = 1.0 if motion is None else motion.units_per_meter
    y_up, ox, oy = map_frame(request, opts)
    flip = np.array([1.0, -1.0 if y_up else 1.0])
    origin = np.array([ox, oy])

    def place(points: FloatArray) -> FloatArray:
        # map units -> the VDA 5050 frame, still in map units (upm divides later)
        return (np.asarray(points, dtype=float) - origin) * flip  # type: ignore[no-any-return]

    times = None if motion is None else _timing(response, motion)
    stamp = opts.timestamp or _now()
    planned: dict[str, tuple[Piece, ...]] = {}
    lengths: dict[str, float] = {}
    ctrls: dict[str, FloatArray] = {}
    spans: dict[str, FloatArray] = {}
    waves: dict[str, int] = {}
    waits: dict[str, list[dict[str, Any]]] = {}
    discarded = []
    # Committed robots' paths from where they are now, and how far along their own
    # orders' paths that is.
    offsets: dict[str, float] = {}
    others: dict[str, FloatArray] = {}
    for feature in response["features"]:
        props = feature["properties"]
        if props.get("status") == "committed":
            offsets[str(props["robot_id"])] = float(props["offset"])
            others[str(props["robot_id"])] = _controls(pieces_from_segments(props["segments"]))
    for feature in response["features"]:
        props = feature["properties"]
        rid = str(props["robot_id"])
        if props.get("status") in ("committed", "parked"):
            continue
        if props.get("status") != "planned":
            discarded.append({"robot_id": rid, "reason": props.get("reason")})
            continue
        planned[rid] = pieces_from_segments(props["segments"])
        lengths[rid] = props["length"]
        ctrls[rid] = _controls(planned[rid])
        spans[rid] = _lengths(ctrls[rid])
        waves[rid] = 1 if props.get("wave") is None else int(props["wave"])
        waits[rid] = list(props.get("waits") or [])
    # Ordered by waits, robots of any wave may drive at once: every path narrows every
    # other's corridor (a plan from before waits keeps its waves apart), except where
    # the waits keep the two from being there at once: a robot past its hold point
    # never meets the other short of the distance waited for.
    timed = any("waits" in f["properties"] for f in response["features"])
    together = dict.fromkeys(waves, 1) if timed else waves
    radius = float(request.get("robot_radius") or 0.0)
    clearance = float(request.get("clearance") or 0.0)
    held = {
        rid: [(str(w["robot_id"]), float(w["at"]), float(w["distance"])) for w in ws]
        for rid, ws in waits.items()
    }
    # Committed robots drive at the same time: their paths narrow the corridors too.
    profiles = _corridor_trace(
        {**ctrls, **others},
        {**spans, **{rid: _lengths(c) for rid, c in others.items()}},
        {**together, **dict.fromkeys(others, 1)},
        obstacles=floor.get("obstacles") or [],
        bounds=floor.get("bounds"),
        robot_radius=radius,
        clearance=clearance,
        parked=_parked(request, together),
        waits=held if timed else None,
        profile=True,
    )
    # Where each path is cut into nodes: its own holds, and the distances that other
    # robots wait for on it (a master control sees nodes passed, not arc lengths).
    cuts: dict[str, set[float]] = {rid: set() for rid in planned}
    for rid, ws in waits.items():
        for w in ws:
            if 0.0 < float(w["at"]) < lengths[rid]:
                cuts[rid].add(float(w["at"]))
            other = str(w["robot_id"])
            if other in cuts and 0.0 < float(w["distance"]) < lengths[other]:
                cuts[other].add(float(w["distance"]))
    # And where the room beside the path changes markedly, so that each edge gets the
    # corridor of its own stretch (one edge's least room is no longer the whole path's).
    unit = max(2.0 * radius + clearance, _extent(floor.get("obstacles") or [], floor.get(
        "bounds"), ctrls) / _CORRIDOR_SAMPLES) / 4.0  # fmt: skip
    for rid in planned:
        for a in profiles[rid].changes(unit):
            if 0.0 < a < lengths[rid] and all(abs(a - c) > 1e-9 * lengths[rid] for c in cuts[rid]):
                cuts[rid].add(a)
    nodes_at: dict[str, list[tuple[float, str]]] = {}
    for rid in planned:
        at = sorted(cuts[rid])
        nodes_at[rid] = (
            [(0.0, f"{rid}:source")]
            + [(a, f"{rid}:at-{k + 1}") for k, a in enumerate(at)]
            + [(float(lengths[rid]), f"{rid}:destination")]
        )
    orders = []
    for rid, pieces in planned.items():
        theta0, theta1 = _end_headings(pieces)
        marks = nodes_at[rid]
        # The order is released up to its first hold; the rest is its horizon.
        first_hold = min((float(w["at"]) for w in waits[rid]), default=math.inf)
        parts, begins = split_at(pieces, [a for a, _ in marks[1:-1]])
        bounds = [0, *begins, len(parts)]
        nodes = []
        edges = []
        for k, (a, node_id) in enumerate(marks):
            if k == 0:
                xy, theta = pieces[0].start, theta0
            elif k == len(marks) - 1:
                xy, theta = pieces[-1].end, theta1
            else:
                head = parts[bounds[k]].points
                xy = head[0]
                theta = _heading(head[0], head[1] if np.any(head[1] != head[0]) else head[-1])
            node = _node(node_id, 2 * k, place(xy), -theta if y_up else theta, upm, opts.map_id)
            node["released"] = a <= first_hold
            nodes.append(node)
        for k in range(len(marks) - 1):
            sub_ctrl = _controls(parts[bounds[k] : bounds[k + 1]])
            sub_len = _lengths(sub_ctrl)
            edge: dict[str, Any] = {
                "edgeId": f"{rid}:path" if len(marks) == 2 else f"{rid}:path-{k + 1}",
                "sequenceId": 2 * k + 1,
                "released": marks[k][0] < first_hold,
                "startNodeId": marks[k][1],
                "endNodeId": marks[k + 1][1],
                "length": (marks[k + 1][0] - marks[k][0]) / upm,
                "trajectory": _nurbs(place(sub_ctrl), sub_len, upm),
                "actions": [],
            }
            if motion is not None:
                edge["maxSpeed"] = motion.max_speed
            left, right = profiles[rid].within(marks[k][0], marks[k + 1][0])
            if y_up:
                left, right = right, left  # the mirror turns left into right
            # VDA 5050 6.6.5: no corridor at all, rather than one of zero width.
            if left > 0.0 or right > 0.0:
                edge["corridor"] = {
                    "leftWidth": left / upm,
                    "rightWidth": right / upm,
                    "corridorRefPoint": "KINEMATICCENTER",
                }
            edges.append(edge)
        releases = []
        for w in sorted(waits[rid], key=lambda w: (float(w["at"]), str(w["robot_id"]))):
            other = str(w["robot_id"])
            hold, d = float(w["at"]), float(w["distance"])
            seq = 2 * next(k for k, (a, _) in enumerate(marks) if a == hold) if hold > 0 else 0
            if other in offsets:
                # A committed robot: its order is not this call's, so no node id; the
                # distance is along its own order's path.
                after = {"robot_id": other, "node_id": None,
                         "distance_m": (d + offsets[other]) / upm}  # fmt: skip
            else:
                node_id = next((n for a, n in nodes_at[other] if a >= d), f"{other}:destination")
                after = {"robot_id": other, "node_id": node_id, "distance_m": d / upm}
            releases.append({"node_sequence_id": seq, "after": after})
        order = {
            "headerId": 0,
            "timestamp": stamp,
            "version": VDA5050_VERSION,
            "manufacturer": opts.manufacturer,
            "serialNumber": opts.serial_numbers.get(rid, rid),
            "orderId": f"{opts.order_id_prefix}{rid}",
            "orderUpdateId": 0,
            "nodes": nodes,
            "edges": edges,
        }
        start, duration = (None, None) if times is None else times[rid]
        orders.append(
            {
                "robot_id": rid,
                "wave": waves[rid],
                "start_s": start,
                "duration_s": duration,
                "order": order,
                "releases": releases,
            }
        )
    return {"orders": orders, "discarded": discarded}
