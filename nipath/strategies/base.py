"""What every strategy starts from: the map's graph, obstacles and checker, and waves.

The map's parts come from the problem's cache entry (:mod:`nipath.mapcache`), built
once per map; each plan gets its own copy to grow.  :func:`plan_in_waves` is the loop
that the wave strategies (``thesis`` and ``lanes``) share: plan every robot waiting,
in priority order, in a fresh :class:`~nipath.planner.Space`; with ``waves``, plan
those left over again while the robots planned stand at their destinations.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from shapely.geometry import Polygon

from nipath.collision import CollisionChecker
from nipath.lanes import footprint, lane_spacing
from nipath.mapcache import part
from nipath.planner import Plan, RobotPlan, Space, Timer, plan_robot
from nipath.priority import (
    SuccessClass,
    fewest_crossings_order,
    hull_hit_counts,
    priority_order,
    success_classes,
)
from nipath.problem import Order, Problem
from nipath.search import independent_paths
from nipath.visibility import ObstacleSet, VisibilityGraph, build_visibility_graph, map_graph

__all__ = [
    "map_checker",
    "map_obstacles",
    "plan_in_waves",
    "robots_graph",
    "standing_footprints",
    "wave_order",
]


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


def standing_footprints(problem: Problem, arrived: set[int]) -> list[Polygon]:
    """Squares round the robots that arrived in earlier waves, obstacles for the graph.

    A square that would cover a point some robot still needs is left out: the
    collision check keeps paths off that robot all the same.

    Parameters
    ----------
    problem : Problem
    arrived : set of int
        Robots standing at their destinations.

    Returns
    -------
    list of Polygon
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


def plan_in_waves(
    problem: Problem,
    order: list[int],
    classes: dict[int, SuccessClass] | list[SuccessClass],
    timer: Timer,
    stats: dict[str, int],
    *,
    graph_for: Callable[[set[int]], VisibilityGraph],
    space_for: Callable[[VisibilityGraph, set[int]], Space],
    max_length: dict[int, float] | None = None,
) -> Plan:
    """Plan the robots in ``order``, wave after wave with ``waves``, and return the plan.

    Parameters
    ----------
    problem : Problem
    order : list of int
        The priority order.
    classes : list or dict
        Each robot's success class.
    timer : Timer
    stats : dict
        Counters; ``waves`` is set here.
    graph_for : callable
        ``graph_for(arrived)``: the graph of a wave, with the robots of earlier waves
        (``arrived``) standing at their destinations.
    space_for : callable
        ``space_for(graph, arrived)``: the strategy's space for the wave.
    max_length : dict, optional
        With ``waves``: a robot whose path in a wave would be longer than this waits
        for a later wave instead.  A wave that would plan no robot plans again without
        the limits, and so do all later waves, so every robot that can be planned
        still is.

    Returns
    -------
    Plan
    """
    opts = problem.options
    rank = {i: k for k, i in enumerate(order)}
    results: dict[int, RobotPlan] = {}
    waiting = list(order)
    wave = 0
    limits = dict(max_length) if opts.waves and max_length else None
    while waiting:
        wave += 1
        arrived = {i for i, r in results.items() if r.planned}
        timer.start("visibility_graph")
        wave_graph = graph_for(arrived)
        while True:
            timer.start("lanes")
            state = space_for(wave_graph, arrived)
            outcome: dict[int, RobotPlan] = {}
            state.pending = set(waiting)
            for i in waiting:
                state.pending.discard(i)
                outcome[i] = plan_robot(
                    problem, state, i, rank[i], classes[i], wave, timer, stats,
                    None if limits is None else limits.get(i),
                )  # fmt: skip
                if not outcome[i].planned:
                    # It stays at its source for the rest of the wave: its destination
                    # need not be kept free (kept, it blocked later robots' lines wave
                    # after wave).
                    state.release_destination(i)
            state.finish(stats)
            if limits is None or any(outcome[i].planned for i in waiting):
                break
            limits = None  # no robot within its limit: the rest plan as they can
        done = [i for i in waiting if outcome[i].planned]
        last = not opts.waves or not done
        for i in waiting:
            if outcome[i].planned or last:
                results[i] = outcome[i]
        if last:
            break
        waiting = [i for i in waiting if not outcome[i].planned]
    timer.stop()
    out = Plan(tuple(results[i] for i in range(len(problem.robots))), dict(timer.totals), stats)
    stats["waves"] = out.waves
    return out


def wave_order(
    problem: Problem, graph: VisibilityGraph, timer: Timer
) -> tuple[list[int], list[SuccessClass], dict[str, int]]:
    """Return the priority order, the success classes and fresh counters of a wave plan.

    Parameters
    ----------
    problem : Problem
        Its ``order`` option picks shortest first or fewest crossings (design 2.3).
    graph : VisibilityGraph
        The strategy's graph (fewest crossings compares the robots' routes on it).
    timer : Timer

    Returns
    -------
    order : list of int
    classes : list of SuccessClass
    stats : dict
    """
    robots = problem.robots
    opts = problem.options
    timer.start("order")
    if opts.order is Order.SHORTEST_FIRST:
        order = priority_order(robots)
    else:
        spacing = lane_spacing(opts.separation, problem.tolerance)
        paths = [None if p is None else graph.coords[p] for p in independent_paths(graph)]
        order = fewest_crossings_order(robots, paths, spacing)
    classes = success_classes(robots, order, hull_hit_counts(robots, problem.obstacles))
    stats = {"nodes": len(graph.coords), "edges": len(graph.edges), "searches": 0, "checks": 0}
    stats |= {"lane_nodes": 0, "lane_edges": 0, "waves": 0}
    return order, classes, stats
