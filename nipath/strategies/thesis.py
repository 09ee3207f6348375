"""The ``thesis`` strategy: the thesis's Stage I, edge deletion, kept bit for bit.

After a robot's path is accepted, every graph edge that touches it, or comes closer
to it than two robots may, is deleted for good (:class:`DeletedEdges`); the robots
that follow search what is left.  With ``waves`` the robots left over plan again on
the map's graph, rebuilt round the robots of earlier waves standing at their
destinations (:func:`graph_round_standing`).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from nipath._types import BoolArray, IntArray
from nipath.collision import CollisionChecker, Samples
from nipath.geometry import merge_obstacles, near_segments
from nipath.motion import Motion
from nipath.planner import Plan, Space, Timer
from nipath.problem import Problem
from nipath.search import Adjacency
from nipath.smoothing import Smoothed
from nipath.strategies.base import (
    map_checker,
    plan_in_waves,
    robots_graph,
    standing_footprints,
    wave_order,
)
from nipath.visibility import VisibilityGraph, build_visibility_graph

__all__ = ["DeletedEdges", "Thesis", "graph_round_standing"]


class DeletedEdges(Space):
    """The thesis's space: the graph, less every edge near an accepted path.

    Parameters
    ----------
    problem : Problem
    graph : VisibilityGraph
        The wave's graph (every visible pair: ``through_nodes``).
    checker : CollisionChecker
    arrived : set of int
        Robots of earlier waves, at their destinations.
    """

    def __init__(
        self,
        problem: Problem,
        graph: VisibilityGraph,
        checker: CollisionChecker,
        arrived: set[int],
    ) -> None:
        super().__init__(problem, graph, checker, arrived)
        self.alive = np.ones(len(graph.edges), dtype=bool)
        self._edge_a = graph.coords[graph.edges[:, 0]]
        self._edge_b = graph.coords[graph.edges[:, 1]]
        self._adjacency: Adjacency | None = None
        self._quantum = problem.tolerance.linear

    def search_graph(self) -> tuple[VisibilityGraph, BoolArray, Adjacency]:
        """Return the wave's graph, which of its edges are alive, its adjacency."""
        if self._adjacency is None:
            self._adjacency = Adjacency.of(self.graph, quantum=self._quantum)
        return self.graph, self.alive, self._adjacency

    def accept(self, i: int, nodes: IntArray, smoothed: Smoothed, samples: Samples) -> None:
        """Delete every edge through the path's nodes, or near its samples, for good."""
        opts = self.problem.options
        tol = self.problem.tolerance
        self.checker.accept(samples)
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


def graph_round_standing(
    problem: Problem, graph: VisibilityGraph, arrived: set[int]
) -> VisibilityGraph:
    """Return the thesis strategy's graph for a wave, the robots standing as obstacles.

    Wave 1 has nobody standing and keeps the map's graph, bit for bit.  In a later wave
    the robots of earlier waves stand at their destinations: without nodes round them a
    path that only had to swerve round one had nowhere to go (the check rejected the
    straight line, and the robot was discarded though it plans alone).

    Parameters
    ----------
    problem : Problem
    graph : VisibilityGraph
        The map's graph with every robot's endpoints.
    arrived : set of int
        Robots standing at their destinations.

    Returns
    -------
    VisibilityGraph
    """
    squares = [np.asarray(f.exterior.coords)[:-1] for f in standing_footprints(problem, arrived)]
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


class Thesis:
    """The ``thesis`` strategy (:class:`nipath.strategies.Strategy`)."""

    name: ClassVar[str] = "thesis"

    def plan(self, problem: Problem, timer: Timer, *, motion: Motion | None = None) -> Plan:
        """Plan every robot by edge deletion, in waves with ``waves``.

        Parameters
        ----------
        problem : Problem
        timer : Timer
        motion : Motion, optional
            Not used: the thesis plans in space only.

        Returns
        -------
        Plan
        """
        timer.start("visibility_graph")
        # The thesis's graph keeps every visible pair, since its Stage I deletes the
        # edges that touch a path.
        graph = robots_graph(problem, through_nodes=True)
        order, classes, stats = wave_order(problem, graph, timer)
        timer.start("collision")
        checker = map_checker(problem)
        return plan_in_waves(
            problem, order, classes, timer, stats,
            graph_for=lambda arrived: graph_round_standing(problem, graph, arrived),
            space_for=lambda g, arrived: DeletedEdges(problem, g, checker, arrived),
        )  # fmt: skip
