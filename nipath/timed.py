"""The ``timed`` strategy: every robot drives its own shortest path, ordered in time.

Paths may cross and share aisles.  For two robots whose paths come near each other,
"A before B" means that B drives up to just before the first point where its path
comes near A's, and holds there until A is past the last point where A's path comes
near B's (a wait on B).  That order is possible unless B's source is near A's path
(B would stand in A's way while it waits) or A's destination is near B's path (A,
parked, would close B's way for good).  So every pair is one of:

* free (either order works): the order of a global priority decides;
* forced (only one works): for example a robot whose destination lies deep in an
  aisle goes before the robots that must pass it;
* stuck (neither works: each one's destination on the other's route, or two robots
  swapping ends of a single-lane aisle): one of the two is planned again, alone,
  keeping clear of the other's source or destination, whichever makes an order
  possible; a robot that finds no such path is discarded, ``blocked_by`` the other.

The global order is a topological order of the forced pairs, longest trip first
among the robots free to go; a robot left in a cycle of forced pairs is discarded,
``blocked_by`` the robots of the cycle.  A discarded robot stands at its source for
good: every path near it is planned again round it.  The verifier checks the result
without trusting any of this (:mod:`nipath.coordination`).
"""

from __future__ import annotations

import heapq
from functools import partial
from typing import Any

import numpy as np
import shapely

from nipath.collision import CollisionChecker
from nipath.pieces import sample_path
from nipath.planner import (
    Blocker,
    Reason,
    RobotPlan,
    TimedWait,
    _plan_one,
    _Timer,
    _Wave,
    map_checker,
    map_obstacles,
    robots_graph,
)
from nipath.priority import SuccessClass, hull_hit_counts, priority_order, success_classes
from nipath.problem import Problem, Robot
from nipath.visibility import ObstacleSet, VisibilityGraph

__all__ = ["plan_alone", "plan_timed"]

#: Rounds of detours and discards before what is left is ordered as it is.
_ROUNDS = 12
#: Chord of the drawn paths the pairs are judged on, relative to the map's scale.
_CHORD_REL = 1e-4


def plan_alone(problem: Problem) -> tuple[RobotPlan, ...]:
    """Plan every robot alone on the map, as ``timed`` does before ordering them.

    Each robot's path avoids the obstacles only: no other robot, path or endpoint.

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    tuple of RobotPlan
        In request order.

    Examples
    --------
    >>> from nipath.problem import make_problem
    >>> p = make_problem({"map": {"obstacles": []}, "robots": [
    ...     {"id": "a", "source": [0, 0], "destination": [10, 0]},
    ...     {"id": "b", "source": [5, -5], "destination": [5, 5]}]})
    >>> [r.length for r in plan_alone(p)]
    [10.0, 10.0]
    """
    robots = problem.robots
    # The map's parts (graph corners, grids) from the problem's cache entry.
    graph = robots_graph(problem, through_nodes=False)
    static = map_obstacles(problem)
    checker = map_checker(problem)
    order = priority_order(robots)
    rank = {i: k for k, i in enumerate(order)}
    classes = success_classes(robots, order, hull_hit_counts(robots, problem.obstacles))
    state = _Wave(problem, graph, static, checker, set(), avoid=np.zeros((0, 2)))
    timer = _Timer(lambda: 0.0)
    stats = {"searches": 0, "checks": 0}
    return tuple(
        _plan_one(problem, state, i, rank[i], classes[i], 1, timer, stats)
        for i in range(len(robots))
    )


