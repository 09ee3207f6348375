"""The planning problem: its parts, and ``make_problem``, the one place that validates.

``make_problem`` takes the JSON body of a request (a ``dict`` as parsed from JSON) and
returns a frozen :class:`Problem`, or raises :class:`~nipath.errors.InputError` naming
the location of the first problem found.  Everything downstream trusts the result.

Decisions taken here (see README, "Maps"):

* Obstacles are simple polygons in any orientation, convex or concave; a repeated
  closing point is optional and consecutive repeated points are dropped.
* Obstacles that overlap or touch are merged into one (possibly concave, possibly
  holed) obstacle before planning.
* Sources and destinations may lie on an obstacle boundary but not inside one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, TypeVar

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from nipath._types import XY, Coords
from nipath.errors import MESSAGE_LIMIT, InputError, nearest_parts, short_name
from nipath.fleet import Committed, Parked, parse_fleet
from nipath.geometry import (
    MergedObstacle,
    Region,
    Tolerance,
    grow_obstacles,
    merge_obstacles,
    polygons,
)
from nipath.geometry.tolerance import MAX_OFFSET_RATIO
from nipath.mapcache import MapEntry, cache, map_key, raw_key

__all__ = [
    "Options",
    "Order",
    "Problem",
    "Robot",
    "Smoothing",
    "Strategy",
    "check_map",
    "make_problem",
]

DEFAULT_MAX_ATTEMPTS = 40
#: The largest attempt budget (as the service's schema allows).
MAX_ATTEMPTS = 10_000
#: Largest accepted coordinate: squares of differences must stay far from overflow.
MAX_COORDINATE = 1e100
#: Smallest accepted extent of a map: tolerances below this would be subnormal.
MIN_EXTENT = 1e-100
#: A positive turning radius, robot radius or clearance below this fraction of the
#: map's extent is refused: it would be lost in the tolerances.
MIN_RADIUS_REL = 1e-6
#: A turning radius, robot radius or clearance over this many times the extent of the
#: map's own geometry is refused: the tolerances follow the largest length in the
#: problem, and past this they would swallow the obstacles (a straight line through a
#: rack, certified).  No turn of such a radius fits on the map anyway.
MAX_RADIUS_RATIO = 1e3
_TOP_LEVEL_KEYS = {
    "map",
    "robots",
    "turning_radius",
    "max_attempts",
    "smoothing",
    "robot_radius",
    "clearance",
    "strategy",
    "order",
    "waves",
    # Read by nipath.motion / nipath.vda5050 (timing and fleet orders), not the planner.
    "motion",
    "vda5050",
    # Robots already on the floor (nipath.fleet).
    "committed",
    "parked",
}
_MAP_KEYS = {"obstacles", "bounds"}
_ROBOT_KEYS = {"id", "source", "destination"}


class Strategy(StrEnum):
    """How an accepted path constrains the robots after it."""

    #: The path's corridor becomes an obstacle; the graph grows round it.
    LANES = "lanes"
    #: The thesis's Stage I: graph edges near the path are deleted for good.
    THESIS = "thesis"
    #: Nothing: every robot drives its own shortest path, and waits order the robots
    #: in time where paths meet (``nipath.strategies.timed``).
    TIMED = "timed"


class Order(StrEnum):
    """In which order robots are planned."""

    #: The thesis's priority: shortest straight line first.
    SHORTEST_FIRST = "shortest_first"
    #: Robots whose independent shortest paths cross the fewest others' first.
    FEWEST_CROSSINGS = "fewest_crossings"


class Smoothing(StrEnum):
    """How turning points are smoothed (see docs/design.md §3)."""

    THESIS = "thesis"
    CURVATURE = "curvature"


@dataclass(frozen=True, slots=True)
class Robot:
    """One robot: a unique id, where it starts and where it must go."""

    id: str
    source: XY
    destination: XY


@dataclass(frozen=True, slots=True)
class Options:
    """Planner options (request top-level fields)."""

    turning_radius: float = 0.0
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    smoothing: Smoothing = Smoothing.CURVATURE
    #: Robots are disks of this radius: obstacles are grown by it.
    robot_radius: float = 0.0
    #: Extra gap kept between the footprints of two robots.
    clearance: float = 0.0
    strategy: Strategy = Strategy.LANES
    #: ``shortest_first`` (the thesis's order) unless the request asks otherwise.
    order: Order = Order.SHORTEST_FIRST
    #: Plan the robots left over in further waves.
    waves: bool = False

    @property
    def separation(self) -> float:
        """Smallest distance between the paths (centres) of two robots."""
        return 2.0 * self.robot_radius + self.clearance


@dataclass(frozen=True)
class Problem:
    """A validated planning problem.

    Attributes
    ----------
    obstacles : tuple of (k, 2) ndarray
        The obstacles as given (closing point and repeats removed), read-only.
    merged : tuple of MergedObstacle
        The same obstacles with overlaps merged and rings oriented; what the planner uses.
    bounds : tuple of four float or None
        ``(xmin, ymin, xmax, ymax)``.
    robots : tuple of Robot
        In request order.
    options : Options
    tolerance : Tolerance
    grown : tuple of (k, 2) ndarray
        The obstacles grown by the robot radius, before merging (the obstacles as given
        when it is 0): what ``merged`` merges, for a planner that adds obstacles of its
        own (robots standing) and merges again.
    committed : tuple of Committed
        Robots already driving (``nipath.fleet``): never planned, never waiting for
        new robots; their paths and waits are the rest of an earlier plan.
    parked : tuple of Parked
        Robots standing still for the whole plan.
    map_entry : MapEntry or None
        The map's entry in this process's cache (:mod:`nipath.mapcache`), whose parts
        (graph corners, grids) are what ``merged`` gives.  A problem whose obstacles
        are its own (a mitre rounded for an endpoint) has an entry of its own, kept by
        no cache, so that its plan still builds each part once.  None: every part is
        built where it is asked for.
    """

    obstacles: tuple[Coords, ...]
    merged: tuple[MergedObstacle, ...]
    bounds: tuple[float, float, float, float] | None
    robots: tuple[Robot, ...]
    options: Options
    tolerance: Tolerance = field(repr=False)
    grown: tuple[Coords | Polygon, ...] = field(default=(), repr=False)
    #: Robots driving an earlier plan (``strategy: "timed"``), from where they are now.
    committed: tuple[Committed, ...] = ()
    #: Robots standing still for the whole plan.
    parked: tuple[Parked, ...] = ()
    #: The parts of ``merged`` built once per process (see ``nipath.mapcache``).
    map_entry: MapEntry | None = field(default=None, repr=False, compare=False)

    @property
    def inner_bounds(self) -> tuple[float, float, float, float] | None:
        """The bounds shrunk by the robot radius: where a robot's centre may go."""
        return _shrunk(self.bounds, self.options)


