"""Priority order, hull hits, success classes and attempt budgets (docs/design.md §2.3-2.5)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import StrEnum

import numpy as np
import shapely

from nipath._types import Coords
from nipath.geometry import convex_hull, hull_hits, segment_distance
from nipath.problem import Robot

__all__ = [
    "SuccessClass",
    "attempt_budget",
    "fewest_crossings_order",
    "hull_hit_counts",
    "priority_order",
    "success_classes",
]


class SuccessClass(StrEnum):
    """How likely a robot is to be planned, judged from earlier robots' straight lines."""

    HIGH = "HIGH"
    MEDIUM = "MEDIUM"
    LOW = "LOW"


def priority_order(robots: tuple[Robot, ...]) -> list[int]:
    """Return robot indices sorted by straight-line distance, ties by input order.

    Parameters
    ----------
    robots : tuple of Robot

    Returns
    -------
    list of int

    Examples
    --------
    >>> rs = (Robot("a", (0, 0), (5, 0)), Robot("b", (0, 1), (2, 1)), Robot("c", (0, 2), (2, 2)))
    >>> priority_order(rs)
    [1, 2, 0]
    """
    return sorted(
        range(len(robots)), key=lambda i: (math.dist(robots[i].source, robots[i].destination), i)
    )


def fewest_crossings_order(
    robots: tuple[Robot, ...], paths: Sequence[Coords | None], spacing: float
) -> list[int]:
    """Order robots so that those whose shortest paths cross the fewest others go first.

    Parameters
    ----------
    robots : tuple of Robot
    paths : sequence of (k, 2) ndarray or None
        Each robot's independent shortest path (None if it has none).
    spacing : float
        Paths closer than this conflict as if they crossed.

    Returns
    -------
    list of int

    Notes
    -----
    A greedy independent set of the conflict graph comes first: repeatedly the robot
    with the fewest conflicts among those left is taken and its neighbours are set
    aside.  Robots that do not conflict with each other can all be planned in one go.
    The robots set aside follow; robots without a path come last.  Ties go to the path
    that bends further from its straight line (then the shorter, then input order):
    of two paths round the same corner the one that bends further must lie inside,
    nearer the corner, and under lanes the first path planned hugs the corner.  On
    the thesis suite this one rule lifts formations 1-2 from 35 to 40 of 40 robots.
    Deterministic.

    Examples
    --------
    >>> rs = tuple(Robot(str(k), (0.0, float(k)), (9.0, float(k))) for k in range(3))
    >>> lines = [np.array([[0., 0.], [9., 0.]]), np.array([[0., 1.], [9., 3.]]),
    ...          np.array([[0., 2.], [9., 1.]])]
    >>> fewest_crossings_order(rs, lines, 0.1)   # 1 and 2 cross; 1 bends further
    [0, 1, 2]
    """
    n = len(robots)
    have = [k for k in range(n) if paths[k] is not None]
    length = {
        k: float(np.sum(np.hypot(*np.diff(paths[k], axis=0).T)))  # type: ignore[arg-type]
        for k in have
    }
    neighbours: dict[int, set[int]] = {k: set() for k in have}
    if len(have) > 1:
        lines = [shapely.linestrings(paths[k]) for k in have]
        tree = shapely.STRtree(lines)
        qi, ti = tree.query(lines, predicate="dwithin", distance=spacing)
        for a, b in zip(qi.tolist(), ti.tolist(), strict=True):
            if a != b:
                neighbours[have[a]].add(have[b])
    # How far each path bends away from its straight line.  Of two paths that wrap
    # the same corner the one that bends further must lie inside (nearer the corner),
    # or the other would have to cross it: so it goes first.
    detour = {k: length[k] - math.dist(robots[k].source, robots[k].destination) for k in have}
    left = set(have)
    chosen: list[int] = []
    aside: list[int] = []
    while left:
        k = min(left, key=lambda q: (len(neighbours[q] & left), -detour[q], length[q], q))
        chosen.append(k)
        out = neighbours[k] & left
        aside += sorted(out)
        left -= out | {k}
    aside.sort(key=lambda q: (-detour[q], len(neighbours[q]), length[q], q))
    return chosen + aside + [k for k in range(n) if paths[k] is None]


def hull_hit_counts(robots: tuple[Robot, ...], obstacles: Sequence[Coords]) -> list[int]:
    """Return, per robot, how often its straight segment meets the obstacles' hull boundary.

    Parameters
    ----------
    robots : tuple of Robot
    obstacles : sequence of (k, 2) ndarray
        The obstacles as given (docs/design.md §2.4: the hull of all obstacle vertices), not the
        ones grown by a robot radius.

    Returns
    -------
    list of int
        0, 1 or 2 per robot, in robot order.
    """
    hull = convex_hull(obstacles)
    return [hull_hits(hull, np.array(r.source), np.array(r.destination)) for r in robots]


def success_classes(
    robots: tuple[Robot, ...], order: list[int], hits: list[int]
) -> list[SuccessClass]:
    """Classify every robot as in docs/design.md §2.5, looking only at robots earlier in ``order``.

    Parameters
    ----------
    robots : tuple of Robot
    order : list of int
        The priority order.
    hits : list of int
        Hull hit counts, in robot order.

    Returns
    -------
    list of SuccessClass
        In robot order.

    Examples
    --------
    >>> rs = (Robot("a", (0, 0), (10, 10)), Robot("b", (0, 10), (10, 0)))
    >>> [c.value for c in success_classes(rs, [0, 1], [2, 2])]
    ['HIGH', 'LOW']
    >>> [c.value for c in success_classes(rs, [0, 1], [1, 1])]
    ['HIGH', 'MEDIUM']
    """
    n = len(robots)
    s = np.array([r.source for r in robots], dtype=float)
    d = np.array([r.destination for r in robots], dtype=float)
    # meets[i, j]: the closed straight segments of robots i and j share a point.
    meets = segment_distance(s[:, None], d[:, None], s[None, :], d[None, :]) == 0.0
    out = [SuccessClass.HIGH] * n
    for rank, i in enumerate(order):
        earlier = order[:rank]
        if any(hits[j] >= 2 and meets[i, j] for j in earlier):
            out[i] = SuccessClass.LOW
        elif any(hits[j] == 1 and meets[i, j] for j in earlier):
            out[i] = SuccessClass.MEDIUM
    return out


def attempt_budget(success_class: SuccessClass, max_attempts: int) -> int:
    """Return the number of attempts a robot of ``success_class`` gets.

    Parameters
    ----------
    success_class : SuccessClass
    max_attempts : int

    Returns
    -------
    int
        ``max_attempts``, ``max_attempts // 2`` or ``max_attempts // 4``; at least 1.

    Examples
    --------
    >>> [attempt_budget(c, 40) for c in SuccessClass]
    [40, 20, 10]
    >>> attempt_budget(SuccessClass.LOW, 3)
    1
    """
    divisor = {SuccessClass.HIGH: 1, SuccessClass.MEDIUM: 2, SuccessClass.LOW: 4}[success_class]
    return max(1, max_attempts // divisor)