def plan_timed(
    problem: Problem,
    graph: VisibilityGraph,
    static: ObstacleSet,
    checker: CollisionChecker,
    timer: _Timer,
    stats: dict[str, int],
    *,
    alone: list[RobotPlan] | None = None,
) -> tuple[RobotPlan, ...]:
    """Plan every robot alone, order them in time, and give each its waits.

    Parameters
    ----------
    problem : Problem
    graph : VisibilityGraph
        The map's graph (as for ``lanes``).
    static : ObstacleSet
    checker : CollisionChecker
    timer : _Timer
    stats : dict
        Counters, updated.
    alone : list, optional
        Filled with the first pass: every robot planned alone on the map, in request
        order (the same plans as :func:`plan_alone`).

    Returns
    -------
    tuple of RobotPlan
        In request order; planned robots carry ``waits``, discarded ones ``blocked_by``.

    Notes
    -----
    Committed robots (``problem.committed``) are robots ``n`` to ``n + m - 1`` here,
    parked ones follow them (as :class:`Blocker` and wait targets count them): a
    committed robot drives first wherever it meets a new one, since it waits for no
    new robot, and committed destinations and parked robots stand for good.
    """
    robots = problem.robots
    n = len(robots)
    fleet = problem.committed
    fixed = set(range(n, n + len(fleet)))
    everyone = n + len(fleet)
    order = priority_order(robots)
    rank = {i: k for k, i in enumerate(order)}
    classes = success_classes(robots, order, hull_hit_counts(robots, problem.obstacles))
    avoid: dict[int, list[tuple[float, float]]] = {i: [] for i in range(n)}
    results: dict[int, RobotPlan] = {}
    blocked: dict[int, list[Blocker]] = {}
    shared = _Wave(problem, graph, static, checker, set(), avoid=np.zeros((0, 2)))

    def plan(i: int) -> RobotPlan:
        state = shared
        if avoid[i]:
            state = _Wave(problem, graph, static, checker, set(), avoid=np.array(avoid[i]))
        return _plan_one(problem, state, i, rank[i], classes[i], 1, timer, stats)

    for i in range(n):
        results[i] = plan(i)
    if alone is not None:
        alone.extend(results[i] for i in range(n))
    tol = problem.tolerance
    chord = _CHORD_REL * tol.scale
    reach = problem.options.separation + 4.0 * chord + tol.margin
    src = [np.asarray(r.source, dtype=float) for r in robots]
    dst = [np.asarray(r.destination, dtype=float) for r in robots]
    src += [np.asarray(c.position, dtype=float) for c in fleet]
    dst += [np.asarray(c.destination, dtype=float) for c in fleet]
    for k, c in enumerate(fleet):
        results[n + k] = RobotPlan(
            Robot(c.id, c.position, c.destination), -1, SuccessClass.HIGH,
            0, 0, c.pieces, None, None, None,
        )  # fmt: skip
    # What stands for good: committed robots' destinations and parked robots (they
    # wait for no one, so a new path near them could never pass).
    spots = [(c.destination, n + k) for k, c in enumerate(fleet)]
    spots += [(p.position, everyone + k) for k, p in enumerate(problem.parked)]
    fixed_lines = {i: _line(results[i], chord) for i in sorted(fixed)}
    pairs: dict[tuple[int, int], tuple[bool, bool]] = {}
    lines: dict[int, Any] = {}
    sequence: list[int] = []
    for _round in range(_ROUNDS + 1):
        timer.start("lanes")
        movers = [i for i in range(n) if results[i].planned and i not in blocked]
        live = movers + sorted(fixed)
        lines = {i: _line(results[i], chord) for i in movers} | fixed_lines
        again: set[int] = set()
        # Robots that will not drive stand at their sources, parked ones and committed
        # ones at their destinations: paths near them go round.
        standing = [(src[j], j) for j in range(n) if j not in live]
        standing += [(np.asarray(xy, dtype=float), j) for xy, j in spots]
        if standing and movers:
            where = shapely.points(np.array([xy for xy, _ in standing]))
            tree = shapely.STRtree(where)
            for i in movers:
                for k in tree.query(lines[i], predicate="dwithin", distance=reach).tolist():
                    xy = standing[k][0]
                    home = (float(xy[0]), float(xy[1]))
                    if home not in avoid[i]:
                        avoid[i].append(home)
                        again.add(i)
        pairs = _pairs(live, lines, src, dst, reach, movers=movers, fixed=fixed)
        for (i, j), (i_first, j_first) in pairs.items():
            if i_first or j_first or i in again or j in again:
                continue
            # Stuck: one of the two (the later in priority first) tries the ways round
            # the other's source or destination that free an order, shortest first.
            # A committed robot is never planned again.
            tried: list[tuple[int, float, int, list[tuple[float, float]], RobotPlan]] = []
            ways = [(x, y) for x, y in ((i, j), (j, i)) if x not in fixed]
            for x, y in sorted(ways, key=lambda p: -rank[p[0]]):
                for fix in _detours_for(x, y, lines, src, dst, reach, y_first_only=y in fixed):
                    if fix in avoid[x]:
                        continue
                    keep = avoid[x]
                    avoid[x] = [*keep, fix]
                    r = plan(x)
                    avoid[x] = keep
                    if r.planned:
                        # The way that leaves it stuck with the fewest robots, then the
                        # shortest: a detour that only moves the problem helps nobody.
                        mine = {**lines, x: _line(r, chord)}
                        left = _pairs(live, mine, src, dst, reach)
                        stuck_with = sum(1 for p, (a, b) in left.items() if x in p and not (a or b))
                        tried.append((stuck_with, float(r.length or 0.0), x, [*keep, fix], r))
                if tried:
                    break
            if tried:
                _, _, x, way, r = min(tried, key=lambda t: (t[0], t[1], t[2]))
                avoid[x] = way
                results[x] = r
                again.add(x)
        if _round == _ROUNDS:
            again.clear()  # no more detours: what is still stuck stays home
        stuck = [p for p, (a, b) in pairs.items() if not (a or b)]
        if again:
            for i in sorted(again):
                if results[i].planned and _avoids(results[i], avoid[i], chord, reach):
                    continue  # planned round them already (a detour above)
                results[i] = plan(i)
                if not results[i].planned:
                    blocked[i] = _blame(i, avoid[i], src, dst, spots)
            continue
        for i, j in stuck:
            if i not in blocked and j not in blocked:
                if j in fixed:
                    later = i
                else:
                    later = max(i, j, key=lambda k: rank[k])
                other = j if later == i else i
                blocked[later] = [_blocker(other, later, lines, src, dst, reach)]
        ordered = [i for i in movers if i not in blocked]
        sequence, cycles = _order(ordered, pairs, lines, rank)
        sequence = _committed_order(fleet, n) + sequence
        for i, members in cycles.items():
            blocked[i] = [_blocker(j, i, lines, src, dst, reach) for j in members]
        if (not stuck and not cycles) or _round == _ROUNDS:
            break
        # Those left home stand at their sources: the next round plans round them.
        sequence = []
    lengths = {i: float(results[i].length or 0.0) for i in sequence}
    index = {c.id: n + k for k, c in enumerate(fleet)}
    given = {
        n + k: [TimedWait(a, index[rid], d) for a, rid, d in c.waits] for k, c in enumerate(fleet)
    }
    waits, dropped = _waits(sequence, pairs, lines, lengths, reach, given)
    for i, members in dropped.items():
        blocked[i] = [_blocker(j, i, lines, src, dst, reach) for j in members]
    place = {i: k for k, i in enumerate(sequence) if i not in dropped and i not in fixed}
    out = []
    for i in range(n):
        r = results[i]
        if i in place:
            out.append(_with(r, waits=tuple(sorted(waits[i], key=lambda w: w.robot))))
        elif r.planned or i in blocked:
            out.append(
                RobotPlan(
                    r.robot, r.priority, r.success_class, r.budget, r.attempts, None,
                    r.reference, None, r.reason or Reason.NO_PATH, None, None,
                    tuple(blocked.get(i, ())),
                )
            )  # fmt: skip
        else:
            out.append(r)
    return tuple(out)


