"""The ``lanes`` strategy: an accepted path's corridor is an obstacle, the graph grows round it.

After a robot's path is accepted, its corridor (:func:`nipath.lanes.corridor`) becomes
an obstacle of the roadmap (:class:`nipath.lanes.Roadmap`), which grows nodes round it:
later robots can run beside an earlier path and round its ends (:class:`Corridors`).
A robot whose routes ran out gets waypoints round its endpoints and detours round the
robots standing in its way, for its own searches.  ``timed`` plans every robot in a
:class:`Corridors` space of its own with no other path in it (``avoid``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from shapely.geometry import Polygon

from nipath._types import BoolArray, Coords, IntArray
from nipath.collision import CollisionChecker, Samples
from nipath.lanes import Roadmap, corridor, footprint, lane_spacing
from nipath.motion import Motion
from nipath.planner import Plan, Space, Timer
from nipath.problem import Problem
from nipath.search import Adjacency, independent_paths
from nipath.smoothing import Smoothed
from nipath.strategies.base import (
    map_checker,
    map_obstacles,
    plan_in_waves,
    robots_graph,
    standing_footprints,
    wave_order,
)
from nipath.visibility import ObstacleSet, VisibilityGraph

__all__ = ["Corridors", "Lanes", "avoid_footprints"]

#: Waypoints offered to a robot whose routes ran out after one turned too sharply:
#: this many directions round each endpoint, at these multiples of the turning radius.
_WAYPOINT_DIRECTIONS = 8
_WAYPOINT_RINGS = (2.0, 4.0)
#: Detour nodes round a robot standing in the way: a square's corners (its sides keep
#: the separation), few, since each is joined to every node it sees.
_DETOUR_DIRECTIONS = 4
#: With waves, a route longer than this many times the robot's shortest on the map
#: waits for a later wave (:func:`nipath.strategies.base.plan_in_waves`).
_DEFER_LONGER = 1.25


class Corridors(Space):
    """The lanes' space: the roadmap, with every accepted path's corridor an obstacle.

    Parameters
    ----------
    problem : Problem
    graph : VisibilityGraph
        The map's graph with every robot's endpoints (one edge between corners in a
        row).
    static : ObstacleSet
        The map's obstacles (:func:`nipath.strategies.map_obstacles`).
    checker : CollisionChecker
    arrived : set of int
        Robots of earlier waves, at their destinations: squares round them are
        obstacles of the roadmap.
    avoid : array of (x, y), optional
        ``timed``: the points this robot's path must keep ``avoid_reach`` from; the
        roadmap goes round them, and accepted paths are no obstacle.
    avoid_reach : float, optional
        Half the side of the squares round ``avoid`` (the separation by default).
    """

    rescue = True
    detours = True

    def __init__(
        self,
        problem: Problem,
        graph: VisibilityGraph,
        static: ObstacleSet,
        checker: CollisionChecker,
        arrived: set[int],
        avoid: Coords | None = None,
        avoid_reach: float | None = None,
    ) -> None:
        super().__init__(problem, graph, checker, arrived, avoid)
        self._adjacency: Adjacency | None = None
        self._adjacency_edges = -1
        self._quantum = problem.tolerance.linear
        self._material = static.region_geometry()
        self.roadmap = Roadmap(graph, static, problem.tolerance, problem.inner_bounds)
        self.roadmap.add_obstacles(standing_footprints(problem, arrived))
        if avoid is not None and len(self._standing):
            # The graph goes round the points to avoid, not only the check.
            self.roadmap.add_obstacles(avoid_footprints(problem, self._standing, avoid_reach))

    def connect(self, i: int, timer: Timer) -> None:
        """Join robot ``i``'s endpoints to the roadmap."""
        timer.start("lanes")
        self.roadmap.connect_endpoints(i)

    def add_waypoints(self, i: int) -> IntArray:
        """Add free-space nodes round robot ``i``'s endpoints, for its searches only.

        Rings of :data:`_WAYPOINT_DIRECTIONS` points at :data:`_WAYPOINT_RINGS` times
        the turning radius from each endpoint: a path can leave or reach an endpoint
        next to an obstacle along a wide loop, where the corners next to it leave no
        room for the arc.  They lie in the bounds, or without bounds within four times
        the scene's size of it (obstacles and endpoints).  None without a turning
        radius.
        """
        rm = self.roadmap
        r = self.problem.options.turning_radius
        if r <= 0:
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

    def add_detours(self, i: int, blockers: Coords) -> IntArray:
        """Add free-space nodes round robots standing in robot ``i``'s way, for its searches.

        The corners of a square round each, its sides just outside the separation
        (and the turning radius beyond it), whose edges only robot ``i``
        may use: on a floor with no corner near, a robot whose straight line passed a
        neighbour's dock too close had no way round it (two robots on an empty floor,
        each blocked by the other's start, were both discarded, waves or not).
        """
        rm = self.roadmap
        if not len(blockers):
            return np.zeros(0, dtype=np.int64)
        opts = self.problem.options
        sep = lane_spacing(opts.separation, self.problem.tolerance)
        rho = sep / math.cos(math.pi / _DETOUR_DIRECTIONS) * (1.0 + 1e-3)
        rho += opts.turning_radius
        turn = 2 * np.pi * (np.arange(_DETOUR_DIRECTIONS) + 0.5) / _DETOUR_DIRECTIONS
        ring = rho * np.stack([np.cos(turn), np.sin(turn)], axis=1)
        pts = (blockers[:, None, :] + ring[None, :, :]).reshape(-1, 2)
        # Not where the collision check would reject any path through them.
        others = self.others(i)
        if len(others):
            d = np.hypot(*(pts[:, None, :] - others[None, :, :]).transpose(2, 0, 1)).min(axis=1)
            pts = pts[d > sep * (1.0 + 1e-6)]
        return rm.add_waypoints(pts, i)

    def drop_waypoints(self, nodes: IntArray | None) -> None:
        """Remove a robot's waypoints once its attempts are over."""
        if nodes is not None and len(nodes):
            self.roadmap.drop_nodes(nodes)

    def search_graph(self) -> tuple[VisibilityGraph, BoolArray, Adjacency]:
        """Return the roadmap as a graph, which of its edges are alive, its adjacency."""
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
        """Make the path's corridor an obstacle of the roadmap (none with ``avoid``)."""
        if self.independent:
            return
        opts = self.problem.options
        tol = self.problem.tolerance
        self.checker.accept(samples)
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

    def finish(self, stats: dict[str, int]) -> None:
        """Count the nodes and edges the wave's corridors added."""
        stats["lane_nodes"] += self.roadmap.added_nodes
        stats["lane_edges"] += self.roadmap.added_edges


