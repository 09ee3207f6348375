"""The multi-robot planner: thesis Stage I with smoothing inside the loop (SPEC 2.6).

``plan(problem)`` is a pure function of a validated :class:`~nipath.problem.Problem`:
the same problem always gives the same :class:`Plan`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from nipath._types import BoolArray, Coords
from nipath.collision import CollisionChecker, sample_smoothed
from nipath.geometry import SegmentIndex, Tolerance
from nipath.pieces import Piece, path_length
from nipath.priority import (
    SuccessClass,
    attempt_budget,
    hull_hit_counts,
    priority_order,
    success_classes,
)
from nipath.problem import Options, Problem, Robot, Smoothing
from nipath.rounding import round_corners
from nipath.search import shortest_path
from nipath.smoothing import Misfit, Smoothed, shift_path, smooth_path
from nipath.visibility import VisibilityGraph, build_visibility_graph

__all__ = ["Plan", "Reason", "RobotPlan", "plan"]

Clock = Callable[[], float]


class Reason(StrEnum):
    """Why a robot was discarded."""

    NO_PATH = "no_path"
    ATTEMPTS_EXHAUSTED = "attempts_exhausted"
    TURNING_RADIUS = "turning_radius_unmet"
    #: The verifier rejected the planned path (set by :func:`nipath.plan_json`).
    NOT_CERTIFIED = "not_certified"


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
    #: Seconds per stage: visibility_graph, search, smoothing, collision.
    timings: dict[str, float] = field(default_factory=dict)
    #: Counters: graph nodes and edges, searches, collision checks.
    stats: dict[str, int] = field(default_factory=dict)


def _no_clock() -> float:
    return 0.0


class _Timer:
    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.totals = {"visibility_graph": 0.0, "search": 0.0, "smoothing": 0.0, "collision": 0.0}
        self._stage = ""
        self._t = 0.0

    def start(self, stage: str) -> None:
        now = self.clock()
        if self._stage:
            self.totals[self._stage] += now - self._t
        self._stage, self._t = stage, now

    def stop(self) -> None:
        self.start("")


def plan(problem: Problem, *, clock: Clock = _no_clock) -> Plan:
    """Plan non-intersecting smooth paths for every robot of ``problem``.

    Parameters
    ----------
    problem : Problem
        From :func:`nipath.make_problem`.
    clock : callable, optional
        Returns seconds; used only to fill ``Plan.timings`` (the core reads no clock
        of its own).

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
    >>> r.planned, r.attempts, r.reference.tolist()
    (True, 1, [[0.0, 0.0], [4.0, 1.0], [6.0, 1.0], [10.0, 0.0]])
    """
    timer = _Timer(clock)
    robots = problem.robots
    tol = problem.tolerance
    timer.start("visibility_graph")
    sources = np.array([r.source for r in robots], dtype=float)
    destinations = np.array([r.destination for r in robots], dtype=float)
    graph = build_visibility_graph(
        problem.merged, sources, destinations, bounds=problem.inner_bounds, tolerance=tol
    )
    edge_id = {(int(i), int(j)): k for k, (i, j) in enumerate(graph.edges)}
    graph_index = SegmentIndex(graph.coords[graph.edges[:, 0]], graph.coords[graph.edges[:, 1]])
    order = priority_order(robots)
    classes = success_classes(robots, order, hull_hit_counts(robots, problem.obstacles))
    timer.start("collision")
    checker = CollisionChecker(problem, separation=problem.options.separation)
    alive = np.ones(len(graph.edges), dtype=bool)
    results: dict[int, RobotPlan] = {}
    stats = {"nodes": len(graph.coords), "edges": len(graph.edges), "searches": 0, "checks": 0}
    for rank, i in enumerate(order):
        result = _plan_one(
            problem, graph, edge_id, graph_index, checker, alive, i, rank, classes[i], timer, stats
        )
        results[i] = result
    timer.stop()
    return Plan(tuple(results[i] for i in range(len(robots))), dict(timer.totals), stats)


def smooth_reference(reference: Coords, opts: Options, tol: Tolerance) -> Smoothed | Misfit:
    """Smooth a reference path the way ``opts`` asks.

    Parameters
    ----------
    reference : (m + 1, 2) ndarray of float
    opts : Options
    tol : Tolerance

    Returns
    -------
    Smoothed or Misfit
    """
    r = opts.turning_radius
    if r > 0 and opts.smoothing is Smoothing.CURVATURE:
        return round_corners(reference, turning_radius=r, tolerance=tol)
    shifted = shift_path(reference, turning_radius=r, mode=opts.smoothing, tolerance=tol)
    return smooth_path(shifted, turning_radius=r, mode=opts.smoothing, tolerance=tol)


def _plan_one(
    problem: Problem,
    graph: VisibilityGraph,
    edge_id: dict[tuple[int, int], int],
    graph_index: SegmentIndex,
    checker: CollisionChecker,
    alive: BoolArray,
    i: int,
    rank: int,
    success_class: SuccessClass,
    timer: _Timer,
    stats: dict[str, int],
) -> RobotPlan:
    opts = problem.options
    tol = problem.tolerance
    robot = problem.robots[i]
    budget = attempt_budget(success_class, opts.max_attempts)
    usable = alive & ((graph.owner == -1) | (graph.owner == i))
    src, dst = graph.source_node(i), graph.destination_node(i)
    reference: Coords | None = None
    misfits_only = True
    attempts = 0
    while attempts < budget:
        attempts += 1
        timer.start("search")
        stats["searches"] += 1
        nodes = shortest_path(graph, src, dst, usable=usable)
        if nodes is None:
            # A robot whose every route failed only because its arcs did not fit is
            # held back by its turning radius, not by the map.
            why = Reason.TURNING_RADIUS if misfits_only and attempts > 1 else Reason.NO_PATH
            return RobotPlan(
                robot, rank, success_class, budget, attempts, None, reference, None, why
            )
        reference = graph.coords[nodes]
        path_edges = [
            edge_id[(min(a, b), max(a, b))]
            for a, b in zip(nodes[:-1].tolist(), nodes[1:].tolist(), strict=True)
        ]
        timer.start("smoothing")
        smoothed = smooth_reference(reference, opts, tol)
        if isinstance(smoothed, Misfit):
            usable[path_edges[smoothed.edge]] = False
            continue
        samples = sample_smoothed(smoothed, tol.sample)
        timer.start("collision")
        stats["checks"] += 1
        hit = checker.first_collision(samples, i)
        if hit is not None:
            misfits_only = False
            usable[path_edges[int(samples.edge[hit])]] = False
            continue
        checker.accept(samples)
        interior = nodes[1:-1]
        alive &= ~np.isin(graph.edges, interior).any(axis=1)
        # Every edge that touches the accepted path, or comes closer to it than two
        # robots may, is gone for good: a later path along it could only collide.
        reach = opts.separation + float(samples.err.max(initial=0.0)) + 2 * tol.separation
        _q, t = graph_index.within(samples.a, samples.b, reach)
        alive[t] = False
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
        )
    reason = Reason.TURNING_RADIUS if misfits_only else Reason.ATTEMPTS_EXHAUSTED
    return RobotPlan(robot, rank, success_class, budget, attempts, None, reference, None, reason)