def _with(r: RobotPlan, *, waits: tuple[TimedWait, ...]) -> RobotPlan:
    return RobotPlan(
        r.robot, r.priority, r.success_class, r.budget, r.attempts, r.pieces,
        r.reference, r.min_turn_radius, r.reason, None, waits, (),
    )  # fmt: skip


def _line(r: RobotPlan, chord: float) -> Any:
    return shapely.linestrings(sample_path(r.pieces or (), chord))


def _pairs(
    live: list[int],
    lines: dict[int, Any],
    src: list[Any],
    dst: list[Any],
    reach: float,
    *,
    movers: list[int] | None = None,
    fixed: set[int] | frozenset[int] = frozenset(),
) -> dict[tuple[int, int], tuple[bool, bool]]:
    """Each pair of paths that come near: whether ``i`` may go first, whether ``j`` may.

    With ``movers``, only pairs with one of them (the others' pairs are settled); a
    robot in ``fixed`` (committed: it waits for no one) never lets the other go first,
    and two fixed robots make no pair.  Fixed robots come after the movers in ``live``.
    """
    if len(live) < 2:
        return {}
    geoms = np.array([lines[i] for i in live])
    tree = shapely.STRtree(geoms)
    ask = np.arange(len(live)) if movers is None else np.arange(len(movers))
    qi, ti = tree.query(geoms[ask], predicate="dwithin", distance=reach)
    qi = ask[qi]
    # Each pair once (fixed robots come after every mover).
    keep = qi < ti
    ia = np.array(live)[qi[keep]]
    ja = np.array(live)[ti[keep]]
    if not len(ia):
        return {}
    s = shapely.points(np.array(src))
    d = shapely.points(np.array(dst))
    li, lj = geoms[qi[keep]], geoms[ti[keep]]

    def near(points: Any, paths: Any) -> Any:
        return shapely.dwithin(points, paths, reach)

    # i first: j waits short of i's path (its source must not be on it) and i gets past
    # j's path for good (its destination must not be on it); j first the other way.
    i_first = ~near(s[ja], li) & ~near(d[ia], lj)
    j_first = ~near(s[ia], lj) & ~near(d[ja], li)
    if fixed:
        i_first &= ~np.isin(ja, list(fixed))
    return {
        (int(i), int(j)): (bool(a), bool(b))
        for i, j, a, b in zip(ia, ja, i_first, j_first, strict=True)
    }


