"""The multi-robot planner: Stage I with smoothing inside the loop (design 2.6), in waves.

``plan(problem)`` is a pure function of a validated :class:`~nipath.problem.Problem`:
the same problem always gives the same :class:`Plan`.

Two strategies share the attempt loop (search, smooth, check, blame an edge, retry):

* ``thesis``: after a success every graph edge that touches the path, or comes closer
  than two robots may, is deleted for good (the thesis's Stage I, kept bit for bit);
* ``lanes``: the path's corridor becomes an obstacle and the graph grows round it
  (:mod:`nipath.lanes`), so later robots can run beside it and round its ends.

With ``waves`` the robots left over are planned again on the empty floor, wave after
wave, while robots of earlier waves stand at their destinations and later ones at
their sources (every path keeps clear of every other robot's endpoints anyway).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from nipath._types import BoolArray, Coords, IntArray
from nipath.collision import CollisionChecker, Samples, sample_smoothed
from nipath.errors import Stopped
from nipath.geometry import Tolerance, merge_obstacles, near_segments, quad_min_radius
from nipath.lanes import Roadmap, corridor, footprint, lane_spacing
from nipath.mapcache import part
from nipath.motion import Motion
from nipath.pieces import Piece, path_length
from nipath.priority import (
    SuccessClass,
    attempt_budget,
    fewest_crossings_order,
    hull_hit_counts,
    priority_order,
    success_classes,
)
from nipath.problem import Options, Order, Problem, Robot, Smoothing, Strategy
from nipath.rounding import FINE_PIECE_TURN, MAX_PIECE_TURN, round_corners
from nipath.schedule import TimedWait
from nipath.search import Adjacency, independent_paths, shortest_path
from nipath.smoothing import Misfit, Smoothed, shift_path, smooth_path
from nipath.visibility import ObstacleSet, VisibilityGraph, build_visibility_graph, map_graph

__all__ = ["Plan", "Reason", "RobotPlan", "plan"]

Clock = Callable[[], float]

#: Waypoints offered to a robot whose routes ran out after one turned too sharply
#: (lanes): this many directions round each endpoint, at these multiples of the
#: turning radius.
_WAYPOINT_DIRECTIONS = 8
_WAYPOINT_RINGS = (2.0, 4.0)
#: Detour nodes round a robot standing in the way: a square's corners (its sides keep
#: the separation), few, since each is joined to every node it sees.
_DETOUR_DIRECTIONS = 4


class Reason(StrEnum):
    """Why a robot was discarded."""

    NO_PATH = "no_path"
    ATTEMPTS_EXHAUSTED = "attempts_exhausted"
    TURNING_RADIUS = "turning_radius_unmet"
    #: The verifier rejected the planned path (set by :func:`nipath.plan_json`).
    NOT_CERTIFIED = "not_certified"


@dataclass(frozen=True, slots=True)
class Blocker:
    """What closed a robot's way: a robot, how (``parked``, ``source``, ``path``), where."""

    robot: int
    kind: str
    at: tuple[float, float]


@dataclass(frozen=True)
class RobotPlan:
    """The outcome for one robot."""

    robot: Robot
    priority: int
    success_class: SuccessClass
    budget: int
    attempts: int
    pieces: tuple[Piece, ...] | None
    reference: Coords | None
    min_turn_radius: float | None
    reason: Reason | None
    #: The wave (from 1) the robot drives in; None when discarded.
    wave: int | None = None
    #: Under ``timed``: its waits (set by :mod:`nipath.timed`), and what closed its way
    #: when discarded there.
    waits: tuple[TimedWait, ...] | None = None
    blocked_by: tuple[Blocker, ...] = ()

    @property
    def planned(self) -> bool:
        """Whether the robot got a path."""
        return self.pieces is not None

    @property
    def length(self) -> float | None:
        """Exact length of the path (None when discarded)."""
        return None if self.pieces is None else path_length(self.pieces)


@dataclass(frozen=True)
class Plan:
    """The outcome for all robots, in request order, with where the time went."""

    robots: tuple[RobotPlan, ...]
    #: Seconds per stage: visibility_graph, order, search, smoothing, collision, lanes.
    timings: dict[str, float] = field(default_factory=dict)
    #: Counters: graph nodes and edges, searches, collision checks, waves.
    stats: dict[str, int] = field(default_factory=dict)
    #: Under ``timed``: every robot planned alone on the map, the strategy's first
    #: pass (what :func:`nipath.timed.plan_alone` gives), in request order.
    alone: tuple[RobotPlan, ...] | None = None

    @property
    def waves(self) -> int:
        """How many waves the planned robots need (0 if none is planned)."""
        return max((r.wave or 0 for r in self.robots), default=0)


