"""Benchmark floors, generated (never hand-drawn) and deterministic by seed.

* The thesis suite (docs/design.md section 6): ``scenario(shape, k, pattern,
  formation)`` returns a request body for :func:`nipath.plan_json`; ``suite()``
  enumerates all 3 x 8 x 2 x 4 = 192 of them.
* Warehouse aisles: :func:`aisles` lays rack rows with aisles, docks along one wall and
  destinations at shelf faces; :func:`aisles_suite` spans 20-80 racks, 24-100 robots.
* Random pairs: :func:`random_pairs` scatters convex obstacles and endpoints;
  :func:`random_suite` spans a few sizes.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

__all__ = [
    "READINGS",
    "SHAPES",
    "Floor",
    "Reading",
    "Scenario",
    "aisles",
    "aisles_suite",
    "random_pairs",
    "random_suite",
    "scenario",
    "suite",
]

#: Shape name -> (number of sides, angle of the first vertex in degrees).
SHAPES: dict[str, tuple[int, float]] = {
    "triangle": (3, -90.0),
    "square": (4, 45.0),
    "hexagon": (6, 0.0),
}
KS = tuple(range(2, 10))
PATTERNS = (1, 2)
FORMATIONS = (1, 2, 3, 4)
PHASES = ("in", "counter")


@dataclass(frozen=True, slots=True)
class Reading:
    """One reading of the thesis's experiment (Figs. 3.1-3.2): what its text leaves open.

    ``obstacle_radius`` ``None`` means ``0.35`` of the grid cell; the other fields are
    :func:`scenario`'s parameters of the same names.
    """

    robots: int
    obstacle_radius: float | None
    zigzag: float
    phase: str

    def kwargs(self) -> dict[str, Any]:
        """Return the reading as keyword arguments of :func:`scenario` and :func:`suite`.

        Returns
        -------
        dict

        Examples
        --------
        >>> READINGS["original"].kwargs()
        {'robots': 40, 'obstacle_radius': None, 'zigzag': 30.0, 'phase': 'in'}
        """
        return {
            "robots": self.robots,
            "obstacle_radius": self.obstacle_radius,
            "zigzag": self.zigzag,
            "phase": self.phase,
        }


#: The readings ``nipath bench thesis --reading`` knows.  ``calibrated`` (its default) is
#: the one that reproduces the thesis's 24 published fits best (docs/design.md §6);
#: ``original`` is the suite's first guess, which :func:`scenario`'s defaults keep and the
#: capacity and makespan benches still plan.
READINGS: dict[str, Reading] = {
    "calibrated": Reading(robots=110, obstacle_radius=17.5, zigzag=70.0, phase="counter"),
    "original": Reading(robots=40, obstacle_radius=None, zigzag=30.0, phase="in"),
}


@dataclass(frozen=True, slots=True)
class Scenario:
    """One case of the suite and its request body."""

    shape: str
    k: int
    pattern: int
    formation: int
    request: dict[str, Any]


def _obstacles(shape: str, k: int, radius: float | None) -> list[list[list[float]]]:
    sides, first = SHAPES[shape]
    c = 800.0 / k
    r = 0.35 * c if radius is None else radius
    out = []
    for row in range(k):
        for col in range(k):
            cx, cy = 100.0 + c * (col + 0.5), 100.0 + c * (row + 0.5)
            poly = []
            for s in range(sides):
                a = math.radians(first + 360.0 * s / sides)
                poly.append([cx + r * math.cos(a), cy + r * math.sin(a)])
            out.append(poly)
    return out


def _robots(
    n: int, pattern: int, formation: int, zigzag: float, phase: str
) -> list[dict[str, Any]]:
    pos = [100.0 + 800.0 * (i + 0.5) / n for i in range(n)]
    robots = []
    for i in range(n):
        near, far = (20.0, 980.0)
        if pattern == 2:
            # Odd robots start on the inner line; in phase they also end on the inner
            # line, in counter-phase on the outer one (and even robots on the inner).
            odd = i % 2 == 1
            if odd:
                near = 20.0 + zigzag
            if odd == (phase == "in"):
                far = 980.0 - zigzag
        j = i if formation in (1, 2) else n - 1 - i
        if formation in (1, 3):
            src, dst = [near, pos[i]], [far, pos[j]]
        else:
            src, dst = [pos[i], near], [pos[j], far]
        robots.append({"id": f"r{i}", "source": src, "destination": dst})
    return robots


def scenario(
    shape: str,
    k: int,
    pattern: int,
    formation: int,
    *,
    robots: int = 40,
    turning_radius: float = 10.0,
    max_attempts: int = 40,
    smoothing: str = "curvature",
    obstacle_radius: float | None = None,
    zigzag: float = 30.0,
    phase: str = "in",
) -> Scenario:
    """Return one case of the thesis suite as a request body.

    Parameters
    ----------
    shape : {"triangle", "square", "hexagon"}
    k : int
        Grid size: ``k x k`` obstacles filling ``[100, 900]^2``.
    pattern : {1, 2}
        1: endpoints on one line per side; 2: zigzag between two lines ``zigzag`` apart.
    formation : {1, 2, 3, 4}
        1: left to right, 2: top to bottom, 3 and 4: the same with reversed order.
    robots : int, default 40
    turning_radius : float, default 10
    max_attempts : int, default 40
    smoothing : str, default "curvature"
    obstacle_radius : float, optional
        Every obstacle's circumradius; by default ``0.35`` of the grid cell
        (``800 / k``), so obstacles grow as the grid thins.  Below half a cell.
    zigzag : float, default 30
        Pattern 2: how far the inner lines (odd robots' sources) lie inside the outer
        ones (x or y = 20 and 980), between 0 and 80 exclusive.
    phase : {"in", "counter"}, default "in"
        Pattern 2: ``"in"``, a robot starting on the inner line ends on the inner line;
        ``"counter"``, it ends on the outer line (and even robots end on the inner).

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        For an unknown shape, pattern, formation or phase, an obstacle radius that is
        not positive or not below half a cell, or a zigzag outside ``(0, 80)``.

    Examples
    --------
    >>> s = scenario("hexagon", 9, 1, 3)
    >>> len(s.request["map"]["obstacles"]), len(s.request["robots"])
    (81, 40)
    >>> s.request["robots"][0]["source"], s.request["robots"][0]["destination"]
    ([20.0, 110.0], [980.0, 890.0])
    >>> z = scenario("square", 2, 2, 1, robots=2, zigzag=60, phase="counter").request
    >>> [(r["source"][0], r["destination"][0]) for r in z["robots"]]
    [(20.0, 920.0), (80.0, 980.0)]
    """
    if shape not in SHAPES or pattern not in PATTERNS or formation not in FORMATIONS:
        raise ValueError(f"unknown case {shape!r}, pattern {pattern}, formation {formation}")
    if phase not in PHASES:
        raise ValueError(f"unknown zigzag phase {phase!r}; choose from {', '.join(PHASES)}")
    if not 0.0 < zigzag < 80.0:
        # Past 80 the inner lines would reach the obstacles' square [100, 900].
        raise ValueError(f"zigzag must lie in (0, 80), got {zigzag}")
    if obstacle_radius is not None and not 0.0 < obstacle_radius < 400.0 / k:
        raise ValueError(
            f"obstacle_radius must lie in (0, {400.0 / k:g}) on a {k} x {k} grid "
            f"(half a cell), got {obstacle_radius}"
        )
    request = {
        "map": {
            "obstacles": _obstacles(shape, k, obstacle_radius),
            "bounds": [0.0, 0.0, 1000.0, 1000.0],
        },
        "robots": _robots(robots, pattern, formation, zigzag, phase),
        "turning_radius": turning_radius,
        "max_attempts": max_attempts,
        "smoothing": smoothing,
    }
    return Scenario(shape, k, pattern, formation, request)


def suite(**kwargs: Any) -> Iterator[Scenario]:
    """Yield every case of the suite (shape, k, pattern, formation), in that order.

    Parameters
    ----------
    **kwargs
        Passed on to :func:`scenario` (``robots``, ``turning_radius``, ...).

    Yields
    ------
    Scenario

    Examples
    --------
    >>> sum(1 for _ in suite())
    192
    """
    for shape in SHAPES:
        for k in KS:
            for pattern in PATTERNS:
                for formation in FORMATIONS:
                    yield scenario(shape, k, pattern, formation, **kwargs)


@dataclass(frozen=True, slots=True)
class Floor:
    """One generated floor (aisles or random pairs) and its request body."""

    kind: str
    obstacles: int
    robots: int
    seed: int
    request: dict[str, Any]


#: Rack footprint, aisle widths and the wall margin of the aisles floors.
_RACK = (10.0, 2.0)
_AISLE = 5.0
_CROSS = 6.0
_MARGIN = 12.0


def aisles(
    racks: int,
    robots: int,
    *,
    seed: int = 0,
    turning_radius: float = 1.0,
    robot_radius: float = 0.3,
    per_row: int = 8,
) -> Floor:
    """Return a warehouse floor: rack rows with aisles, docks on the left wall.

    Parameters
    ----------
    racks : int
        Racks (10 x 2 rectangles) in rows of up to 8, separated by aisles 5 wide and
        a cross-aisle 6 wide between every rack of a row.
    robots : int
        Each starts at a dock on the left wall and ends in front of a random shelf
        face (a rack's long side), in an aisle, at one of four spots per face that are
        at least a robot apart: about 4.5 per rack at most.
    seed : int, default 0
    turning_radius : float, default 1
    robot_radius : float, default 0.3
    per_row : int, default 8
        Racks per row (the suites' floors have 8; ``bench/scale.py`` also grows floors
        about as wide as they are deep).

    Returns
    -------
    Floor

    Raises
    ------
    ValueError
        If fewer than ``robots`` destinations fit, or ``per_row`` < 1.

    Examples
    --------
    >>> f = aisles(20, 24, seed=1)
    >>> len(f.request["map"]["obstacles"]), len(f.request["robots"])
    (20, 24)
    >>> aisles(20, 24, seed=1).request == f.request
    True
    """
    if per_row < 1:
        raise ValueError(f"aisles: per_row must be at least 1, got {per_row}")
    rng = np.random.default_rng(seed)
    per_row = min(per_row, racks)
    rows = -(-racks // per_row)
    w, d = _RACK
    width = 2 * _MARGIN + per_row * w + (per_row - 1) * _CROSS
    # Room for every dock on the left wall, robot_radius apart and more.
    pitch = max(4.0 * robot_radius + 0.5, 1.5)
    height = max(2 * _MARGIN + rows * d + (rows - 1) * _AISLE, (robots + 1) * pitch)
    top = (height - (rows * d + (rows - 1) * _AISLE)) / 2.0
    obstacles = []
    faces = []
    for k in range(racks):
        row, col = divmod(k, per_row)
        x0 = _MARGIN + col * (w + _CROSS)
        y0 = top + row * (d + _AISLE)
        obstacles.append([[x0, y0], [x0 + w, y0], [x0 + w, y0 + d], [x0, y0 + d]])
        faces.append((x0, y0 - _AISLE / 2.0))
        faces.append((x0, y0 + d + _AISLE / 2.0))
    docks = [[2.0, (i + 1) * height / (robots + 1)] for i in range(robots)]
    picks = rng.permutation(len(faces) * 4)
    out: list[dict[str, Any]] = []
    used: list[tuple[float, float]] = []
    for i, pick in enumerate(picks):
        if len(out) == robots:
            break
        fx, fy = faces[int(pick) // 4]
        x = fx + w * (int(pick) % 4 + 0.5) / 4.0
        if any(abs(x - u) < 1.0 and abs(fy - v) < 1.0 for u, v in used):
            continue
        used.append((x, fy))
        out.append({"id": f"r{len(out)}", "source": docks[len(out)], "destination": [x, fy]})
        del i
    if len(out) < robots:
        # Four spots per shelf face, a robot apart: never hand back fewer than asked.
        raise ValueError(
            f"aisles({racks}, {robots}): only {len(out)} destinations fit at the shelf faces "
            f"of {racks} racks; ask for at most {len(out)} robots or more racks"
        )
    request = {
        "map": {"obstacles": obstacles, "bounds": [0.0, 0.0, width, height]},
        "robots": out,
        "turning_radius": turning_radius,
        "robot_radius": robot_radius,
    }
    return Floor("aisles", racks, len(out), seed, request)


def aisles_suite(seeds: int = 2) -> Iterator[Floor]:
    """Yield the aisles floors: 20, 40, 60 and 80 racks with 24, 50, 75 and 100 robots.

    Parameters
    ----------
    seeds : int, default 2

    Yields
    ------
    Floor
    """
    for racks, robots in ((20, 24), (40, 50), (60, 75), (80, 100)):
        for seed in range(seeds):
            yield aisles(racks, robots, seed=seed)


def random_pairs(
    obstacles: int,
    robots: int,
    *,
    seed: int = 0,
    turning_radius: float = 2.0,
    robot_radius: float = 0.5,
) -> Floor:
    """Return random convex obstacles (one per cell of a jittered grid) and random pairs.

    Parameters
    ----------
    obstacles : int
    robots : int
    seed : int, default 0
    turning_radius : float, default 2
    robot_radius : float, default 0.5

    Returns
    -------
    Floor

    Examples
    --------
    >>> f = random_pairs(20, 10, seed=3)
    >>> len(f.request["map"]["obstacles"]), len(f.request["robots"])
    (20, 10)
    """
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(obstacles))
    cell = 40.0
    size = side * cell
    cells = rng.permutation(side * side)[:obstacles]
    polys = []
    discs = []
    for c in sorted(int(v) for v in cells):
        row, col = divmod(c, side)
        cx = (col + 0.5 + rng.uniform(-0.1, 0.1)) * cell
        cy = (row + 0.5 + rng.uniform(-0.1, 0.1)) * cell
        r = rng.uniform(0.2, 0.38) * cell
        n = int(rng.integers(3, 9))
        angles = np.sort(rng.uniform(0.0, 2 * math.pi, n))
        pts = np.stack([cx + r * np.cos(angles), cy + r * np.sin(angles)], axis=1)
        hull = _convex_hull(pts)
        if len(hull) < 3:
            continue
        polys.append(hull.tolist())
        discs.append((cx, cy, r))
    out: list[dict[str, Any]] = []
    used: list[tuple[float, float]] = []
    apart = 4.0 * robot_radius + 2.0
    while len(out) < robots:
        pts = []
        for _ in range(2):
            for _ in range(1000):
                x, y = rng.uniform(2 * robot_radius + 1, size - 2 * robot_radius - 1, 2)
                clear = all(math.hypot(x - a, y - b) > r + robot_radius + 1 for a, b, r in discs)
                if clear and all(math.hypot(x - u, y - v) > apart for u, v in used):
                    used.append((x, y))
                    pts.append([float(x), float(y)])
                    break
        if len(pts) < 2:
            break
        out.append({"id": f"r{len(out)}", "source": pts[0], "destination": pts[1]})
    request = {
        "map": {"obstacles": polys, "bounds": [0.0, 0.0, size, size]},
        "robots": out,
        "turning_radius": turning_radius,
        "robot_radius": robot_radius,
    }
    return Floor("random", len(polys), len(out), seed, request)


def random_suite(seeds: int = 2) -> Iterator[Floor]:
    """Yield the random-pairs floors: 20, 50 and 100 obstacles, half as many robots.

    Parameters
    ----------
    seeds : int, default 2

    Yields
    ------
    Floor
    """
    for n in (20, 50, 100):
        for seed in range(seeds):
            yield random_pairs(n, n // 2, seed=seed)


def _convex_hull(pts: Any) -> Any:
    """Return the convex hull's vertices, counter-clockwise, without the closing point."""
    hull = shapely.MultiPoint(np.asarray(pts, dtype=float)).convex_hull
    if hull.geom_type != "Polygon":
        return np.zeros((0, 2))
    return np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]