def _detours_for(
    x: int,
    y: int,
    lines: dict[int, Any],
    src: list[Any],
    dst: list[Any],
    reach: float,
    *,
    y_first_only: bool = False,
) -> list[tuple[float, float]]:
    """Return the points of ``y`` that ``x``'s path may avoid to make an order possible.

    ``x`` first needs ``y``'s source off ``x``'s path and ``x``'s destination off
    ``y``'s (which ``x`` cannot change); ``y`` first needs ``x``'s source off ``y``'s
    path (fixed) and ``y``'s destination off ``x``'s.  ``y_first_only``: ``y`` waits
    for no one (committed), so only the second can help.
    """

    def near(p: Any, line: Any) -> bool:
        return bool(shapely.dwithin(shapely.points(p), line, reach))

    out = []
    if not y_first_only and not near(dst[x], lines[y]) and near(src[y], lines[x]):
        out.append((float(src[y][0]), float(src[y][1])))
    if not near(src[x], lines[y]) and near(dst[y], lines[x]):
        out.append((float(dst[y][0]), float(dst[y][1])))
    return out


def _avoids(r: RobotPlan, points: list[tuple[float, float]], chord: float, reach: float) -> bool:
    """Whether a planned path already keeps ``reach`` from every one of ``points``."""
    if not points:
        return True
    line = _line(r, chord)
    return not bool(shapely.dwithin(line, shapely.multipoints(points), reach).any())


def _blocker(
    other: int, me: int, lines: dict[int, Any], src: list[Any], dst: list[Any], reach: float
) -> Blocker:
    """Return how ``other`` closes the way of ``me``: parked, at its source, or its path."""
    line = lines.get(me)
    if line is not None:
        if shapely.dwithin(shapely.points(dst[other]), line, reach):
            return Blocker(other, "parked", (float(dst[other][0]), float(dst[other][1])))
        if shapely.dwithin(shapely.points(src[other]), line, reach):
            return Blocker(other, "source", (float(src[other][0]), float(src[other][1])))
        theirs = lines.get(other)
        if theirs is not None:
            x, y = shapely.get_coordinates(shapely.shortest_line(line, theirs))[0]
            return Blocker(other, "path", (float(x), float(y)))
    return Blocker(other, "path", (float(src[other][0]), float(src[other][1])))