def _no_clock() -> float:
    return 0.0


class _Timer:
    def __init__(self, clock: Clock, should_stop: Callable[[], bool] | None = None) -> None:
        self.clock = clock
        self.should_stop = should_stop
        self.totals = {
            "visibility_graph": 0.0,
            "order": 0.0,
            "search": 0.0,
            "smoothing": 0.0,
            "collision": 0.0,
            "lanes": 0.0,
        }
        self._stage = ""
        self._t = 0.0

    def check(self) -> None:
        """Raise :class:`~nipath.errors.Stopped` if the caller asks to stop."""
        if self.should_stop is not None and self.should_stop():
            raise Stopped("planning stopped: should_stop returned true")

    def start(self, stage: str) -> None:
        # Every stage begins here (searches, smoothing, checks, rounds): where the
        # caller's termination condition is asked.
        self.check()
        now = self.clock()
        if self._stage:
            self.totals[self._stage] += now - self._t
        self._stage, self._t = stage, now

    def stop(self) -> None:
        self.start("")


def plan(
    problem: Problem,
    *,
    clock: Clock = _no_clock,
    motion: Motion | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Plan:
    """Plan non-intersecting smooth paths for every robot of ``problem``.

    Parameters
    ----------
    problem : Problem
        From :func:`nipath.make_problem`.
    clock : callable, optional
        Returns seconds; used only to fill ``Plan.timings`` (the core reads no clock
        of its own).
    motion : Motion, optional
        The robots' limits (``nipath.motion.parse_motion``): under ``timed``, who goes
        first at a meeting is judged on each robot's time-optimal profile instead of
        unit speed.
    should_stop : callable, optional
        Asked between robots, attempts, searches and rounds; when it returns true the
        planner raises :class:`~nipath.errors.Stopped` (a deadline is the caller's:
        the planner reads no clock).

    Returns
    -------
    Plan

    Examples
    --------
    >>> from nipath.problem import make_problem
    >>> p = make_problem({"map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    ...                   "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
    ...                   "turning_radius": 1})
    >>> r = plan(p).robots[0]
    >>> r.planned, r.attempts, r.wave, r.reference.tolist()
    (True, 1, 1, [[0.0, 0.0], [4.0, -1.0], [6.0, -1.0], [10.0, 0.0]])
    """
    timer = _Timer(clock, should_stop)
    robots = problem.robots
    opts = problem.options
    tol = problem.tolerance
    timer.start("visibility_graph")
    lanes = opts.strategy is not Strategy.THESIS
    # The thesis's graph keeps every visible pair, since its Stage I deletes the edges
    # that touch a path; the lanes need only one edge between corners in a row.
    graph = robots_graph(problem, through_nodes=not lanes)
    static = map_obstacles(problem) if lanes else None
    if opts.strategy is Strategy.TIMED:
        from nipath.timed import plan_timed  # the strategy module builds on this one

        static = static or map_obstacles(problem)
        stats = {"nodes": len(graph.coords), "edges": len(graph.edges), "searches": 0}
        stats |= {"checks": 0, "lane_nodes": 0, "lane_edges": 0, "waves": 0}
        checker = map_checker(problem)
        first: list[RobotPlan] = []
        timed = plan_timed(
            problem, graph, static, checker, timer, stats, alone=first, motion=motion
        )
        timer.stop()
        return Plan(timed, dict(timer.totals), stats, tuple(first))
    timer.start("order")
    spacing = lane_spacing(opts.separation, tol)
    if opts.order is Order.SHORTEST_FIRST:
        order = priority_order(robots)
    else:
        paths = [None if p is None else graph.coords[p] for p in independent_paths(graph)]
        order = fewest_crossings_order(robots, paths, spacing)
    classes = success_classes(robots, order, hull_hit_counts(robots, problem.obstacles))
    rank = {i: k for k, i in enumerate(order)}
    stats = {"nodes": len(graph.coords), "edges": len(graph.edges), "searches": 0, "checks": 0}
    stats |= {"lane_nodes": 0, "lane_edges": 0, "waves": 0}
    results: dict[int, RobotPlan] = {}
    waiting = list(order)
    wave = 0
    timer.start("collision")
    checker = map_checker(problem)
    while waiting:
        wave += 1
        arrived = {i for i, r in results.items() if r.planned}
        timer.start("visibility_graph")
        wave_graph = graph if lanes else _graph_round_standing(problem, graph, arrived)
        outcome = _plan_wave(
            problem,
            wave_graph,
            static,
            checker,
            arrived,
            waiting,
            rank,
            classes,
            wave,
            timer,
            stats,
        )
        done = [i for i in waiting if outcome[i].planned]
        last = not opts.waves or not done
        for i in waiting:
            if outcome[i].planned or last:
                results[i] = outcome[i]
        if last:
            break
        waiting = [i for i in waiting if not outcome[i].planned]
    timer.stop()
    out = Plan(tuple(results[i] for i in range(len(robots))), dict(timer.totals), stats)
    stats["waves"] = out.waves
    return out


def robots_graph(problem: Problem, *, through_nodes: bool) -> VisibilityGraph:
    """Return the visibility graph of the map and every robot's endpoints.

    The map's part comes from the problem's cache entry (built there once per map);
    the graph itself is new, so a plan may grow its copy.

    Parameters
    ----------
    problem : Problem
    through_nodes : bool
        As for :func:`nipath.visibility.build_visibility_graph`.

    Returns
    -------
    VisibilityGraph
    """
    tol = problem.tolerance
    bounds = problem.inner_bounds
    base = part(
        problem.map_entry,
        ("graph", through_nodes),
        lambda: map_graph(
            problem.merged, bounds=bounds, tolerance=tol, through_nodes=through_nodes
        ),
    )
    robots = problem.robots
    return build_visibility_graph(
        problem.merged,
        np.array([r.source for r in robots], dtype=float),
        np.array([r.destination for r in robots], dtype=float),
        bounds=bounds,
        tolerance=tol,
        through_nodes=through_nodes,
        base=base,
    )


def map_obstacles(problem: Problem) -> ObstacleSet:
    """Return the map's obstacles prepared for segment queries (shared, read only)."""
    tol = problem.tolerance.linear
    return part(problem.map_entry, "obstacles", lambda: ObstacleSet(problem.merged, tol).prepare())


def map_checker(problem: Problem) -> CollisionChecker:
    """Return a collision checker of the map with the robots' endpoints standing.

    The map's obstacle index is built once per map (the cache entry's checker, which
    no plan changes); :meth:`CollisionChecker.fresh` gives this problem its own, as
    ``CollisionChecker(problem, ...)`` would.
    """
    sep = problem.options.separation
    proto = part(
        problem.map_entry,
        ("checker", sep),
        lambda: CollisionChecker(problem, separation=sep),
    )
    robots = problem.robots
    ends = np.array([xy for r in robots for xy in (r.source, r.destination)], dtype=float)
    return proto.fresh(ends, np.repeat(np.arange(len(robots)), 2))


class _Wave:
    """What one wave's robots must avoid: accepted paths, robots standing, the graph left.

    During wave k the robots of earlier waves stand at their destinations for good;
    every other robot is at its source and may still drive to its destination in this
    wave, so both of its points stay free until it is planned.
    """

    def __init__(
        self,
        problem: Problem,
        graph: VisibilityGraph,
        static: ObstacleSet | None,
        checker: CollisionChecker,
        arrived: set[int],
        avoid: Coords | None = None,
        avoid_reach: float | None = None,
    ) -> None:
        self.problem = problem
        robots = problem.robots
        #: Paths alone (``timed``): only ``avoid`` stands, and accepted paths are no
        #: obstacle to later ones.
        self.independent = avoid is not None
        standing: list[Any] = []
        owner: list[int] = []
        if avoid is not None:
            standing = [tuple(p) for p in np.asarray(avoid, dtype=float).reshape(-1, 2)]
            owner = [-1] * len(standing)
        for j, r in enumerate(robots):
            if avoid is not None:
                break
            if j in arrived:
                standing.append(r.destination)
                owner.append(-1)
            else:
                standing += [r.source, r.destination]
                owner += [j, j]
        self.checker = checker.fresh(np.array(standing, dtype=float), np.array(owner))
        self._standing = np.array(standing, dtype=float).reshape(-1, 2)
        self._standing_owner = np.array(owner, dtype=np.int64)
        #: Standing points no longer kept free (destinations of robots gone home).
        self._standing_free = np.zeros(len(self._standing), dtype=bool)
        self.graph = graph
        self._adjacency: Adjacency | None = None
        self._adjacency_edges = -1
        self._quantum = problem.tolerance.linear
        self._material = static.region_geometry() if static is not None else None
        #: Robots of this wave still to be planned after the current one.
        self.pending: set[int] = set()
        if static is not None:
            self.roadmap: Roadmap | None = Roadmap(
                graph, static, problem.tolerance, problem.inner_bounds
            )
            self.roadmap.add_obstacles(_standing_footprints(problem, arrived))
            if avoid is not None and standing:
                # The graph goes round the points to avoid, not only the check.
                self.roadmap.add_obstacles(_avoid_footprints(problem, standing, avoid_reach))
        else:
            self.roadmap = None
            self.alive = np.ones(len(graph.edges), dtype=bool)
            self._edge_a = graph.coords[graph.edges[:, 0]]
            self._edge_b = graph.coords[graph.edges[:, 1]]

    def add_waypoints(self, i: int) -> IntArray:
        """Add free-space nodes round robot ``i``'s endpoints, for its searches only.

        Rings of :data:`_WAYPOINT_DIRECTIONS` points at :data:`_WAYPOINT_RINGS` times
        the turning radius from each endpoint: a path can leave or reach an endpoint
        next to an obstacle along a wide loop, where the corners next to it leave no
        room for the arc.  They lie in the bounds, or without bounds within four times
        the scene's size of it (obstacles and endpoints).  None without a roadmap (the
        thesis strategy) or a radius.
        """
        rm = self.roadmap
        r = self.problem.options.turning_radius
        if rm is None or r <= 0:
            return np.zeros(0, dtype=np.int64)
        robot = self.problem.robots[i]
        turn = 2 * np.pi * np.arange(_WAYPOINT_DIRECTIONS) / _WAYPOINT_DIRECTIONS
        ring = np.stack([np.cos(turn), np.sin(turn)], axis=1)
        pts = np.concatenate(
            [np.array(p) + k * r * ring for p in (robot.source, robot.destination)
             for k in _WAYPOINT_RINGS]
        )  # fmt: skip
        # Not where the collision check would reject any path through them.
        others = np.array(
            [
                xy
                for j, o in enumerate(self.problem.robots)
                if j != i
                for xy in (o.source, o.destination)
            ],
            dtype=float,
        ).reshape(-1, 2)
        if self.problem.inner_bounds is None:
            # Without bounds, no farther out than four times the scene's size: a robot
            # is not sent on a loop far off the map to make its turning radius.
            scene = np.concatenate(
                [*self.problem.obstacles]
                + [np.array([r.source, r.destination]) for r in self.problem.robots]
            )
            lo, hi = scene.min(axis=0), scene.max(axis=0)
            pad = 4.0 * float((hi - lo).max())
            inside = np.all((pts >= lo - pad) & (pts <= hi + pad), axis=1)
            pts = pts[inside]
        sep = lane_spacing(self.problem.options.separation, self.problem.tolerance)
        if len(others):
            d = np.hypot(*(pts[:, None, :] - others[None, :, :]).transpose(2, 0, 1)).min(axis=1)
            pts = pts[d > 2 * sep]
        return rm.add_waypoints(pts, i)

    def hits_material(self, samples: Samples, hit: int) -> bool:
        """Whether sample ``hit`` comes near the map's obstacles (not only other robots)."""
        if self._material is None or self._material.is_empty:
            return False
        seg = shapely.linestrings([samples.a[hit], samples.b[hit]])
        reach = float(samples.err[hit]) + 4.0 * self.problem.tolerance.separation
        return bool(shapely.dwithin(seg, self._material, reach + self.problem.options.clearance))

    def release_destination(self, i: int) -> None:
        """Let later paths of this wave pass robot ``i``'s destination (it stays home)."""
        dst = np.asarray(self.problem.robots[i].destination, dtype=float)
        mine = np.flatnonzero((self._standing_owner == i) & (self._standing == dst).all(axis=1))
        self.checker.release(mine)
        self._standing_free[mine] = True

    def _others(self, i: int) -> Coords:
        """Where robots other than ``i`` stand (or may stand) now."""
        pts: Coords = self._standing[(self._standing_owner != i) & ~self._standing_free]
        return pts

    def blockers(self, samples: Samples, hit: int, i: int) -> Coords:
        """Return the robots standing still (not robot ``i``) that sample ``hit`` comes near.

        Those whose separation (with the sample's error and a few tolerances) the
        sample enters: the collision check's reason, when it was a standing robot.
        """
        pts = self._others(i)
        if not len(pts):
            return pts
        a, b = samples.a[hit], samples.b[hit]
        ab = b - a
        ll = float(ab @ ab)
        t = np.clip(((pts - a) @ ab) / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(pts))
        d = np.hypot(*(a + t[:, None] * ab - pts).T)
        reach = self.problem.options.separation + float(samples.err[hit])
        near: Coords = pts[d <= reach + 4.0 * self.problem.tolerance.separation]
        return near

    def add_detours(self, i: int, blockers: Coords) -> IntArray:
        """Add free-space nodes round robots standing in robot ``i``'s way, for its searches.

        The corners of a square round each, its sides just outside the separation
        (and the turning radius beyond it), whose edges only robot ``i``
        may use: on a floor with no corner near, a robot whose straight line passed a
        neighbour's dock too close had no way round it (two robots on an empty floor,
        each blocked by the other's start, were both discarded, waves or not).  None
        without a roadmap (the thesis strategy keeps the thesis's graph).
        """
        rm = self.roadmap
        if rm is None or not len(blockers):
            return np.zeros(0, dtype=np.int64)
        opts = self.problem.options
        sep = lane_spacing(opts.separation, self.problem.tolerance)
        rho = sep / math.cos(math.pi / _DETOUR_DIRECTIONS) * (1.0 + 1e-3)
        rho += opts.turning_radius
        turn = 2 * np.pi * (np.arange(_DETOUR_DIRECTIONS) + 0.5) / _DETOUR_DIRECTIONS
        ring = rho * np.stack([np.cos(turn), np.sin(turn)], axis=1)
        pts = (blockers[:, None, :] + ring[None, :, :]).reshape(-1, 2)
        # Not where the collision check would reject any path through them.
        others = self._others(i)
        if len(others):
            d = np.hypot(*(pts[:, None, :] - others[None, :, :]).transpose(2, 0, 1)).min(axis=1)
            pts = pts[d > sep * (1.0 + 1e-6)]
        return rm.add_waypoints(pts, i)

    def widen(
        self, usable: BoolArray, i: int
    ) -> tuple[VisibilityGraph, BoolArray, Adjacency, BoolArray]:
        """Return the graph to search after waypoints, and ``usable`` grown to match."""
        graph, alive, adjacency = self.search_graph()
        grown = alive[len(usable) :] & (
            (graph.owner[len(usable) :] == -1) | (graph.owner[len(usable) :] == i)
        )
        return graph, alive, adjacency, np.concatenate([usable, grown])

    def drop_waypoints(self, nodes: IntArray | None) -> None:
        """Remove a robot's waypoints once its attempts are over."""
        if nodes is not None and len(nodes) and self.roadmap is not None:
            self.roadmap.drop_nodes(nodes)

    def search_graph(self) -> tuple[VisibilityGraph, BoolArray, Adjacency]:
        """Return the graph to search now, which of its edges are alive, its adjacency."""
        if self.roadmap is None:
            if self._adjacency is None:
                self._adjacency = Adjacency.of(self.graph, quantum=self._quantum)
            return self.graph, self.alive, self._adjacency
        rm = self.roadmap
        g = VisibilityGraph(rm.coords, rm.edges, rm.weights, rm.owner, rm.n_corners)
        if self._adjacency is None or self._adjacency_edges != rm.version:
            # Between compactions the roadmap only grows: the last adjacency is
            # extended, not rebuilt (Adjacency.of checks that it is a prefix).
            self._adjacency = Adjacency.of(
                g, n_base=rm.n_base, quantum=self._quantum, previous=self._adjacency
            )
            self._adjacency_edges = rm.version
        return g, rm.alive, self._adjacency

    def accept(self, i: int, nodes: IntArray, smoothed: Smoothed, samples: Samples) -> None:
        """Make an accepted path an obstacle for the rest of the wave."""
        if self.independent:
            return
        opts = self.problem.options
        tol = self.problem.tolerance
        self.checker.accept(samples)
        if self.roadmap is None:
            interior = np.zeros(len(self.graph.coords), dtype=bool)
            interior[nodes[1:-1]] = True
            edges = self.graph.edges
            self.alive &= ~(interior[edges[:, 0]] | interior[edges[:, 1]])
            # Every edge that touches the accepted path, or comes closer to it than two
            # robots may, is gone for good: a later path along it could only collide.
            reach = opts.separation + float(samples.err.max(initial=0.0)) + 2 * tol.separation
            gone = near_segments(
                samples.a, samples.b, self._edge_a, self._edge_b, reach, np.flatnonzero(self.alive)
            )
            self.alive[gone] = False
            return
        spacing = lane_spacing(opts.separation, tol)
        others = np.array(
            [
                xy
                for k, r in enumerate(self.problem.robots)
                if k != i
                for xy in (r.source, r.destination)
            ],
            dtype=float,
        ).reshape(-1, 2)
        robots = self.problem.robots
        lines = np.array(
            [[robots[k].source, robots[k].destination] for k in sorted(self.pending)],
            dtype=float,
        ).reshape(-1, 2, 2)
        shape = corridor(
            smoothed.pieces,
            spacing=spacing,
            cap=opts.turning_radius + spacing,
            keep_out=others,
            tolerance=tol,
            material=self._material,
            keep_lines=lines,
        )
        self.roadmap.add_corridor(shape)


def _standing_footprints(problem: Problem, arrived: set[int]) -> list[Polygon]:
    """Squares round the robots that arrived in earlier waves, obstacles for the graph.

    A square that would cover a point some robot still needs is left out: the
    collision check keeps paths off that robot all the same.
    """
    opts = problem.options
    half = lane_spacing(opts.separation, problem.tolerance) * (1.0 + 1e-3)
    half += problem.tolerance.margin
    free = np.array(
        [
            xy
            for j, r in enumerate(problem.robots)
            if j not in arrived
            for xy in (r.source, r.destination)
        ],
        dtype=float,
    ).reshape(-1, 2)
    shapes = []
    for j in sorted(arrived):
        xy = np.array(problem.robots[j].destination, dtype=float)
        if len(free) and np.any(np.abs(free - xy).max(axis=1) <= half):
            continue
        shapes.append(footprint(xy, half))
    return shapes


def _avoid_footprints(
    problem: Problem, points: list[Any], reach: float | None = None
) -> list[Polygon]:
    """Squares round points a ``timed`` path must keep clear of, obstacles for the graph.

    Half a side is ``reach`` (how near the strategy counts a path as passing a point),
    or the separation.  As for :func:`_standing_footprints`, a square that would cover
    another robot's source or destination is left out (the collision check still
    keeps the path off the point).
    """
    opts = problem.options
    half = lane_spacing(opts.separation, problem.tolerance) if reach is None else reach
    half = half * (1.0 + 1e-3) + problem.tolerance.margin
    ends = np.array(
        [xy for r in problem.robots for xy in (r.source, r.destination)], dtype=float
    ).reshape(-1, 2)
    shapes = []
    for p in points:
        xy = np.asarray(p, dtype=float)
        cheb = np.abs(ends - xy).max(axis=1) if len(ends) else np.zeros(0)
        if np.any((cheb <= half) & (cheb > 0.0)):
            continue
        shapes.append(footprint(xy, half))
    return shapes


def _graph_round_standing(
    problem: Problem, graph: VisibilityGraph, arrived: set[int]
) -> VisibilityGraph:
    """Return the thesis strategy's graph for a wave, the robots standing as obstacles.

    Wave 1 has nobody standing and keeps the map's graph, bit for bit.  In a later wave
    the robots of earlier waves stand at their destinations: without nodes round them a
    path that only had to swerve round one had nowhere to go (the check rejected the
    straight line, and the robot was discarded though it plans alone).
    """
    squares = [np.asarray(f.exterior.coords)[:-1] for f in _standing_footprints(problem, arrived)]
    if not squares:
        return graph
    tol = problem.tolerance
    merged = merge_obstacles(
        [*problem.grown, *squares], tolerance=tol.linear, bounds=problem.inner_bounds
    )
    robots = problem.robots
    return build_visibility_graph(
        merged,
        np.array([r.source for r in robots], dtype=float),
        np.array([r.destination for r in robots], dtype=float),
        bounds=problem.inner_bounds,
        tolerance=tol,
        through_nodes=True,
    )


def _plan_wave(
    problem: Problem,
    graph: VisibilityGraph,
    static: ObstacleSet | None,
    checker: CollisionChecker,
    arrived: set[int],
    members: list[int],
    rank: dict[int, int],
    classes: dict[int, SuccessClass] | list[SuccessClass],
    wave: int,
    timer: _Timer,
    stats: dict[str, int],
) -> dict[int, RobotPlan]:
    timer.start("lanes")
    state = _Wave(problem, graph, static, checker, arrived)
    out = {}
    state.pending = set(members)
    for i in members:
        state.pending.discard(i)
        out[i] = _plan_one(problem, state, i, rank[i], classes[i], wave, timer, stats)
        if not out[i].planned:
            # It stays at its source for the rest of the wave: its destination need
            # not be kept free (kept, it blocked later robots' lines wave after wave).
            state.release_destination(i)
    if state.roadmap is not None:
        stats["lane_nodes"] += state.roadmap.added_nodes
        stats["lane_edges"] += state.roadmap.added_edges
    return out


def smooth_reference(
    reference: Coords, opts: Options, tol: Tolerance, *, rescue: bool = False, fine: bool = False
) -> Smoothed | Misfit:
    """Smooth a reference path the way ``opts`` asks.

    Parameters
    ----------
    reference : (m + 1, 2) ndarray of float
    opts : Options
    tol : Tolerance
    rescue : bool, default False
        Curvature smoothing only: where one circle rounds every corner and an
        endpoint lies inside it, try a single arc through both endpoints.  Lanes plans
        ask for it; the thesis strategy keeps its plans as they were.
    fine : bool, default False
        Curvature smoothing only: pieces four times finer, whose circles are 0.5 %
        over ``R`` instead of 8 % (with ``rescue``'s single arcs, either way round).
        Lanes plans try it on a route that misfits with the default pieces, or whose
        arc hits an obstacle or a wall: tighter arcs fit where wider ones had no room.

    Returns
    -------
    Smoothed or Misfit
    """
    r = opts.turning_radius
    if r > 0 and opts.smoothing is Smoothing.CURVATURE:
        # Far from the origin the stored control points are rounded by up to the
        # coordinates' noise, which can cost an arc a few millionths of its radius
        # (5e8 extents out); aim that much wider where it is more than the slack.
        wider = tol.noise / r
        if wider > tol.curvature:
            r *= 1.0 + wider
        turn = FINE_PIECE_TURN if fine else MAX_PIECE_TURN
        out = round_corners(
            reference, turning_radius=r, tolerance=tol, piece_turn=turn, single_arc=rescue
        )
        least = opts.turning_radius * (1.0 - tol.curvature)
        if isinstance(out, Smoothed) and out.min_radius is not None and out.min_radius < least:
            # What the verifier would refuse (rounding far out, which round_corners
            # guards against where it can see it) is a misfit here: the robot tries
            # another route instead of coming back not_certified.
            k = next(
                k
                for k, p in enumerate(out.pieces)
                if p.kind == "quadratic" and quad_min_radius(*p.points) < least
            )
            return Misfit(out.edges[k][0])
        return out
    shifted = shift_path(reference, turning_radius=r, mode=opts.smoothing, tolerance=tol)
    return smooth_path(shifted, turning_radius=r, mode=opts.smoothing, tolerance=tol)


def _plan_one(
    problem: Problem,
    state: _Wave,
    i: int,
    rank: int,
    success_class: SuccessClass,
    wave: int,
    timer: _Timer,
    stats: dict[str, int],
) -> RobotPlan:
    opts = problem.options
    tol = problem.tolerance
    robot = problem.robots[i]
    budget = attempt_budget(success_class, opts.max_attempts)
    # Lanes plans smooth with single arcs and finer pieces where the default ones fail
    # (curvature smoothing only: the thesis's has no circles to refine).
    rescue = (
        state.roadmap is not None
        and opts.smoothing is Smoothing.CURVATURE
        and opts.turning_radius > 0
    )
    if state.roadmap is not None:
        timer.start("lanes")
        state.roadmap.connect_endpoints(i)
    graph, alive, adjacency = state.search_graph()
    usable = alive & ((graph.owner == -1) | (graph.owner == i))
    src, dst = graph.source_node(i), graph.destination_node(i)
    reference: Coords | None = None
    misfits_only = True
    attempts = 0

    def discard(why: Reason) -> RobotPlan:
        return RobotPlan(robot, rank, success_class, budget, attempts, None, reference, None, why)

    waypoints: IntArray | None = None
    detours: IntArray | None = None
    blockers: list[Coords] = []
    misfits = 0

    def drop_extra() -> None:
        state.drop_waypoints(waypoints)
        state.drop_waypoints(detours)

    while attempts < budget:
        attempts += 1
        timer.start("search")
        stats["searches"] += 1
        nodes = shortest_path(adjacency, src, dst, usable=usable)
        if nodes is None and misfits and waypoints is None:
            # A route turned too sharply (typically at a corner next to an endpoint,
            # where the arc has no room): offer wide loops through free space round
            # both endpoints before giving up (lanes only).
            timer.start("lanes")
            waypoints = state.add_waypoints(i)
            if len(waypoints):
                graph, alive, adjacency, usable = state.widen(usable, i)
                timer.start("search")
                nodes = shortest_path(adjacency, src, dst, usable=usable)
        if nodes is None and blockers and detours is None:
            # Routes ran too near robots standing still, and none is left: offer nodes
            # round those robots (lanes only).
            timer.start("lanes")
            detours = state.add_detours(i, np.unique(np.concatenate(blockers), axis=0))
            if len(detours):
                graph, alive, adjacency, usable = state.widen(usable, i)
                timer.start("search")
                nodes = shortest_path(adjacency, src, dst, usable=usable)
        if nodes is None:
            drop_extra()
            # A robot whose every route failed only because its arcs did not fit is
            # held back by its turning radius, not by the map.
            return discard(
                Reason.TURNING_RADIUS if misfits_only and attempts > 1 else Reason.NO_PATH
            )
        reference = graph.coords[nodes]
        path_edges = adjacency.edge_ids(nodes)
        timer.start("smoothing")
        smoothed = smooth_reference(reference, opts, tol, rescue=rescue)
        fine = False
        if rescue and isinstance(smoothed, Misfit):
            # Circles 8 % over R (pieces of 45 degrees) leave no room; four times as
            # many pieces need only 0.5 %.  Only routes that misfit pay for them.
            finer = smooth_reference(reference, opts, tol, rescue=True, fine=True)
            if isinstance(finer, Smoothed):
                smoothed, fine = finer, True
        if isinstance(smoothed, Misfit):
            misfits += 1
            usable[path_edges[smoothed.edge]] = False
            continue
        samples = sample_smoothed(smoothed, tol.sample)
        timer.start("collision")
        stats["checks"] += 1
        hit = state.checker.first_collision(samples, i)
        if (
            hit is not None
            and rescue
            and not fine
            and samples.err[hit] > 0.0
            and state.hits_material(samples, hit)
        ):
            # The tighter arcs of finer pieces may clear the obstacle or wall an arc
            # hit (a U-turn over a rack under bounds close to it); not what a straight
            # leg, or another robot, is in the way of.
            timer.start("smoothing")
            finer = smooth_reference(reference, opts, tol, rescue=True, fine=True)
            if isinstance(finer, Smoothed):
                timer.start("collision")
                fine_samples = sample_smoothed(finer, tol.sample)
                if state.checker.first_collision(fine_samples, i) is None:
                    smoothed, samples, hit = finer, fine_samples, None
        if hit is not None:
            if fine:
                # The default arcs did not fit and the finer ones run into something:
                # still the turning radius that holds this route back.
                misfits += 1
            else:
                misfits_only = False
            usable[path_edges[int(samples.edge[hit])]] = False
            if opts.smoothing is Smoothing.THESIS and state.hits_material(samples, hit):
                # The thesis's arcs cut inside the corners they round: a route whose
                # arc ran into an obstacle (docking at a rack's end face) is what a
                # misfit is to curvature smoothing, and earns the waypoints too.
                misfits += 1
            if state.roadmap is not None and detours is None:
                blockers.append(state.blockers(samples, hit, i))
            continue
        timer.start("lanes")
        state.accept(i, nodes, smoothed, samples)
        drop_extra()
        return RobotPlan(
            robot,
            rank,
            success_class,
            budget,
            attempts,
            smoothed.pieces,
            reference,
            smoothed.min_radius,
            None,
            wave,
        )
    drop_extra()
    return discard(Reason.TURNING_RADIUS if misfits_only else Reason.ATTEMPTS_EXHAUSTED)
