"""The thesis benchmark suite of SPEC section 6, generated (never hand-drawn).

``scenario(shape, k, pattern, formation)`` returns a request body for
:func:`nipath.plan_json`; ``suite()`` enumerates all 3 x 8 x 2 x 4 = 192 of them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["SHAPES", "Scenario", "scenario", "suite"]

#: Shape name -> (number of sides, angle of the first vertex in degrees).
SHAPES: dict[str, tuple[int, float]] = {
    "triangle": (3, -90.0),
    "square": (4, 45.0),
    "hexagon": (6, 0.0),
}
KS = tuple(range(2, 10))
PATTERNS = (1, 2)
FORMATIONS = (1, 2, 3, 4)


@dataclass(frozen=True, slots=True)
class Scenario:
    """One case of the suite and its request body."""

    shape: str
    k: int
    pattern: int
    formation: int
    request: dict[str, Any]


def _obstacles(shape: str, k: int) -> list[list[list[float]]]:
    sides, first = SHAPES[shape]
    c = 800.0 / k
    r = 0.35 * c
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


def _robots(n: int, pattern: int, formation: int) -> list[dict[str, Any]]:
    pos = [100.0 + 800.0 * (i + 0.5) / n for i in range(n)]
    robots = []
    for i in range(n):
        near, far = (20.0, 980.0)
        if pattern == 2 and i % 2 == 1:
            near, far = (50.0, 950.0)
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
) -> Scenario:
    """Return one case of the thesis suite as a request body.

    Parameters
    ----------
    shape : {"triangle", "square", "hexagon"}
    k : int
        Grid size: ``k x k`` obstacles filling ``[100, 900]^2``.
    pattern : {1, 2}
        1: endpoints on one line per side; 2: zigzag between two lines 30 apart.
    formation : {1, 2, 3, 4}
        1: left to right, 2: top to bottom, 3 and 4: the same with reversed order.
    robots : int, default 40
    turning_radius : float, default 10
    max_attempts : int, default 40
    smoothing : str, default "curvature"

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        For an unknown shape, pattern or formation.

    Examples
    --------
    >>> s = scenario("hexagon", 9, 1, 3)
    >>> len(s.request["map"]["obstacles"]), len(s.request["robots"])
    (81, 40)
    >>> s.request["robots"][0]["source"], s.request["robots"][0]["destination"]
    ([20.0, 110.0], [980.0, 890.0])
    """
    if shape not in SHAPES or pattern not in PATTERNS or formation not in FORMATIONS:
        raise ValueError(f"unknown case {shape!r}, pattern {pattern}, formation {formation}")
    request = {
        "map": {"obstacles": _obstacles(shape, k), "bounds": [0.0, 0.0, 1000.0, 1000.0]},
        "robots": _robots(robots, pattern, formation),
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