def _shrunk(
    bounds: tuple[float, float, float, float] | None, options: Options
) -> tuple[float, float, float, float] | None:
    if bounds is None:
        return None
    r = options.robot_radius
    x0, y0, x1, y1 = bounds
    return (x0 + r, y0 + r, x1 - r, y1 - r)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _point(value: Any, where: str) -> XY:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise InputError(where, f"must be a point [x, y], got {_show(value)}")
    x, y = value
    if not (_is_number(x) and _is_number(y)):
        raise InputError(where, f"coordinates must be numbers, got {_show(value)}")
    try:
        fx, fy = float(x), float(y)
    except OverflowError:
        raise InputError(where, f"coordinates must be finite, got {_show(value)}") from None
    if not (math.isfinite(fx) and math.isfinite(fy)):
        raise InputError(where, f"coordinates must be finite, got {_show(value)}")
    if max(abs(fx), abs(fy)) > MAX_COORDINATE:
        raise InputError(
            where, f"coordinates above {MAX_COORDINATE:g} are too large for float geometry"
        )
    return (fx, fy)


def _finite(value: Any) -> float | None:
    """``value`` as a finite float, or None (also for ints too large for a float)."""
    if not _is_number(value):
        return None
    try:
        f = float(value)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _polygon(value: Any, where: str) -> Coords:
    """One obstacle's vertices, without the closing point or repeats (no area tests)."""
    if not isinstance(value, list | tuple):
        raise InputError(where, "must be a list of [x, y] vertices")
    pts = [_point(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    ring = [p for i, p in enumerate(pts) if i == 0 or p != pts[i - 1]]
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring = ring[:-1]
    if len(set(ring)) < 3:
        raise InputError(where, f"needs at least 3 distinct vertices, got {len(set(ring))}")
    return np.array(ring, dtype=float)


def _polygons(raw: list[Any], names: list[str]) -> tuple[Coords, ...]:
    """Every obstacle's vertices; the first invalid obstacle in order raises.

    The vertex checks run per obstacle; the area and crossing tests, which cost the
    most on a floor of racks, once for all of them (SVDs stacked per vertex count, one
    GEOS call).  An obstacle before the first one with bad vertices that has no area
    or crossing edges is still the one blamed, as when each was tested in turn.
    """
    rings: list[Coords] = []
    failure: InputError | None = None
    for i, o in enumerate(raw):
        try:
            rings.append(_polygon(o, names[i]))
        except InputError as e:
            failure = e
            break
    if rings:
        flat = np.zeros(len(rings), dtype=bool)
        size = np.array([len(r) for r in rings])
        for n in np.unique(size).tolist():
            group = np.flatnonzero(size == n)
            stack = np.stack([rings[k] for k in group.tolist()])
            spread = np.linalg.svd(stack - stack.mean(axis=1, keepdims=True), compute_uv=False)
            flat[group] = spread[:, 1] <= 1e-9 * spread[:, 0]
        owner = np.repeat(np.arange(len(rings)), size)
        crossing = ~shapely.is_simple(shapely.linearrings(np.concatenate(rings), indices=owner))
        bad = np.flatnonzero(flat | crossing)
        if len(bad):
            k = int(bad[0])
            if flat[k]:
                raise InputError(names[k], "has zero area (its vertices are collinear)")
            raise InputError(names[k], "is self-intersecting: its edges cross or touch each other")
    if failure is not None:
        raise failure
    return tuple(rings)


def _bounds(value: Any) -> tuple[float, float, float, float]:
    where = "map.bounds"
    if not isinstance(value, list | tuple) or len(value) != 4:
        raise InputError(where, "must be [xmin, ymin, xmax, ymax]")
    nums = [_finite(v) for v in value]
    if any(v is None for v in nums):
        raise InputError(where, f"must be four finite numbers, got {_show(value)}")
    if any(abs(v) > MAX_COORDINATE for v in nums if v is not None):
        raise InputError(
            where, f"coordinates above {MAX_COORDINATE:g} are too large for float geometry"
        )
    x0, y0, x1, y1 = (float(v) for v in nums)  # type: ignore[arg-type]
    if not (x0 < x1 and y0 < y1):
        raise InputError(where, "needs xmin < xmax and ymin < ymax")
    return (x0, y0, x1, y1)


def _unknown(keys: Any, allowed: set[str], where: str) -> None:
    extra = sorted(set(keys) - allowed)
    if extra:
        loc = f"{where}.{extra[0]}" if where else extra[0]
        raise InputError(loc, f"unknown field; allowed: {', '.join(sorted(allowed))}")


def make_problem(request: dict[str, Any], *, obstacle_names: list[str] | None = None) -> Problem:
    """Validate a request body and return the planning problem it describes.

    Parameters
    ----------
    request : dict
        The JSON body of docs/design.md §5: ``map`` (``obstacles``, optional ``bounds``),
        ``robots``, and the options ``turning_radius``, ``max_attempts``, ``smoothing``.
        (SVG and GeoJSON maps are read by :func:`nipath.io.load_problem`.)
    obstacle_names : list of str, optional
        How to name each obstacle in errors (default ``map.obstacles[i]``).

    Returns
    -------
    Problem

    Raises
    ------
    InputError
        For the first invalid part found, with its location in the request.

    Examples
    --------
    >>> p = make_problem({"map": {"obstacles": [[[0, 0], [2, 0], [1, 2]]]},
    ...                   "robots": [{"id": "a", "source": [-1, 0], "destination": [3, 0]}]})
    >>> p.robots[0].id, p.options.smoothing.value
    ('a', 'curvature')
    >>> make_problem({"map": {"obstacles": []}, "robots": []})
    Traceback (most recent call last):
    ...
    nipath.errors.InputError: robots: must list at least one robot
    """
    if not isinstance(request, dict):
        raise InputError("", "the request must be a JSON object")
    _unknown(request.keys(), _TOP_LEVEL_KEYS, "")
    options = _options(request)
    # A map seen before (the same JSON) was valid then: it is not parsed again.
    sent = raw_key(request.get("map"))
    raw = cache().parsed(sent)
    if raw is None:
        obstacles, bounds = check_map(request.get("map"), obstacle_names=obstacle_names)
        key = map_key(obstacles, bounds)
        for arr in obstacles:
            arr.setflags(write=False)
        cache().keep_parsed(sent, (obstacles, bounds, key))
    else:
        obstacles, bounds, key = raw
    names = obstacle_names or [f"map.obstacles[{i}]" for i in range(len(obstacles))]
    robots = _robots(request.get("robots"))

    for i, robot in enumerate(robots):
        # Before the tolerances: a lone robot going nowhere on an empty map has an
        # extent of 0, and that error would blame the map.
        if robot.source == robot.destination:
            raise InputError(f"robots[{i}].destination", "equals the robot's own source")
    committed, parked = parse_fleet(request, [r.id for r in robots])
    if (committed or parked) and options.strategy is not Strategy.TIMED:
        raise InputError(
            "committed" if committed else "parked",
            "needs strategy 'timed': robots already on the floor are passed in time",
        )
    coords = list(obstacles) + [np.array([r.source, r.destination]) for r in robots]
    coords += [np.array([c.position, c.destination]) for c in committed]
    coords += [np.array([p.position]) for p in parked]
    if bounds is not None:
        coords.append(np.array([bounds[:2], bounds[2:]]))
    tol = _tolerance(np.concatenate(coords), options)
    entry: MapEntry | None = cache().entry(_entry_key(key, options, tol))

    polys = list(_part(entry, "polygons", lambda: tuple(polygons(obstacles))))
    _check_robots(robots, polys, bounds, tol, names)
    if options.robot_radius <= 0:
        merged = _part(
            entry,
            "merged",
            lambda: _frozen(merge_obstacles(list(obstacles), tolerance=tol.linear, bounds=bounds)),
        )
        _check_merged(robots, merged, tol, names, polys, bounds)
        if options.clearance > 0:
            _check_footprints(robots, bounds, options, tol)
        _check_parked(parked, robots, merged, bounds, options, tol)
        return Problem(
            obstacles, merged, bounds, robots, options, tol, obstacles, committed, parked, entry
        )
    radius = options.robot_radius
    inner = _shrunk(bounds, options)
    # Mitred growth, merged, once per map; a request with an endpoint that a mitre
    # would cover (grow_obstacles then rounds that obstacle) grows its own.
    mitred = _part(entry, "grown", lambda: _mitred(obstacles, radius))
    if _mitre_covers(polys, mitred, _endpoints(robots), radius):
        entry = MapEntry(b"own:" + key)
        grown = grow_obstacles(list(obstacles), radius, keep_out=_endpoints(robots))
        merged = merge_obstacles(grown, tolerance=tol.linear, bounds=inner)
    else:
        grown = list(mitred[0])
        merged = _part(
            entry,
            "merged",
            lambda: _frozen(merge_obstacles(grown, tolerance=tol.linear, bounds=inner)),
        )
    try:
        _check_grown(robots, merged, tol, names, options.robot_radius, polys, bounds)
    except InputError:
        # The grown obstacles contain the bare ones, so an endpoint inside bare merged
        # obstacles fails the grown test too: only then are the bare ones merged, to
        # report what is wrong in the same order as always (bare first).
        bare = merge_obstacles(list(obstacles), tolerance=tol.linear, bounds=bounds)
        _check_merged(robots, bare, tol, names, polys, bounds)
        _check_footprints(robots, bounds, options, tol)
        raise
    _check_footprints(robots, bounds, options, tol)
    _check_parked(parked, robots, merged, bounds, options, tol)
    return Problem(
        obstacles, merged, bounds, robots, options, tol, tuple(grown), committed, parked, entry
    )


_P = TypeVar("_P")


def _part(entry: MapEntry | None, name: str, build: Callable[[], _P]) -> _P:
    return build() if entry is None else entry.part(name, build)


def _frozen(merged: tuple[MergedObstacle, ...]) -> tuple[MergedObstacle, ...]:
    """Make the rings of ``merged`` read-only (every plan on the map shares them)."""
    for ob in merged:
        for ring in ob.rings:
            ring.setflags(write=False)
    return merged


def _entry_key(key: bytes, options: Options, tol: Tolerance) -> bytes:
    """Return the key of a map with the options and tolerances that shape its geometry."""
    shape = (options.robot_radius, options.clearance, tol.scale, tol.magnitude)
    return key + np.array(shape, dtype=np.float64).tobytes()


def _mitred(obstacles: tuple[Coords, ...], radius: float) -> tuple[list[Any], Any, Any]:
    """Grow with mitres only; with the grown shapes as polygons and their tree."""
    grown = grow_obstacles(list(obstacles), radius)
    for g in grown:
        if isinstance(g, np.ndarray):
            g.setflags(write=False)
    shapes = [g if isinstance(g, Polygon) else Polygon(g) for g in grown]
    return grown, np.array(shapes, dtype=object), shapely.STRtree(shapes)


def _mitre_covers(
    polys: list[Polygon], mitred: tuple[list[Any], Any, Any], ends: Coords, radius: float
) -> bool:
    """Tell whether ``grow_obstacles(..., keep_out=ends)`` would round some obstacle.

    The same questions as it asks (an endpoint properly inside a mitred obstacle, and
    farther than the radius from the bare one), all at once.
    """
    _, shapes, tree = mitred
    if not len(ends) or not len(shapes):
        return False
    pts = shapely.points(ends)
    qi, ti = tree.query(pts)
    if not len(qi):
        return False
    inside = shapely.contains_properly(shapes[ti], pts[qi])
    qi, ti = qi[inside], ti[inside]
    if not len(qi):
        return False
    bare = np.array(polys, dtype=object)
    return bool(np.any(shapely.distance(bare[ti], pts[qi]) > radius))


def _check_parked(
    parked: tuple[Parked, ...],
    robots: tuple[Robot, ...],
    merged: tuple[MergedObstacle, ...],
    bounds: tuple[float, float, float, float] | None,
    options: Options,
    tol: Tolerance,
) -> None:
    """Reject parked robots off the floor, in an obstacle or on a new robot's endpoint."""
    if not parked:
        return
    pts = np.array([p.position for p in parked], dtype=float)
    inner = _shrunk(bounds, options)
    if inner is not None:
        x0, y0, x1, y1 = inner
        for k, (x, y) in enumerate(pts.tolist()):
            if not (
                x0 - tol.linear <= x <= x1 + tol.linear and y0 - tol.linear <= y <= y1 + tol.linear
            ):
                raise InputError(
                    f"parked[{k}].position",
                    f"{[x, y]} is outside map.bounds (less robot_radius {options.robot_radius:g})",
                )
    if merged:
        inside = Region(merged).strictly_contains(pts, tolerance=tol.linear)
        if inside.any():
            k = int(np.argmax(inside))
            raise InputError(
                f"parked[{k}].position",
                f"{pts[k].tolist()} lies in an obstacle (grown by robot_radius)",
            )
    ends = _endpoints(robots)
    sep = options.separation
    # As between two robots' endpoints: a quarter of a tolerance under the separation.
    need = max(sep - tol.separation / 4.0, tol.linear)
    for k, xy in enumerate(pts):
        d = np.hypot(*(ends - xy).T)
        c = int(np.argmin(d))
        if d[c] < need:
            which = f"robots[{c // 2}].{'source' if c % 2 == 0 else 'destination'}"
            raise InputError(
                f"parked[{k}].position",
                f"{xy.tolist()} is {d[c]:.6g} from {which}; robots need "
                f"2 * robot_radius + clearance = {sep:g} between them",
            )
        if k:
            dp = np.hypot(*(pts[:k] - xy).T)
            c = int(np.argmin(dp))
            if dp[c] < need:
                raise InputError(
                    f"parked[{k}].position", f"{xy.tolist()} is {dp[c]:.6g} from parked[{c}]"
                )


def check_map(
    map_: Any, *, obstacle_names: list[str] | None = None
) -> tuple[tuple[Coords, ...], tuple[float, float, float, float] | None]:
    """Validate an obstacle map as :func:`make_problem` does, without robots.

    Parameters
    ----------
    map_ : dict
        ``{"obstacles": [...], "bounds": [...]}`` (SVG and GeoJSON maps are read into
        this form by :func:`nipath.io.resolve_map`).
    obstacle_names : list of str, optional
        How to name each obstacle in errors (default ``map.obstacles[i]``).

    Returns
    -------
    obstacles : tuple of (k, 2) ndarray
        Each polygon without its closing point or repeated vertices.
    bounds : tuple of four float or None

    Raises
    ------
    InputError
        For the first invalid part: a polygon with fewer than 3 distinct vertices, no
        area or crossing edges, a coordinate that is not a finite number within
        ``MAX_COORDINATE``, bad bounds, an unknown field.

    Examples
    --------
    >>> obstacles, bounds = check_map({"obstacles": [[[0, 0], [2, 0], [1, 2], [0, 0]]]})
    >>> obstacles[0].tolist(), bounds
    ([[0.0, 0.0], [2.0, 0.0], [1.0, 2.0]], None)
    >>> check_map({"obstacles": [[[0, 0], [2, 0], [1, 0]]]})
    Traceback (most recent call last):
    ...
    nipath.errors.InputError: map.obstacles[0]: has zero area (its vertices are collinear)
    """
    if not isinstance(map_, dict):
        raise InputError("map", "is required: an object with 'obstacles' (and optional 'bounds')")
    _unknown(map_.keys(), _MAP_KEYS, "map")
    raw_obstacles = map_.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise InputError("map.obstacles", "must be a list of polygons")
    names = obstacle_names or [f"map.obstacles[{i}]" for i in range(len(raw_obstacles))]
    obstacles = _polygons(raw_obstacles, names)
    bounds = _bounds(map_["bounds"]) if map_.get("bounds") is not None else None
    return obstacles, bounds


def _tolerance(coords: Coords, options: Options) -> Tolerance:
    """Tolerances from the extent of everything the problem mentions (not its magnitude)."""
    drawn = float(np.max(np.ptp(coords, axis=0)))
    if drawn >= MIN_EXTENT:
        for key in ("turning_radius", "robot_radius", "clearance"):
            value = getattr(options, key)
            if value > MAX_RADIUS_RATIO * drawn:
                raise InputError(
                    key,
                    f"{value:g} is over {MAX_RADIUS_RATIO:g} times the extent of the map "
                    f"and robots ({drawn:.6g}): nothing of that size fits on this map",
                )
    extent = max(drawn, options.robot_radius, options.clearance, options.turning_radius)
    magnitude = float(np.max(np.abs(coords)))
    if extent < MIN_EXTENT:
        raise InputError("map", f"the map's extent {extent:g} is too small for float geometry")
    if magnitude > MAX_OFFSET_RATIO * extent:
        raise InputError(
            "map",
            f"coordinates reach {magnitude:.3g}, over {MAX_OFFSET_RATIO:g} times the map's "
            f"extent {extent:.3g}: too far from the origin for float geometry; move the "
            "origin nearer the map",
        )
    tol = Tolerance(extent, magnitude)
    for key in ("turning_radius", "robot_radius", "clearance"):
        value = getattr(options, key)
        if 0 < value < MIN_RADIUS_REL * extent:
            raise InputError(
                key,
                f"{value:g} is below {MIN_RADIUS_REL:g} of the map's extent ({extent:.6g}), "
                "too small to matter at the planner's tolerances: use 0",
            )
    return tol


def _options(request: dict[str, Any]) -> Options:
    raw = request.get("turning_radius", 0.0)
    radius = _finite(raw)
    if radius is None:
        raise InputError("turning_radius", f"must be a finite number, got {_show(raw)}")
    if radius < 0:
        raise InputError("turning_radius", f"must be >= 0, got {radius}")
    attempts = request.get("max_attempts", DEFAULT_MAX_ATTEMPTS)
    if not isinstance(attempts, int) or isinstance(attempts, bool):
        raise InputError("max_attempts", f"must be an integer, got {_show(attempts)}")
    if not 1 <= attempts <= MAX_ATTEMPTS:
        raise InputError("max_attempts", f"must be from 1 to {MAX_ATTEMPTS}, got {_show(attempts)}")
    smoothing = request.get("smoothing", Smoothing.CURVATURE.value)
    try:
        mode = Smoothing(smoothing)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in Smoothing)
        raise InputError("smoothing", f"must be one of {allowed}, got {_show(smoothing)}") from None
    strategy = _choice(request, "strategy", Strategy, Strategy.LANES)
    # Under lanes too the thesis's order plans the most robots, on average, on every suite
    # measured (README, "Capacity"): short paths first leave the most room round them.
    order = _choice(request, "order", Order, Order.SHORTEST_FIRST)
    waves = request.get("waves", False)
    if not isinstance(waves, bool):
        raise InputError("waves", f"must be true or false, got {_show(waves)}")
    return Options(
        float(radius),
        attempts,
        mode,
        _non_negative(request, "robot_radius"),
        _non_negative(request, "clearance"),
        strategy,
        order,
        waves,
    )


_E = TypeVar("_E", bound=StrEnum)


def _choice(request: dict[str, Any], key: str, kind: type[_E], default: _E) -> _E:
    value = request.get(key)
    if value is None:
        return default
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in kind)
        raise InputError(key, f"must be one of {allowed}, got {_show(value)}") from None