def _blame(
    i: int,
    avoided: list[tuple[float, float]],
    src: list[Any],
    dst: list[Any],
    spots: list[tuple[tuple[float, float], int]] = (),  # type: ignore[assignment]
) -> list[Blocker]:
    """Return the robots whose sources or destinations robot ``i`` could not get round.

    ``spots`` are where robots stand for good (committed destinations, parked robots),
    with their indices.
    """
    out = []
    stand = {(float(xy[0]), float(xy[1])): j for xy, j in spots}
    for p in avoided:
        where = (float(p[0]), float(p[1]))
        if where in stand:
            out.append(Blocker(stand[where], "parked", where))
            continue
        for j in range(len(src)):
            if j == i:
                continue
            if tuple(src[j]) == p:
                out.append(Blocker(j, "source", where))
            elif tuple(dst[j]) == p:
                out.append(Blocker(j, "parked", where))
    return out


def _committed_order(fleet: Any, n: int) -> list[int]:
    """Return the committed robots (``n`` on), each after the robots it waits for.

    Their waits were certified free of cycles; should they not be, the rest follow in
    request order (the certifier then reports the deadlock).
    """
    index = {c.id: n + k for k, c in enumerate(fleet)}
    need = {n + k: {index[rid] for _, rid, _ in c.waits} for k, c in enumerate(fleet)}
    out: list[int] = []
    done: set[int] = set()
    left = list(need)
    while left:
        free = [i for i in left if need[i] <= done]
        take = free or left[:1]
        out += take
        done.update(take)
        left = [i for i in left if i not in done]
    return out


def _meetings(
    line: Any, other: Any, reach: float, length: float, other_length: float
) -> list[tuple[float, float, float, float]]:
    """Return where two paths meet: ``(x0, x1, y0, y1)`` for each stretch.

    ``[x0, x1]`` is a stretch of ``line`` within ``reach`` of ``other`` (arc lengths,
    the drawn line scaled to the exact ``length``), ``[y0, y1]`` the stretch of
    ``other`` within ``reach`` of it; stretches whose partners overlap are one meeting.
    A point at a path's very start or end is exactly 0 or its length.
    """
    near = shapely.intersection(line, shapely.buffer(other, reach))
    parts = [p for p in shapely.get_parts(shapely.line_merge(near)) if not p.is_empty]
    if near.geom_type == "Point":
        parts = [near]
    fx = length / line.length if line.length > 0 else 1.0
    fy = other_length / other.length if other.length > 0 else 1.0
    found = []
    for part in parts:
        pts = shapely.points(shapely.get_coordinates(part))
        xs = shapely.line_locate_point(line, pts)
        mate = shapely.intersection(other, shapely.buffer(part, reach))
        if mate.is_empty:
            continue
        ys = shapely.line_locate_point(other, shapely.points(shapely.get_coordinates(mate)))
        x0, x1 = float(xs.min()) * fx, float(xs.max()) * fx
        y0, y1 = float(ys.min()) * fy, float(ys.max()) * fy
        # The ends exactly: a stretch from a path's start or to its end.
        x0 = 0.0 if x0 <= 1e-12 * length else x0
        y0 = 0.0 if y0 <= 1e-12 * other_length else y0
        x1 = length if x1 >= length * (1 - 1e-12) else x1
        y1 = other_length if y1 >= other_length * (1 - 1e-12) else y1
        found.append([x0, x1, y0, y1])
    found.sort(key=lambda m: m[2])
    merged: list[list[float]] = []
    for m in found:
        if merged and m[2] <= merged[-1][3]:
            last = merged[-1]
            last[:] = [min(last[0], m[0]), max(last[1], m[1]), last[2], max(last[3], m[3])]
        else:
            merged.append(m)
    return [(a, b, c, d) for a, b, c, d in merged]


