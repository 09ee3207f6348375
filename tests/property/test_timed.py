"""The ``timed`` strategy: shared aisles ordered in time, certified, and driven at random.

First the cases a user tries: one robot and one obstacle; two robots whose straight
lines cross; a robot whose way passes another's parking spot; two robots swapping ends
of a single-lane aisle.  Then random floors, planned and driven by the randomised
execution simulator (tests/execution.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nipath
from nipath.scenarios import aisles, random_pairs
from tests.execution import simulate
from tests.scenes import closed_corridor


def _sep(req):
    return 2 * float(req.get("robot_radius", 0.0)) + float(req.get("clearance", 0.0))


def _plan(req):
    body = nipath.plan_json({**req, "strategy": "timed"})
    assert body["summary"]["verified"], body["summary"]["violations"]
    assert body["summary"]["strategy"] == "timed"
    return body


def _props(body):
    return {f["id"]: f["properties"] for f in body["features"]}


def test_one_robot_and_one_obstacle():
    req = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
        "robot_radius": 0.3,
        "clearance": 0.1,
        "turning_radius": 1.0,
    }
    p = _props(_plan(req))["a"]
    assert p["status"] == "planned" and p["waits"] == [] and p["wave"] is None
    assert p["min_turn_radius"] >= 1.0 * (1 - 1e-9)


def test_crossing_robots_keep_their_straight_lines_and_one_waits():
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [10, -10], "destination": [10, 10]},
        ],
        "robot_radius": 0.5,
    }
    body = _plan(req)
    p = _props(body)
    assert p["a"]["length"] == 20.0 and p["b"]["length"] == 20.0
    waits = p["a"]["waits"] + p["b"]["waits"]
    assert len(waits) == 1
    w = waits[0]
    # held short of the crossing (at 10) until the other is past it
    assert 0 < w["at"] < 10 - 0.5 and 10 + 0.5 < w["distance"] <= 20
    rng = np.random.default_rng(3)
    for _ in range(10):
        run = simulate(req, body, rng)
        assert run.finished and run.closest >= _sep(req) - 1e-6


def test_a_way_past_a_parking_spot_goes_before_the_robot_parks():
    # a parks at (10, 0), on b's straight way: b passes first, a holds short of it.
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [10, 0]},
            {"id": "b", "source": [10, -10], "destination": [10, 10]},
        ],
        "robot_radius": 0.5,
    }
    p = _props(_plan(req))
    assert p["a"]["status"] == p["b"]["status"] == "planned"
    assert p["b"]["waits"] == [] and [w["robot_id"] for w in p["a"]["waits"]] == ["b"]
    assert p["b"]["length"] == 20.0  # no detour: time does it


def _lane(width):
    half = width / 2
    return {
        "map": {
            "obstacles": [
                [[0, half], [20, half], [20, half + 2], [0, half + 2]],
                [[0, -half - 2], [20, -half - 2], [20, -half], [0, -half]],
            ],
            "bounds": [-6, -8, 26, 8],
        },
        "robots": [
            {"id": "a", "source": [-3, 0], "destination": [23, 0]},
            {"id": "b", "source": [24, 0], "destination": [-4, 0]},
        ],
        "robot_radius": 0.35,
        "clearance": 0.1,
        "turning_radius": 0.6,
    }


def test_two_robots_pass_each_other_in_a_lane_wide_enough_for_two():
    # A lane 2 wide: two robots of radius 0.35 with clearance 0.1 fit side by side
    # (1.5), so they pass each other in it instead of one holding until the other is
    # through (passing lanes), and neither goes round the racks.
    req = _lane(2.0)
    body = _plan(req)
    p = _props(body)
    assert p["a"]["status"] == p["b"]["status"] == "planned"
    assert p["a"]["length"] < 26.0 + 2.0 and p["b"]["length"] < 28.0 + 2.0
    for k, through in (("a", 24.0), ("b", 23.0)):
        for w in p[k]["waits"]:
            # No hold short of the lane until the other is out of it.
            assert not (w["at"] < 3.0 and w["distance"] >= through - 3.0), (k, w)
    rng = np.random.default_rng(5)
    for _ in range(5):
        run = simulate(req, body, rng)
        assert run.finished and run.closest >= _sep(req) - 1e-6


def test_two_robots_swapping_ends_of_a_single_lane_aisle():
    # Racks above and below a lane 1.4 wide (two robots side by side need 1.5); room
    # round the racks.  The lane is shared in time: one robot drives through while the
    # other holds short of it, and only its last stretch bends round the holder (b's
    # destination lies next to a's source).
    req = _lane(1.4)
    body = _plan(req)
    p = _props(body)
    assert p["a"]["status"] == p["b"]["status"] == "planned"
    straight = {"a": 26.0, "b": 28.0}
    # Neither takes the long way round the racks (about 12 longer).
    assert all(p[k]["length"] < straight[k] + 2.0 for k in "ab")
    # One of them holds short of the lane (it starts 3 or 4 in) until the other is out
    # of it; any other wait is a short one at the lane's far end.
    through = {"a": 23.0, "b": 24.0}
    start = {"a": 3.0, "b": 4.0}
    held = [
        (k, w)
        for k in "ab"
        for w in p[k]["waits"]
        if w["at"] < start[k] - 0.8 and w["distance"] >= through[w["robot_id"]]
    ]
    assert len(held) == 1
    holder, w = held[0]
    assert w["robot_id"] == ("b" if holder == "a" else "a")
    assert sum(len(p[k]["waits"]) for k in "ab") <= 3
    rng = np.random.default_rng(5)
    for _ in range(5):
        run = simulate(req, body, rng)
        assert run.finished and run.closest >= _sep(req) - 1e-6


def test_every_robot_that_plans_alone_is_planned_on_the_aisles():
    req = aisles(20, 24, seed=0).request
    body = _plan(req)
    assert body["summary"]["planned"] == 24
    assert all(f["properties"]["wave"] is None for f in body["features"])


def test_timed_is_deterministic():
    req = {**random_pairs(9, 10, seed=4).request, "strategy": "timed"}
    a, b = nipath.plan_json(req), nipath.plan_json(req)
    for x in (a, b):
        x["summary"].pop("timings_ms")
    assert a == b


FLOORS = st.one_of(
    st.builds(
        lambda seed, n, r: random_pairs(9, n, seed=seed, robot_radius=r).request,
        st.integers(0, 10_000),
        st.integers(4, 14),
        st.sampled_from([0.3, 0.5, 0.8]),
    ),
    st.builds(
        lambda seed, n: aisles(8, n, seed=seed).request, st.integers(0, 10_000), st.integers(4, 14)
    ),
)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(req=FLOORS, seed=st.integers(0, 2**32 - 1))
def test_random_executions_of_timed_plans_keep_the_separation(req, seed):
    body = _plan(req)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        run = simulate(req, body, rng)
        assert run.finished, "the waits deadlocked an execution"
        assert run.closest >= _sep(req) - 1e-3, (run.closest, run.pair)
    # discarded robots say what closed their way
    for f in body["features"]:
        p = f["properties"]
        if p["status"] != "planned" and p["reason"] == "no_path":
            for b in p["blocked_by"]:
                assert b["as"] in {"parked", "source", "corridor", "path"}
                assert all(math.isfinite(v) for v in b["at"])


def _hall():
    """examples/hall.json with its map read from examples/hall.svg."""
    import json
    from pathlib import Path

    from nipath.cli import _read_map

    root = Path(__file__).resolve().parents[2]
    req = json.loads((root / "examples" / "hall.json").read_text())
    req["map"] = _read_map(str(root / "examples" / "hall.svg"))
    return req


def test_the_hall_example_plans_every_robot_certified():
    import orjson

    req = _hall()
    body = _plan(req)
    orjson.dumps(body)  # every value is plain JSON (no numpy scalars)
    planned = [f for f in body["features"] if f["properties"]["status"] == "planned"]
    # Every robot of the hall plans alone, and every one is planned (issue 26).
    assert len(planned) == len(req["robots"]) == 20
    for f in body["features"]:
        p = f["properties"]
        if p["status"] != "planned" and p["reason"] == "no_path":
            assert p["blocked_by"], f["id"]
    rng = np.random.default_rng(11)
    for _ in range(3):
        run = simulate(req, body, rng)
        assert run.finished and run.closest >= _sep(req) - 1e-3


def test_the_lower_bound_is_the_longest_trip_alone_and_no_schedule_beats_it():
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [10, -10], "destination": [10, 6]},
        ],
        "robot_radius": 0.5,
        "motion": {"max_speed": 1.0, "max_accel": 1.0},
    }
    for strategy in ("timed", "lanes", "thesis"):
        body = nipath.plan_json({**req, "strategy": strategy, "waves": True})
        s = body["summary"]
        # a: 20 m at 1 m/s with 1 m/s^2 (1 s up, 19 s cruise, 1 s down) = 21 s
        assert s["makespan_lower_bound_s"] == pytest.approx(21.0)
        assert s["makespan_s"] >= s["makespan_lower_bound_s"] - 1e-9


def test_the_table_and_the_picture_say_what_closed_a_robots_way():
    from nipath.cli import robot_table

    req = closed_corridor()  # one of the two must stay home
    body = nipath.plan_json(req)
    blocked = [f for f in body["features"] if f["properties"]["blocked_by"]]
    assert body["summary"]["planned"] == 1
    assert blocked
    first = blocked[0]["properties"]["blocked_by"][0]
    table = robot_table(body)
    assert f"blocked by {first['robot_id']}" in table
    picture = nipath.render_svg(req, body)
    assert f"blocked by {first['robot_id']}" in picture


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(3, 12), radius=st.sampled_from([0.0, 0.3]))
def test_the_timed_first_pass_is_the_plan_alone(seed, n, radius):
    """What the lower bound and alone_s reuse: the same paths as plan_alone."""
    from nipath.planner import plan
    from nipath.problem import make_problem
    from nipath.strategies.timed import plan_alone

    req = {**random_pairs(9, n, seed=seed, robot_radius=radius).request, "strategy": "timed"}
    problem = make_problem(req)
    first = plan(problem).alone
    assert first is not None
    for a, b in zip(first, plan_alone(problem), strict=True):
        assert (a.pieces is None) == (b.pieces is None)
        if a.pieces is not None:
            assert [p.points.tolist() for p in a.pieces] == [p.points.tolist() for p in b.pieces]


def test_passing_lanes_bring_a_random_floor_home_within_the_target():
    # random_pairs(50, 50, seed=0): the longest trip met others head-on along long
    # stretches and held there (1.26 times the lower bound); passing lanes beside those
    # stretches bring it to the target, every robot planned and certified.
    from nipath.makespan import MOTION

    req = {**random_pairs(50, 50, seed=0).request, "motion": MOTION}
    body = _plan(req)
    s = body["summary"]
    assert s["planned"] == 50
    assert s["makespan_s"] <= 1.2 * s["makespan_lower_bound_s"]
    run = simulate(req, body, np.random.default_rng(5))
    assert run.finished and run.closest >= _sep(req) - 1e-3


def test_passing_lanes_cut_the_halls_makespan():
    req = _hall()
    s = _plan(req)["summary"]
    assert s["planned"] == 20
    # Without lanes it was 4.43 times the lower bound (3.87 with lanes after the
    # ordering only, and beside whole stretches).
    assert s["makespan_s"] <= 3.5 * s["makespan_lower_bound_s"]


def test_head_on_meetings_are_found_and_same_way_ones_are_not():
    import shapely

    from nipath.schedule import Meetings, TimedWait
    from nipath.strategies.timed import _head_on

    lines = {
        0: shapely.LineString([(0, 0), (20, 0)]),
        1: shapely.LineString([(18, 0.2), (2, 0.2)]),  # head-on along 16 m
        2: shapely.LineString([(3, -0.2), (17, -0.2)]),  # the same way as 0
    }
    lengths = {k: float(v.length) for k, v in lines.items()}
    waits = {1: [TimedWait(0.0, 0, 20.0)], 2: [TimedWait(0.0, 0, 20.0)]}
    found = _head_on([0, 1, 2], waits, lines, lengths, Meetings(1.0), 1.0, set())
    assert {(x, y) for x, y, _, _ in found} == {(0, 1), (1, 0)}
    # The longest stretch first, and never a committed robot moved.
    assert found[0][3] - found[0][2] >= found[-1][3] - found[-1][2]
    fixed = _head_on([0, 1, 2], waits, lines, lengths, Meetings(1.0), 1.0, {1})
    assert [(x, y) for x, y, _, _ in fixed] == [(0, 1)]
