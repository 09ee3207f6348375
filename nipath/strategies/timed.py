"""The ``timed`` strategy: every robot drives its own shortest path, ordered in time.

Paths may cross and share aisles.  Where two paths come near each other (a meeting),
"A before B" means that B drives up to just before the first point where its path comes
near A's, and holds there until A is past the last point where A's path comes near B's
(a wait on B).  Each meeting is judged on its own: A cannot go first there when B's
source lies in it (B stands in A's way while it waits) or when A's destination does (A,
parked, would close B's way for good).  So each meeting is

* free (either order works): a simulated timeline decides it (:func:`schedule_meetings`);
* forced (only one works): for example a robot whose destination lies deep in an aisle
  goes before the robots that must pass it;
* stuck (neither works: two robots swapping ends of a single-lane aisle): one of the two
  is planned again, alone, keeping clear of the other's source or destination,
  whichever adds least to its path.

The timeline drives every robot (at unit speed, or with ``motion`` on its time-optimal
profile) and decides each free meeting when the first of its two robots gets there, so
those decisions form no cycle of waits.  Forced
meetings can (a cycle through several robots): a robot on one plans again round the
source or destination that forces it, and a robot with no way round is discarded,
``blocked_by`` the robot concerned.  A discarded robot stands at its source for good:
every path near it is planned again round it.  The verifier checks the result without
trusting any of this (:mod:`nipath.coordination`).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
import shapely

from nipath.collision import CollisionChecker
from nipath.motion import Motion, profile_stations
from nipath.pieces import sample_path
from nipath.planner import Blocker, Plan, Reason, RobotPlan, Timer, plan_robot
from nipath.priority import SuccessClass, hull_hit_counts, priority_order, success_classes
from nipath.problem import Problem, Robot
from nipath.schedule import Meetings, TimedWait, schedule_meetings
from nipath.strategies.base import map_checker, map_obstacles, robots_graph
from nipath.strategies.lanes import Corridors
from nipath.visibility import ObstacleSet, VisibilityGraph

__all__ = ["Timed", "plan_alone", "plan_timed"]

#: Rounds of detours and discards before what is left is ordered as it is.
_ROUNDS = 12
#: Chord of the drawn paths the pairs are judged on, relative to the map's scale.
_CHORD_REL = 1e-4
#: Passing lanes: tried only while the timeline's finish is over this many times the
#: longest trip alone, at most this many tries a plan (each runs the time stage again,
#: whose cost grows with the square of the robots: a fleet of ``n`` gets at most
#: ``_LANE_WORK / n**2`` tries) and robots planned again; a lane may add this share of
#: the stretch it passes (plus the reach) to the robot's path, and is kept only when
#: the fleet gets home this much sooner.
_LANE_RATIO = 1.2
_LANE_TRIES = 12
_LANE_WORK = 20_000
_LANE_PLANS = 48
#: A lane keeps within this many reaches of the robot's own path (a way round a rack
#: is not a lane).
_LANE_WIDE = 3.0
_LANE_EXTRA = 0.25
_LANE_GAIN = 0.02


class Timed:
    """The ``timed`` strategy (:class:`nipath.strategies.Strategy`)."""

    name: ClassVar[str] = "timed"

    def plan(self, problem: Problem, timer: Timer, *, motion: Motion | None = None) -> Plan:
        """Plan every robot alone, then order them in time (:func:`plan_timed`).

        Parameters
        ----------
        problem : Problem
        timer : Timer
        motion : Motion, optional
            With it, who goes first at a meeting is judged on each robot's
            time-optimal profile.

        Returns
        -------
        Plan
            With ``alone``: every robot planned alone on the map.
        """
        timer.start("visibility_graph")
        graph = robots_graph(problem, through_nodes=False)
        static = map_obstacles(problem)
        stats = {"nodes": len(graph.coords), "edges": len(graph.edges), "searches": 0}
        stats |= {"checks": 0, "lane_nodes": 0, "lane_edges": 0, "waves": 0}
        checker = map_checker(problem)
        first: list[RobotPlan] = []
        timed = plan_timed(
            problem, graph, static, checker, timer, stats, alone=first, motion=motion
        )
        timer.stop()
        return Plan(timed, dict(timer.totals), stats, tuple(first))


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
    state = Corridors(problem, graph, static, checker, set(), avoid=np.zeros((0, 2)))
    timer = Timer(lambda: 0.0)
    stats = {"searches": 0, "checks": 0}
    return tuple(
        plan_robot(problem, state, i, rank[i], classes[i], 1, timer, stats)
        for i in range(len(robots))
    )


def plan_timed(
    problem: Problem,
    graph: VisibilityGraph,
    static: ObstacleSet,
    checker: CollisionChecker,
    timer: Timer,
    stats: dict[str, int],
    *,
    alone: list[RobotPlan] | None = None,
    motion: Motion | None = None,
) -> tuple[RobotPlan, ...]:
    """Plan every robot alone, order them in time, and give each its waits.

    Parameters
    ----------
    problem : Problem
    graph : VisibilityGraph
        The map's graph (as for ``lanes``).
    static : ObstacleSet
    checker : CollisionChecker
    timer : Timer
    stats : dict
        Counters, updated.
    alone : list, optional
        Filled with the first pass: every robot planned alone on the map, in request
        order (the same plans as :func:`plan_alone`).
    motion : Motion, optional
        With it, the timeline that decides the meetings drives each robot on its
        time-optimal profile (:func:`nipath.schedule.schedule_meetings`, ``pace``).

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
    shared = Corridors(problem, graph, static, checker, set(), avoid=np.zeros((0, 2)))
    tol = problem.tolerance
    chord = _CHORD_REL * tol.scale
    # How near two paths, or a path and a robot standing, count as meeting.
    reach = problem.options.separation + 4.0 * chord + tol.margin
    # Free space, for passing lanes: built the first time a lane is tried.
    made: list[Any] = []

    def room() -> Any:
        if not made:
            made.append(_free_space(problem, static, reach))
        return made[0]

    def plan_with(i: int, points: list[tuple[float, float]]) -> RobotPlan:
        state = shared
        if points:
            state = Corridors(
                problem, graph, static, checker, set(), avoid=np.array(points), avoid_reach=reach
            )
        return plan_robot(problem, state, i, rank[i], classes[i], 1, timer, stats)

    def plan(i: int) -> RobotPlan:
        return plan_with(i, avoid[i])

    for i in range(n):
        results[i] = plan(i)
    if alone is not None:
        alone.extend(results[i] for i in range(n))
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
    meet = Meetings(reach)
    index = {c.id: n + k for k, c in enumerate(fleet)}
    given = {
        n + k: [TimedWait(a, index[rid], d) for a, rid, d in c.waits] for k, c in enumerate(fleet)
    }
    # One drawn line per plan, kept while the plan stands (the meetings found on it too).
    drawn_of: dict[int, tuple[RobotPlan, Any]] = {}

    def drawn(i: int) -> Any:
        hit = drawn_of.get(i)
        if hit is None or hit[0] is not results[i]:
            hit = drawn_of[i] = (results[i], _line(results[i], chord))
        return hit[1]

    pace_of: dict[int, tuple[RobotPlan, tuple[Any, Any]]] = {}

    def paced(i: int, limits: Motion) -> tuple[Any, Any]:
        """Robot ``i``'s time-optimal profile: seconds alone at stations along its path."""
        hit = pace_of.get(i)
        if hit is None or hit[0] is not results[i]:
            hit = pace_of[i] = (results[i], profile_stations(results[i].pieces or (), limits))
        return hit[1]

    def settle() -> tuple[list[int], dict[int, list[TimedWait]], dict[int, list[int]], float]:
        """Detour, discard and order until nothing is stuck: the sequence, waits, finish."""
        pairs: dict[tuple[int, int], tuple[bool, bool]] = {}
        lines: dict[int, Any] = {}
        sequence: list[int] = []
        waits: dict[int, list[TimedWait]] = {}
        dropped: dict[int, list[int]] = {}
        clock: list[float] = []
        for _round in range(_ROUNDS + 1):
            timer.start("lanes")
            movers = [i for i in range(n) if results[i].planned and i not in blocked]
            live = movers + sorted(fixed)
            lines = {i: drawn(i) for i in movers} | fixed_lines
            lengths = {i: float(results[i].length or 0.0) for i in live}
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
            pairs = _pairs(
                live, lines, src, dst, reach, meet=meet, lengths=lengths, movers=movers, fixed=fixed
            )
            for (i, j), (i_first, j_first) in pairs.items():
                if i_first or j_first or i in again or j in again:
                    continue
                # Stuck: either of the two tries the ways round the other's source or
                # destination that free an order; the way that adds least is taken.
                # A committed robot is never planned again.
                tried: list[tuple[int, float, int, list[tuple[float, float]], RobotPlan]] = []
                ways = [(x, y) for x, y in ((i, j), (j, i)) if x not in fixed]
                for x, y in sorted(ways, key=lambda p: -rank[p[0]]):
                    fixes: list[list[tuple[float, float]]] = [
                        [fix]
                        for fix in _detours_for(
                            x, y, lines, src, dst, reach, y_first_only=y in fixed
                        )
                        if fix not in avoid[x]
                    ]
                    # Or a lane beside the other's path where the two meet head-on (the
                    # middle of its stretch), if the aisle is wide enough for two.
                    fixes += _lanes_for(x, y, i, j, lines, lengths, meet, reach, src, dst, room)
                    for fix_pts in fixes:
                        keep = avoid[x]
                        avoid[x] = [*keep, *fix_pts]
                        r = plan(x)
                        avoid[x] = keep
                        if (
                            r.planned
                            and len(fix_pts) > 1
                            and (
                                shapely.hausdorff_distance(_line(r, chord), lines[x])
                                > _LANE_WIDE * reach
                            )
                        ):
                            continue  # not a lane: a way round something else
                        if r.planned:
                            # The way that leaves it stuck with the fewest robots, then the
                            # shortest: a detour that only moves the problem helps nobody.
                            mine = {**lines, x: _line(r, chord)}
                            long = {**lengths, x: float(r.length or 0.0)}
                            others = [x, *(k for k in live if k != x)]
                            left = _pairs(others, mine, src, dst, reach, meet=meet,
                                          lengths=long, movers=[x], fixed=fixed)  # fmt: skip
                            stuck_with = sum(1 for a, b in left.values() if not (a or b))
                            longer = float(r.length or 0.0) - lengths[x]
                            tried.append((stuck_with, longer, x, [*keep, *fix_pts], r))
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
            sequence = _committed_order(fleet, n) + _order(ordered, pairs, lines, rank)
            # The waits decide each meeting on its own; a robot that can neither go first
            # nor hold there without a cycle of waits stays home, and the next round plans
            # the others round its source.
            pace = None if motion is None else {k: paced(k, motion) for k in sequence}
            waits, dropped = schedule_meetings(
                sequence, pairs, lines, lengths, reach, given, meet=meet, fixed=fixed, pace=pace,
                checkpoint=timer.check, finish=clock,
            )  # fmt: skip
            if dropped and _round < _ROUNDS:
                # A cycle of forced meetings: a meeting is forced by a source or destination
                # in it, so one of the two robots tries a way round the other's (the
                # shortest that plans); only a robot with no such way stays home.
                for x, members in dropped.items():
                    found: list[tuple[float, int, tuple[float, float], RobotPlan]] = []
                    for y in members:
                        for a, b in ((x, y), (y, x)):
                            if a in fixed or a in blocked:
                                continue
                            for p in _ends_near(b, lines[a], src, dst, reach, n):
                                if p in avoid[a]:
                                    continue
                                r = plan_with(a, [*avoid[a], p])
                                if r.planned:
                                    found.append((float(r.length or 0.0) - lengths[a], a, p, r))
                    if found:
                        _, a, p, r = min(found, key=lambda t: (t[0], t[1]))
                        avoid[a] = [*avoid[a], p]
                        results[a] = r
                    else:
                        blocked[x] = [_blocker(j, x, lines, src, dst, reach) for j in members]
                sequence = []
                continue
            for i, members in dropped.items():
                blocked[i] = [_blocker(j, i, lines, src, dst, reach) for j in members]
            if not stuck or _round == _ROUNDS:
                break
            sequence = []
        return sequence, waits, dropped, clock[-1] if clock else 0.0

    sequence, waits, dropped, finish = settle()

    def home(seq: list[int], gone: dict[int, list[int]]) -> int:
        return sum(1 for i in seq if i not in gone and i not in fixed)

    def alone_time(i: int) -> float:
        return (
            float(paced(i, motion)[1][-1])
            if motion is not None
            else float(results[i].length or 0.0)
        )

    # Passing lanes: two robots that meet head-on along a stretch are ordered by waits,
    # one holding until the other is through; where the aisle is wide enough, one of
    # them may instead take a lane beside the other's path (planned again keeping the
    # reach from that stretch).  A lane is kept only when the whole fleet gets home
    # sooner and no robot is lost; the plan stays certified either way.
    movers0 = [i for i in sequence if i not in dropped and i not in fixed]
    bound = max((alone_time(i) for i in movers0), default=0.0)
    tries = plans = 0
    most = min(_LANE_TRIES, _LANE_WORK // max(1, len(movers0)) ** 2)
    seen: set[tuple[int, int, int]] = set()
    improved = True
    while improved and tries < most and plans < _LANE_PLANS and finish > _LANE_RATIO * bound:
        improved = False
        placed = [i for i in sequence if i not in dropped]
        lines_now = {i: drawn(i) for i in placed if i not in fixed} | fixed_lines
        lengths_now = {i: float(results[i].length or 0.0) for i in placed}
        for x, y, s0, s1 in _head_on(placed, waits, lines_now, lengths_now, meet, reach, fixed):
            key = (x, y, int(s0 / reach))
            if key in seen:
                continue
            seen.add(key)
            if tries >= most or plans >= _LANE_PLANS:
                break
            timer.start("lanes")
            # Beside the other's path where there is room for two; the robot's own ends
            # stay open to it.
            pts = _wide_points(lines_now[y], lengths_now[y], s0, s1, reach, room())
            ends = np.array([src[x], dst[x]])
            pts = [p for p in pts if np.hypot(*(ends - p).T).min() > 2.0 * reach]
            if not pts:
                continue
            plans += 1
            lane = plan_with(x, [*avoid[x], *pts])
            extra = float(lane.length or 0.0) - lengths_now[x]
            if not lane.planned or extra > _LANE_EXTRA * (s1 - s0) + reach:
                continue
            if shapely.hausdorff_distance(_line(lane, chord), lines_now[x]) > _LANE_WIDE * reach:
                continue  # not a lane beside the other's path: a way round something else
            tries += 1
            kept = (dict(results), {k: list(v) for k, v in avoid.items()}, dict(blocked))
            results[x] = lane
            avoid[x] = [*avoid[x], *pts]
            got = settle()
            if home(got[0], got[2]) >= home(sequence, dropped) and got[3] < finish * (
                1.0 - _LANE_GAIN
            ):
                sequence, waits, dropped, finish = got
                improved = True
                break
            results.clear()
            results.update(kept[0])
            avoid.clear()
            avoid.update(kept[1])
            blocked.clear()
            blocked.update(kept[2])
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


def _head_on(
    placed: list[int],
    waits: dict[int, list[TimedWait]],
    lines: dict[int, Any],
    lengths: dict[int, float],
    meet: Meetings,
    reach: float,
    fixed: set[int],
) -> list[tuple[int, int, float, float]]:
    """Return ``(x, y, s0, s1)``: ``x`` might pass ``y``'s stretch ``[s0, s1]`` in a lane.

    The meetings of robots one of which waits for the other, where the two drive the
    stretch in opposite directions and it is longer than twice the reach; each both
    ways round (``x`` the robot that would move, never a committed one), the longest
    stretches first.
    """
    out: list[tuple[float, int, int, float, float]] = []
    done: set[tuple[int, int]] = set()
    for a in placed:
        for w in waits.get(a, ()):
            b = w.robot
            i, j = min(a, b), max(a, b)
            if (i, j) in done or i not in lines or j not in lines:
                continue
            done.add((i, j))
            for x0, x1, y0, y1 in meet(i, j, lines, lengths):
                if min(x1 - x0, y1 - y0) < 2.0 * reach:
                    continue
                li, lj = lines[i], lines[j]
                fi = li.length / lengths[i] if lengths[i] > 0 else 1.0
                fj = lj.length / lengths[j] if lengths[j] > 0 else 1.0
                p = li.interpolate(x0 * fi)
                if p.distance(lj.interpolate(y1 * fj)) >= p.distance(lj.interpolate(y0 * fj)):
                    continue  # the same way: the one behind follows, it holds only briefly
                for x, y, s0, s1 in ((i, j, y0, y1), (j, i, x0, x1)):
                    if x not in fixed:
                        out.append((-(s1 - s0), x, y, s0, s1))
    out.sort()
    return [(x, y, s0, s1) for _, x, y, s0, s1 in out]


def _lanes_for(
    x: int,
    y: int,
    i: int,
    j: int,
    lines: dict[int, Any],
    lengths: dict[int, float],
    meet: Meetings,
    reach: float,
    src: list[Any],
    dst: list[Any],
    room: Callable[[], Any],
) -> list[list[tuple[float, float]]]:
    """Return, per head-on meeting of ``i < j``, the points of ``y``'s stretch ``x`` avoids.

    Those with room for a lane beside them (:func:`_wide_points`), less the points near
    ``x``'s own source or destination.
    """
    out = []
    found = _head_on([i, j], {i: [TimedWait(0.0, j, 0.0)]}, lines, lengths, meet, reach, set())
    ends = np.array([src[x], dst[x]])
    for a, b, s0, s1 in found:
        if (a, b) != (x, y):
            continue
        pts = _wide_points(lines[y], lengths[y], s0, s1, reach, room())
        pts = [p for p in pts if np.hypot(*(ends - p).T).min() > 2.0 * reach]
        if pts:
            out.append(pts)
    return out


def _free_space(problem: Problem, static: ObstacleSet, reach: float) -> Any:
    """Return where a robot's centre may be: the bounds less the grown obstacles (prepared).

    Without bounds, a box round the obstacles and endpoints, padded by ten reaches.
    """
    box = problem.inner_bounds
    if box is None:
        pts = [
            np.asarray(p, dtype=float) for r in problem.robots for p in (r.source, r.destination)
        ]
        pts += [np.asarray(o, dtype=float) for o in problem.grown]
        allp = np.concatenate([p.reshape(-1, 2) for p in pts])
        lo, hi = allp.min(axis=0) - 10.0 * reach, allp.max(axis=0) + 10.0 * reach
        box = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    room = shapely.box(*box)
    region = static.region_geometry()
    if region is not None and not region.is_empty:
        room = room.difference(region)
    shapely.prepare(room)
    return room


def _wide_points(
    line: Any,
    length: float,
    s0: float,
    s1: float,
    reach: float,
    room: Any,
) -> list[tuple[float, float]]:
    """Return the points of a drawn path's stretch ``[s0, s1]`` with room for a lane beside.

    A station has room when a point ``reach`` to one side of the path (a little more)
    lies in ``room`` (free space: the bounds less the grown obstacles) and the way to it
    does too.  Only runs of such stations at least twice the reach long count, each
    less the reach at both ends (where the lane leaves the path and joins it again),
    ``reach / 2`` apart.
    """
    if s1 - s0 < 2.0 * reach or room is None:
        return []
    f = line.length / length if length > 0 else 1.0
    step = reach / 2.0
    k = max(2, math.ceil((s1 - s0) / step) + 1)
    st = np.linspace(s0, s1, k)
    pts = shapely.get_coordinates(shapely.line_interpolate_point(line, st * f))
    ahead = shapely.get_coordinates(
        shapely.line_interpolate_point(line, np.minimum(st * f + 1e-3 * reach, line.length))
    )
    back = shapely.get_coordinates(
        shapely.line_interpolate_point(line, np.maximum(st * f - 1e-3 * reach, 0.0))
    )
    d = ahead - back
    norm = np.hypot(d[:, 0], d[:, 1])
    norm[norm == 0] = 1.0
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / norm[:, None]
    wide = np.zeros(k, dtype=bool)
    for side in (1.0, -1.0):
        q = pts + side * 1.05 * reach * n
        ways = shapely.linestrings(np.stack([pts, q], axis=1))
        wide |= shapely.covers(room, ways)
    out: list[tuple[float, float]] = []
    start = None
    for m in range(k + 1):
        if m < k and wide[m]:
            start = m if start is None else start
            continue
        if start is not None:
            a, b = st[start] + reach, st[m - 1] - reach
            if st[m - 1] - st[start] >= 2.0 * reach and b >= a:
                keep = (st >= a) & (st <= b)
                out += [(float(x), float(y)) for x, y in pts[keep]]
            start = None
    return out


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
    meet: Meetings,
    lengths: dict[int, float],
    movers: list[int] | None = None,
    fixed: set[int] | frozenset[int] = frozenset(),
) -> dict[tuple[int, int], tuple[bool, bool]]:
    """Each pair of paths that come near: whether ``i`` may go first, whether ``j`` may.

    Judged at each meeting (:func:`find_meetings`): ``i`` may go first there when ``j`` can
    hold short of it (its source is not in it) and ``i`` leaves it (its destination is
    not in it).  A pair is stuck, ``(False, False)``, when some meeting allows neither;
    forced when one robot may go first at every meeting and the other may not; free,
    ``(True, True)``, otherwise, including pairs that meet more than once with
    different robots forced first at different meetings (the waits order each meeting
    on its own, :func:`_waits`).

    With ``movers``, only pairs with one of them (the others' pairs are settled; the
    movers are the first entries of ``live``); a robot in ``fixed`` (committed: it
    waits for no one) never lets the other go first, and two fixed robots make no pair.
    Fixed robots come after the movers in ``live``.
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

    # Whose source or destination lies near the other's path, exactly (the meetings are
    # found on buffers, whose chords sit a little inside the reach).
    sj_on_i, di_on_j = near(s[ja], li), near(d[ia], lj)
    si_on_j, dj_on_i = near(s[ia], lj), near(d[ja], li)
    out: dict[tuple[int, int], tuple[bool, bool]] = {}
    for k, (i, j) in enumerate(zip(ia.tolist(), ja.tolist(), strict=True)):
        # The whole paths' answer: i first needs j's source off i's path and i's
        # destination off j's; j first the other way round.
        whole = (
            not sj_on_i[k] and not di_on_j[k] and j not in fixed,
            not si_on_j[k] and not dj_on_i[k],
        )
        if whole[0] or whole[1]:
            out[(i, j)] = whole
            continue
        found = meet(i, j, lines, lengths)
        li_, lj_ = lengths[i], lengths[j]
        # The meetings must show what the exact test found, or the whole answer stands.
        if (
            not found
            or bool(sj_on_i[k]) != any(y0 == 0.0 for _, _, y0, _ in found)
            or bool(di_on_j[k]) != any(x1 == li_ for _, x1, _, _ in found)
            or bool(si_on_j[k]) != any(x0 == 0.0 for x0, _, _, _ in found)
            or bool(dj_on_i[k]) != any(y1 == lj_ for _, _, _, y1 in found)
        ):
            out[(i, j)] = whole
            continue
        i_may = [y0 > 0.0 and x1 < li_ and j not in fixed for _, x1, y0, _ in found]
        j_may = [x0 > 0.0 and y1 < lj_ for x0, _, _, y1 in found]
        if not all(a or b for a, b in zip(i_may, j_may, strict=True)):
            out[(i, j)] = (False, False)
        elif all(i_may) or all(j_may):
            out[(i, j)] = (all(i_may), all(j_may))
        else:
            out[(i, j)] = (True, True)
    return out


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


def _ends_near(
    b: int, line: Any, src: list[Any], dst: list[Any], reach: float, n: int
) -> list[tuple[float, float]]:
    """Return robot ``b``'s source (a new robot's only) and destination near ``line``."""
    out = []
    for p in (src[b], dst[b]) if b < n else (dst[b],):
        if shapely.dwithin(shapely.points(p), line, reach):
            out.append((float(p[0]), float(p[1])))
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


def _order(
    live: list[int],
    pairs: dict[tuple[int, int], tuple[bool, bool]],
    lines: dict[int, Any],
    rank: dict[int, int],
) -> list[int]:
    """Return the robots in a topological order of the forced pairs, as far as one exists.

    Among the robots free to go, the longest path first (its trip sets the makespan).
    A cycle of forced pairs is broken at the robot with the fewest robots still to
    go before it: the pairs are forced path against path, but the waits order each
    meeting on its own, and a cycle of meetings is what :func:`schedule_meetings` refuses.
    """
    after: dict[int, set[int]] = {i: set() for i in live}
    before: dict[int, set[int]] = {i: set() for i in live}
    alive = set(live)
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
    waiting = {i: len(before[i]) for i in live}
    ready = [(key(i), i) for i in live if waiting[i] == 0]
    heapq.heapify(ready)
    left = set(live)
    while left:
        if ready:
            _, i = heapq.heappop(ready)
            if i not in left:
                continue
        else:
            i = min(left, key=lambda k: (waiting[k], key(k)))
        sequence.append(i)
        left.discard(i)
        for j in after[i]:
            if j in left:
                waiting[j] -= 1
                if waiting[j] == 0:
                    heapq.heappush(ready, (key(j), j))
    return sequence