def _non_negative(request: dict[str, Any], key: str) -> float:
    raw = request.get(key, 0.0)
    value = _finite(raw)
    if value is None:
        raise InputError(key, f"must be a finite number, got {_show(raw)}")
    if value < 0:
        raise InputError(key, f"must be >= 0, got {value}")
    return float(value)


def _check_footprints(
    robots: tuple[Robot, ...],
    bounds: tuple[float, float, float, float] | None,
    options: Options,
    tol: Tolerance,
) -> None:
    """Reject robots that stick out of the bounds or start or end too close together."""
    r = options.robot_radius
    sep = options.separation
    ends = [
        (xy, f"robots[{i}].{key}", i)
        for i, rb in enumerate(robots)
        for key, xy in (("source", rb.source), ("destination", rb.destination))
    ]
    if bounds is not None and r > 0:
        x0, y0, x1, y1 = bounds
        for xy, where, _ in ends:
            if not (x0 + r <= xy[0] <= x1 - r and y0 + r <= xy[1] <= y1 - r):
                raise InputError(
                    where,
                    f"{list(xy)} is closer than robot_radius {r:g} to "
                    "map.bounds: the robot would stick out",
                )
    pts = np.array([xy for xy, _, _ in ends])
    for k, (xy, where, owner) in enumerate(ends):
        if k == 0:
            continue
        d = np.hypot(*(pts[:k] - np.array(xy)).T)
        # A quarter of a tolerance under the separation at most: the planner passes a
        # robot standing still at the separation less half a tolerance.
        for c in np.flatnonzero(d < sep - tol.separation / 4.0):
            if ends[c][2] != owner:
                raise InputError(
                    where,
                    f"{list(xy)} is {d[c]:.6g} from {ends[c][1]}; robots "
                    f"need 2 * robot_radius + clearance = {sep:g} between them",
                )