def avoid_footprints(problem: Problem, points: Any, reach: float | None = None) -> list[Polygon]:
    """Squares round points a ``timed`` path must keep clear of, obstacles for the graph.

    Half a side is ``reach`` (how near the strategy counts a path as passing a point),
    or the separation.  As for :func:`~nipath.strategies.base.standing_footprints`, a
    square that would cover another robot's source or destination is left out (the
    collision check still keeps the path off the point).

    Parameters
    ----------
    problem : Problem
    points : array of (x, y)
    reach : float, optional

    Returns
    -------
    list of Polygon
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


class Lanes:
    """The ``lanes`` strategy (:class:`nipath.strategies.Strategy`)."""

    name: ClassVar[str] = "lanes"

    def plan(self, problem: Problem, timer: Timer, *, motion: Motion | None = None) -> Plan:
        """Plan every robot in corridors, in waves with ``waves``.

        Parameters
        ----------
        problem : Problem
        timer : Timer
        motion : Motion, optional
            Not used: waits come after the plan (:func:`nipath.schedule.add_waits`).

        Returns
        -------
        Plan
        """
        timer.start("visibility_graph")
        # The lanes need only one edge between corners in a row.
        graph = robots_graph(problem, through_nodes=False)
        static = map_obstacles(problem)
        order, classes, stats = wave_order(problem, graph, timer)
        timer.start("collision")
        checker = map_checker(problem)
        limits = None
        if problem.options.waves:
            # With waves, a robot whose route round this wave's corridors would be far
            # longer than its shortest waits for a later wave: waits order the waves
            # meeting by meeting, so a later wave costs little, and a long way round
            # sets the makespan.
            limits = {
                i: _DEFER_LONGER * float(np.hypot(*np.diff(graph.coords[p], axis=0).T).sum())
                for i, p in enumerate(independent_paths(graph))
                if p is not None
            }
        return plan_in_waves(
            problem, order, classes, timer, stats,
            graph_for=lambda arrived: graph,
            space_for=lambda g, arrived: Corridors(problem, g, static, checker, arrived),
            max_length=limits,
        )  # fmt: skip