def _follow(
    line: Any,
    leader: Any,
    hold_at: float,
    stretch: tuple[float, float],
    leader_stretch: tuple[float, float],
    leader_past: float,
    reach: float,
    length: float,
    leader_length: float,
    leader_id: int,
) -> list[TimedWait]:
    """Return the waits that keep a robot behind ``leader`` along one meeting.

    The robot holds at ``hold_at`` (short of its ``stretch``), then at points a step
    apart along the stretch; past each it needs the leader clear of everything it may
    reach before the next one: the leader's last point within ``reach`` of the robot's
    path up to there, plus ``reach``.  The last step needs the leader past the whole
    meeting (``leader_past``).  Head-on, every step needs the same and only the first
    is kept; following, the robot keeps a few steps behind.  Both paths are sampled a
    quarter of ``reach`` apart, and a sample counts as near within ``reach`` plus that.
    """
    start, end = stretch
    step = max(2.0 * reach, (end - start) / 32.0)
    points = [hold_at, *np.arange(start + step, end, step).tolist()]
    out: list[TimedWait] = []
    if len(points) > 1:
        # A quarter of the reach apart, but no more than about 256 samples a stretch
        # (point robots have a reach of a few tolerances: near counts within reach
        # plus the spacing, so a coarser spacing only asks for a little more room).
        longest = max(end - start, leader_stretch[1] - leader_stretch[0]) + 4.0 * reach
        gap = max(reach / 4.0, longest / 256.0)
        fw = line.length / length if length > 0 else 1.0
        fl = leader.length / leader_length if leader_length > 0 else 1.0
        # Only the robot's own stretch can come near the leader's (the meeting holds
        # every part of it near that stretch).
        ws = np.arange(max(0.0, start - reach), min(end + 2.0 * reach, length) + gap, gap)
        lo, hi = max(0.0, leader_stretch[0] - reach), min(leader_length, leader_stretch[1] + reach)
        ys = np.arange(lo, hi + gap, gap)
        pw = shapely.get_coordinates(shapely.line_interpolate_point(line, ws * fw))
        pl = shapely.get_coordinates(shapely.line_interpolate_point(leader, ys * fl))
        d = np.hypot(pl[:, None, 0] - pw[None, :, 0], pl[:, None, 1] - pw[None, :, 1])
        near = d <= reach + gap
        # Where the robot first comes near each leader sample, and the furthest leader
        # sample it has come near by each point of its own way.
        first = np.where(near.any(axis=1), ws[np.argmax(near, axis=1)], np.inf)
        order = np.argsort(first, kind="stable")
        reached = np.maximum.accumulate(ys[order])
        firsts = first[order]
    last = 0.0
    for k, p in enumerate(points):
        if k + 1 < len(points):
            n = int(np.searchsorted(firsts, points[k + 1] + reach, side="right"))
            if n == 0:
                continue  # nothing of the leader near the robot's way up to there
            need = float(reached[n - 1]) + gap + reach
            need = leader_length if need >= leader_length - reach else need
        else:
            need = leader_past
        if need > last:
            out.append(TimedWait(p, leader_id, need))
            last = need
    return out


def _completes(
    waits: dict[int, list[TimedWait]],
    lengths: dict[int, float],
    who: int,
    extra: list[TimedWait],
) -> bool:
    """Whether every robot still gets home with ``extra`` added to ``who``'s waits.

    The waits so far let every robot home (they are only added here when they do), so
    a deadlock needs one of the new waits: ``who`` holding at ``a`` until a robot is at
    ``d``, while getting that robot to ``d`` needs (through the waits it meets on the
    way, and theirs, and so on) ``who`` past ``a``.  Only the waits on that way are
    followed.
    """
    # (Every robot's waits are kept sorted by ``at``.)
    mine = sorted([*waits.get(who, []), *extra], key=lambda w: w.at)

    def of(r: int) -> list[TimedWait]:
        return mine if r == who else waits.get(r, [])

    for e in extra:
        need: dict[int, float] = {e.robot: e.distance}
        done: dict[int, int] = {}
        todo = [e.robot]
        while todo:
            r = todo.pop()
            ws = of(r)
            k = done.get(r, 0)
            while k < len(ws) and ws[k].at < need[r]:
                w = ws[k]
                k += 1
                if w.distance > need.get(w.robot, 0.0):
                    need[w.robot] = w.distance
                    if w.robot == who and w.distance > e.at:
                        return False  # who must pass where it holds: a cycle
                    todo.append(w.robot)
            done[r] = k
    return True