def _endpoints(robots: tuple[Robot, ...]) -> Coords:
    """Every robot's source and destination, as an (n, 2) array."""
    return np.array([xy for r in robots for xy in (r.source, r.destination)], dtype=float)


def _check_grown(
    robots: tuple[Robot, ...],
    merged: tuple[MergedObstacle, ...],
    tol: Tolerance,
    names: list[str],
    radius: float,
    bare: list[Polygon],
    bounds: tuple[float, float, float, float] | None,
) -> None:
    """Reject endpoints whose robot disk would overlap an obstacle, or has no room."""
    hit = _endpoint_inside(robots, merged, tol)
    if hit is None:
        return
    where, xy, ob = hit
    parts = _parts_near(xy, ob, names, bare, bounds)
    gaps = [d for _, d in parts]
    if len(gaps) > 1 and min(gaps) >= radius - tol.linear:
        # Its disk touches the material but overlaps none: it is wedged between pieces
        # whose grown shapes meet there (a corridor exactly 2 r wide, say).
        raise _short_error(
            where,
            lambda n: (
                f"{list(xy)} has no room between {nearest_parts(parts, n)}: they are "
                f"robot_radius {radius:g} or more from it, but less than a robot's width "
                f"({2 * radius:g}) apart there"
            ),
            parts,
        )
    raise _short_error(
        where,
        lambda n: (
            f"{list(xy)} is closer than robot_radius {radius:g} to " + nearest_parts(parts, n)
        ),
        parts,
    )


