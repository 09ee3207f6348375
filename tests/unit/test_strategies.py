"""The strategies behind one protocol: each strategy's module, its space, and the dispatch."""

from __future__ import annotations

import numpy as np
import pytest

from nipath.planner import Space, Timer, plan, plan_robot
from nipath.priority import SuccessClass
from nipath.problem import Strategy as Name
from nipath.problem import make_problem
from nipath.strategies import strategy_for
from nipath.strategies.base import map_checker, map_obstacles, robots_graph
from nipath.strategies.lanes import Corridors
from nipath.strategies.thesis import DeletedEdges


def _aisle(strategy: str, **extra):
    return make_problem(
        {
            "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
            "robots": [
                {"id": "a", "source": [0, 0], "destination": [10, 0]},
                {"id": "b", "source": [0, 3], "destination": [10, 3]},
            ],
            "robot_radius": 0.3,
            "turning_radius": 0.5,
            "strategy": strategy,
            **extra,
        }
    )


@pytest.mark.parametrize("name", list(Name))
def test_every_strategy_of_the_request_has_a_module_of_that_name(name):
    s = strategy_for(name)
    assert s.name == name.value
    assert s.__class__.__module__ == f"nipath.strategies.{name.value}"


@pytest.mark.parametrize("name", ["thesis", "lanes", "timed"])
def test_plan_is_the_strategys_plan(name):
    problem = _aisle(name)
    mine = strategy_for(Name(name)).plan(problem, Timer(lambda: 0.0))
    theirs = plan(problem)
    assert [r.reference.tolist() for r in mine.robots] == [
        r.reference.tolist() for r in theirs.robots
    ]
    assert mine.stats == theirs.stats
    assert (mine.alone is not None) == (name == "timed")


def _first(problem, space: Space):
    return plan_robot(problem, space, 0, 0, SuccessClass.HIGH, 1, Timer(lambda: 0.0), {
        "searches": 0, "checks": 0,
    })  # fmt: skip


def test_edge_deletion_removes_the_edges_near_an_accepted_path():
    problem = _aisle("thesis")
    graph = robots_graph(problem, through_nodes=True)
    space = DeletedEdges(problem, graph, map_checker(problem), set())
    before = int(space.search_graph()[1].sum())
    r = _first(problem, space)
    assert r.planned
    after = int(space.search_graph()[1].sum())
    assert after < before
    # What is left keeps clear of the path: no live edge starts at one of its inner nodes.
    _, alive, _ = space.search_graph()
    inner = {tuple(p) for p in np.asarray(r.reference)[1:-1]}
    live = graph.edges[alive]
    assert not any(tuple(graph.coords[k]) in inner for k in live.ravel())


def test_corridors_grow_the_roadmap_and_alone_they_do_not():
    problem = _aisle("lanes")
    graph = robots_graph(problem, through_nodes=False)
    static = map_obstacles(problem)
    shared = Corridors(problem, graph, static, map_checker(problem), set())
    assert _first(problem, shared).planned
    stats = {"lane_nodes": 0, "lane_edges": 0}
    shared.finish(stats)
    assert stats["lane_nodes"] > 0
    alone = Corridors(problem, graph, static, map_checker(problem), set(), avoid=np.zeros((0, 2)))
    assert _first(problem, alone).planned
    stats = {"lane_nodes": 0, "lane_edges": 0}
    alone.finish(stats)
    assert stats == {"lane_nodes": 0, "lane_edges": 0}


def test_only_the_corridors_rescue_arcs_and_offer_detours():
    assert Corridors.rescue and Corridors.detours
    assert not DeletedEdges.rescue and not DeletedEdges.detours
    problem = _aisle("thesis")
    space = DeletedEdges(problem, robots_graph(problem, through_nodes=True),
                         map_checker(problem), set())  # fmt: skip
    assert len(space.add_waypoints(0)) == 0
    assert len(space.add_detours(0, np.array([[5.0, 2.0]]))) == 0


def test_a_path_over_its_length_limit_is_not_accepted_and_leaves_nothing():
    problem = _aisle("lanes")
    graph = robots_graph(problem, through_nodes=False)
    space = Corridors(problem, graph, map_obstacles(problem), map_checker(problem), set())
    r = plan_robot(problem, space, 0, 0, SuccessClass.HIGH, 1, Timer(lambda: 0.0),
                   {"searches": 0, "checks": 0}, max_length=5.0)  # fmt: skip
    assert not r.planned and r.reason == "no_path"
    assert space.roadmap.added_nodes == 0  # no corridor of a path that was refused
    ok = plan_robot(problem, space, 0, 0, SuccessClass.HIGH, 1, Timer(lambda: 0.0),
                    {"searches": 0, "checks": 0}, max_length=50.0)  # fmt: skip
    assert ok.planned and ok.length <= 50.0


def test_waves_with_limits_no_robot_meets_still_plan_every_robot():
    from nipath.strategies.base import plan_in_waves, wave_order

    problem = _aisle("lanes", waves=True)
    graph = robots_graph(problem, through_nodes=False)
    static = map_obstacles(problem)
    checker = map_checker(problem)
    timer = Timer(lambda: 0.0)
    order, classes, stats = wave_order(problem, graph, timer)
    out = plan_in_waves(
        problem, order, classes, timer, stats,
        graph_for=lambda arrived: graph,
        space_for=lambda g, arrived: Corridors(problem, g, static, checker, arrived),
        max_length={0: 1.0, 1: 1.0},  # shorter than any way: the wave plans again without
    )  # fmt: skip
    assert all(r.planned for r in out.robots)


def test_lanes_waves_keep_long_ways_round_for_later_waves():
    # random_pairs(50, 50, seed=0) with waves: a robot whose way round this wave's
    # corridors is over 1.25 times its shortest waits for a later wave, and the fleet
    # gets home within 1.5 times the lower bound (2.38 when every robot took its first
    # way).
    import nipath
    from nipath.makespan import MOTION
    from nipath.scenarios import random_pairs

    req = {**random_pairs(50, 50, seed=0).request, "motion": MOTION}
    body = nipath.plan_json({**req, "strategy": "lanes", "waves": True})
    s = body["summary"]
    assert s["verified"] and s["planned"] == 50
    assert s["makespan_s"] <= 1.5 * s["makespan_lower_bound_s"]