class _Clock:
    """A robot's nominal progress at unit speed, with its holds (arc length, release)."""

    def __init__(self) -> None:
        self.holds: list[tuple[float, float]] = []

    def at(self, s: float) -> float:
        """Return when the robot is at arc length ``s`` (having left every hold before)."""
        t, pos = 0.0, 0.0
        for a, release in self.holds:
            if a >= s and not (a == 0.0 and s == 0.0):
                break
            t += a - pos
            t = max(t, release)
            pos = a
        return t + (s - pos)

    def hold(self, a: float, release: float) -> None:
        self.holds.append((a, release))
        self.holds.sort()


def _waits(
    sequence: list[int],
    pairs: dict[tuple[int, int], tuple[bool, bool]],
    lines: dict[int, Any],
    lengths: dict[int, float],
    reach: float,
    given: dict[int, list[TimedWait]] | None = None,
) -> tuple[dict[int, list[TimedWait]], dict[int, list[int]]]:
    """Choose who goes first at each meeting, from a nominal timing, and the waits.

    Robots are timed one by one in ``sequence`` (a topological order of the forced
    pairs), driving at unit speed.  At each meeting with a robot timed before it, in the
    order of its own path, a robot goes first when it may (no forced order against
    it), when it is nominally past the meeting before the other reaches its hold
    point (so the other's timing stands), and when that makes no cycle of waits;
    otherwise it holds short of the meeting until the other is past.  Every wait
    points along the nominal timeline, so the waits never form a cycle.  A robot
    that could do neither (each way a cycle) is returned in ``dropped``, with the
    robots concerned.

    ``given`` holds the waits of committed robots (first in ``sequence``): they keep
    them, get no more, and go first at every meeting with a robot after them.
    """
    given = given or {}
    place = {i: k for k, i in enumerate(sequence)}
    clock = {i: _Clock() for i in sequence}
    waits: dict[int, list[TimedWait]] = {
        i: sorted(given.get(i, []), key=lambda w: w.at) for i in sequence
    }
    needs: dict[int, set[int]] = {i: {w.robot for w in waits[i]} for i in sequence}
    for i in sequence:
        for w in waits[i]:
            if w.robot in clock:
                clock[i].hold(w.at, clock[w.robot].at(w.distance))
    dropped: dict[int, list[int]] = {}
    # Per robot, its meetings with the robots timed before it: (other, x0, x1, y0, y1),
    # its own stretch near the other's path and the other's stretch near that.
    meets: dict[int, list[tuple[int, float, float, float, float]]] = {i: [] for i in sequence}
    for i, j in sorted(pairs):
        if i in place and j in place:
            x, b = (i, j) if place[i] > place[j] else (j, i)
            for m in _meetings(lines[x], lines[b], reach, lengths[x], lengths[b]):
                meets[x].append((b, *m))

    def depends(a: int, b: int) -> bool:
        """Whether ``a`` waits, directly or through others, for ``b``."""
        seen, todo = {a}, [a]
        while todo:
            for nxt in needs[todo.pop()]:
                if nxt == b:
                    return True
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return False

    def hold(start: float) -> float:
        # Short of the stretch by the reach, or at the start if that is nearer.
        return start - reach if start - reach >= reach else 0.0

    def past(end: float, length: float) -> float:
        return length if end + reach >= length - reach else end + reach

    for x in sequence:
        for b, x0, x1, y0, y1 in sorted(meets[x], key=lambda m: (hold(m[1]), m[0])):
            # x first: b must hold short of it (its source not in the stretch), and x
            # must leave it (its destination not in it); b first the other way round.
            x_may = y0 > 0.0 and x1 < lengths[x] and b not in given
            b_may = x0 > 0.0 and y1 < lengths[b]
            hold_x, exit_x = hold(x0), past(x1, lengths[x])
            hold_b, exit_b = hold(y0), past(y1, lengths[b])
            # b waits: x goes first; x waits: b goes first.  Each as a staircase, so
            # that a robot driving the same way follows the other along the stretch.
            # Made only when needed: most meetings need one of the two.
            # Each staircase is made at most once, and only when needed.
            make_go = partial(_follow, lines[b], lines[x], hold_b, (y0, y1), (x0, x1),
                              exit_x, reach, lengths[b], lengths[x], x)  # fmt: skip
            make_stay = partial(_follow, lines[x], lines[b], hold_x, (x0, x1), (y0, y1),
                                exit_b, reach, lengths[x], lengths[b], b)  # fmt: skip
            go_waits = stay_waits = None
            can_go = x_may
            if x_may and depends(x, b):
                go_waits = make_go()
                can_go = _completes(waits, lengths, b, go_waits)
            ahead = can_go and clock[x].at(exit_x) <= clock[b].at(hold_b)
            can_stay = not ahead and b_may
            if can_stay and depends(b, x):
                stay_waits = make_stay()
                can_stay = _completes(waits, lengths, x, stay_waits)
            if ahead or (can_go and not can_stay):
                go_waits = make_go() if go_waits is None else go_waits
                waits[b] = sorted([*waits[b], *go_waits], key=lambda w: w.at)
                needs[b].add(x)
            elif can_stay:
                stay_waits = make_stay() if stay_waits is None else stay_waits
                waits[x] = sorted([*waits[x], *stay_waits], key=lambda w: w.at)
                needs[x].add(b)
                for w in stay_waits:
                    clock[x].hold(w.at, clock[b].at(w.distance))
            else:
                dropped.setdefault(x, []).append(b)
    if dropped:
        # Their waits go, and waits on them: they stay home (the certifier checks it).
        for i in dropped:
            waits.pop(i, None)
        for i in waits:
            waits[i] = [w for w in waits[i] if w.robot not in dropped]
    return waits, dropped