def _parts_near(
    xy: XY,
    ob: MergedObstacle,
    names: list[str],
    polys: Sequence[Polygon],
    bounds: tuple[float, float, float, float] | None,
) -> list[tuple[str, float]]:
    """Each part of a merged obstacle, with its distance from ``xy`` (map units)."""
    point = shapely.Point(xy)
    parts = [(names[k], float(shapely.distance(polys[k], point))) for k in ob.sources]
    if ob.walls and bounds is not None:
        x0, y0, x1, y1 = bounds
        parts.append(("map.bounds", min(xy[0] - x0, x1 - xy[0], xy[1] - y0, y1 - xy[1])))
    return parts


def _short_error(
    where: str, say: Callable[[int], str], parts: list[tuple[str, float]]
) -> InputError:
    """Make the error naming the two nearest parts (the nearest, when two are too long).

    Every part goes to ``merged`` when the message names fewer than there are.
    """
    message = say(2)
    if len(message) > MESSAGE_LIMIT:
        message = say(1)
    return InputError(where, message, merged=[n for n, _ in parts] if len(parts) > 2 else ())


def _robots(value: Any) -> tuple[Robot, ...]:
    if not isinstance(value, list):
        raise InputError("robots", "must be a list of {id, source, destination} objects")
    if not value:
        raise InputError("robots", "must list at least one robot")
    robots = []
    seen: dict[str, int] = {}
    for i, r in enumerate(value):
        where = f"robots[{i}]"
        if not isinstance(r, dict):
            raise InputError(where, "must be an object with id, source and destination")
        _unknown(r.keys(), _ROBOT_KEYS, where)
        for key in ("id", "source", "destination"):
            if key not in r:
                raise InputError(f"{where}.{key}", "is required")
        rid = r["id"]
        if not isinstance(rid, str) or not rid:
            raise InputError(f"{where}.id", f"must be a non-empty string, got {_show(rid)}")
        if rid in seen:
            raise InputError(f"{where}.id", f"duplicates the id of robots[{seen[rid]}]: {rid!r}")
        seen[rid] = i
        robots.append(
            Robot(
                rid,
                _point(r["source"], f"{where}.source"),
                _point(r["destination"], f"{where}.destination"),
            )
        )
    return tuple(robots)


def _endpoint_inside(
    robots: tuple[Robot, ...], obstacles: Iterable[MergedObstacle], tol: Tolerance
) -> tuple[str, XY, MergedObstacle] | None:
    """Return the first robot endpoint strictly inside one of ``obstacles``, if any."""
    ends: list[tuple[str, XY]] = [
        (f"robots[{i}].{key}", getattr(robot, key))
        for i, robot in enumerate(robots)
        for key in ("source", "destination")
    ]
    pts = np.array([xy for _, xy in ends], dtype=float).reshape(-1, 2)
    obs = list(obstacles)
    if not obs:
        return None
    # Only endpoints inside the outer ring's box can be inside: on a floor of a
    # thousand racks this skips nearly every (obstacle, endpoint) pair.  The boxes of
    # all outer rings at once, and the pairs in one comparison.
    outer = [ob.rings[0] for ob in obs]
    first = np.cumsum([0] + [len(r) for r in outer[:-1]])
    flat = np.concatenate(outer)
    lo, hi = np.minimum.reduceat(flat, first), np.maximum.reduceat(flat, first)
    in_box = np.all(
        (pts[None, :, :] >= lo[:, None, :]) & (pts[None, :, :] <= hi[:, None, :]), axis=2
    )
    for k in np.flatnonzero(in_box.any(axis=1)).tolist():
        ob = obs[k]
        near = np.flatnonzero(in_box[k])
        inside = Region((ob,)).strictly_contains(pts[near], tolerance=tol.linear)
        if inside.any():
            where, xy = ends[int(near[int(np.argmax(inside))])]
            return where, xy, ob
    return None