def _order(
    live: list[int],
    pairs: dict[tuple[int, int], tuple[bool, bool]],
    lines: dict[int, Any],
    rank: dict[int, int],
) -> tuple[list[int], dict[int, list[int]]]:
    """Return a topological order of the forced pairs, and the robots left in cycles.

    Among the robots free to go, the longest path first (its trip sets the makespan);
    a robot that no order can place (a cycle of forced pairs) is taken out, with the
    robots that must go before it.
    """
    alive = set(live)
    after: dict[int, set[int]] = {i: set() for i in live}
    before: dict[int, set[int]] = {i: set() for i in live}
    for (i, j), (i_first, j_first) in pairs.items():
        if i not in alive or j not in alive:
            continue
        if i_first and not j_first:
            after[i].add(j)
            before[j].add(i)
        elif j_first and not i_first:
            after[j].add(i)
            before[i].add(j)
    length = {i: float(lines[i].length) for i in live}

    def key(i: int) -> tuple[float, int]:
        return (-length[i], rank[i])

    sequence: list[int] = []
    cycles: dict[int, list[int]] = {}
    waiting = {i: len(before[i]) for i in live}
    ready = [(key(i), i) for i in live if waiting[i] == 0]
    heapq.heapify(ready)
    left = set(live)

    def settle(i: int) -> None:
        """Take ``i`` out; the robots that went after it may now be ready."""
        left.discard(i)
        for j in after[i]:
            if j in left:
                waiting[j] -= 1
                if waiting[j] == 0:
                    heapq.heappush(ready, (key(j), j))

    while left:
        if not ready:
            # A cycle: the lowest in priority of those left stays home.
            drop = max(left, key=lambda k: rank[k])
            cycles[drop] = sorted(before[drop] & left)
            settle(drop)
            continue
        _, i = heapq.heappop(ready)
        if i in left:
            sequence.append(i)
            settle(i)
    return sequence, cycles