def _check_merged(
    robots: tuple[Robot, ...],
    merged: tuple[MergedObstacle, ...],
    tol: Tolerance,
    names: list[str],
    polys: Sequence[Polygon],
    bounds: tuple[float, float, float, float] | None,
) -> None:
    """Reject endpoints that only merged obstacles enclose (e.g. on a shared edge)."""
    hit = _endpoint_inside(robots, (ob for ob in merged if len(ob.sources) + ob.walls > 1), tol)
    if hit is not None:
        where, xy, ob = hit
        parts = sorted(_parts_near(xy, ob, names, polys, bounds), key=lambda p: p[1])

        def say(n: int) -> str:
            named = " and ".join(short_name(name) for name, _ in parts[:n])
            more = f" (of {len(parts)} merged parts)" if len(parts) > n else ""
            return (
                f"{list(xy)} lies inside the obstacle formed by {named}{more}, which "
                "overlap or touch and are merged"
            )

        raise _short_error(where, say, parts)


def _check_robots(
    robots: tuple[Robot, ...],
    polys: list[Polygon],
    bounds: tuple[float, float, float, float] | None,
    tol: Tolerance,
    names: list[str],
) -> None:
    # Which polygons every endpoint meets, asked of the tree in one call (the same
    # pairs as one query per endpoint); the endpoints are then judged in order.
    meets: list[list[int]] = [[] for _ in range(2 * len(robots))]
    if polys:
        ends = np.array([xy for r in robots for xy in (r.source, r.destination)], dtype=float)
        qi, ti = shapely.STRtree(polys).query(shapely.points(ends), predicate="intersects")
        for q, t in zip(qi.tolist(), ti.tolist(), strict=True):
            meets[q].append(t)
    owners: list[tuple[XY, str]] = []
    for i, robot in enumerate(robots):
        for key in ("source", "destination"):
            where = f"robots[{i}].{key}"
            xy: XY = getattr(robot, key)
            if bounds is not None:
                x0, y0, x1, y1 = bounds
                if not (x0 <= xy[0] <= x1 and y0 <= xy[1] <= y1):
                    raise InputError(where, f"{list(xy)} lies outside map.bounds {list(bounds)}")
            hits = meets[len(owners)]
            if hits:
                pt = Point(xy)
                for j in sorted(hits):
                    poly = polys[j]
                    if poly.contains(pt) and poly.exterior.distance(pt) > tol.linear:
                        raise InputError(where, f"{list(xy)} lies inside {names[j]}")
            owners.append((xy, where))
        gone = math.dist(robot.source, robot.destination)
        if gone <= tol.linear:
            # (Exactly equal endpoints were refused before the tolerances.)  The map
            # dwarfs the robots: an SVG's transforms or units made it huge, say.
            raise InputError(
                f"robots[{i}].destination",
                f"is {gone:.3g} from the robot's own source, within the planner's tolerance "
                f"{tol.linear:.3g} on a map and robots {tol.scale:.3g} across: the map is far "
                "too large for these robots (check its units and transforms)",
            )
    pts = np.array([xy for xy, _ in owners])
    for k, (xy, where) in enumerate(owners):
        d = np.hypot(*(pts[:k] - np.array(xy)).T) if k else np.zeros(0)
        close = np.flatnonzero(d <= tol.linear)
        for c in close:
            if owners[c][1].split(".")[0] != where.split(".")[0]:
                raise InputError(
                    where, f"{list(xy)} is also {owners[c][1]}: robots may not share an endpoint"
                )
