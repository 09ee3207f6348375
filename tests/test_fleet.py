"""Dispatch in motion: new robots planned among committed (driving) and parked robots.

Every plan is certified by the verifier against everything on the floor, and random
executions of the committed and new robots together (tests/execution.py) keep the
separation; ``advance`` turns a plan and a time into the next request's fleet.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nipath
from nipath.chaining import advance
from nipath.scenarios import aisles
from tests.execution import simulate

MOTION = {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.5, "max_lateral_accel": 0.5}
LINE = {"type": "line", "points": [[10.0, 0.5], [10.0, 9.5]]}


def _floor(**extra):
    return {
        "map": {"obstacles": [], "bounds": [0, 0, 20, 10]},
        "strategy": "timed",
        "robot_radius": 0.3,
        **extra,
    }


def _sep(req):
    return 2 * float(req.get("robot_radius", 0.0)) + float(req.get("clearance", 0.0))


def _executions_keep_apart(req, body, runs=6, seed=0):
    rng = np.random.default_rng(seed)
    sep = _sep(req)
    for _ in range(runs):
        run = simulate(req, body, rng)
        assert run.finished, "an execution that honours the waits got stuck"
        assert run.closest >= sep - 0.02 * max(sep, 1.0), (run.closest, run.pair)


def test_a_new_robot_waits_for_a_committed_robot_crossing_its_way():
    req = _floor(
        robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 2.0, "waits": []}],
    )
    body = nipath.plan_json(req)
    assert body["summary"]["verified"], body["summary"]["violations"]
    a, c = body["features"]
    assert a["properties"]["status"] == "planned" and c["properties"]["status"] == "committed"
    # The committed robot comes back from where it is now, and never waits.
    assert c["properties"]["segments"][0]["points"][0] == [10.0, 2.5]
    assert c["properties"]["offset"] == 2.0 and c["properties"]["waits"] == []
    assert [w["robot_id"] for w in a["properties"]["waits"]] == ["c"]
    _executions_keep_apart(req, body)


def test_removing_the_wait_on_a_committed_robot_is_caught():
    req = _floor(
        robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 2.0, "waits": []}],
    )
    body = nipath.plan_json(req)
    bad = copy.deepcopy(body)
    bad["features"][0]["properties"]["waits"] = []
    kinds = {v.kind for v in nipath.verify(req, bad).violations}
    assert "crossing" in kinds or "time_collision" in kinds
    # Waiting only until the committed robot is half way through the crossing.
    short = copy.deepcopy(body)
    w = short["features"][0]["properties"]["waits"][0]
    w["distance"] = 2.5  # c at y = 5.0, on a's line
    assert not nipath.verify(req, short).ok
    # A wait naming a parked robot is malformed.
    req_p = {**req, "parked": [{"id": "p", "position": [15, 8]}]}
    body_p = nipath.plan_json(req_p)
    assert body_p["summary"]["verified"]
    wrong = copy.deepcopy(body_p)
    wrong["features"][0]["properties"]["waits"][0]["robot_id"] = "p"
    assert "wait" in {v.kind for v in nipath.verify(req_p, wrong).violations}


def test_a_parked_robot_in_the_way_is_driven_round_and_certified():
    req = _floor(
        robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}],
        parked=[{"id": "p", "position": [10, 5]}],
    )
    body = nipath.plan_json(req)
    assert body["summary"]["verified"], body["summary"]["violations"]
    a, p = body["features"]
    assert a["properties"]["status"] == "planned"
    assert p["properties"]["status"] == "parked" and p["geometry"]["coordinates"] == [10.0, 5.0]
    assert a["properties"]["length"] > 18.0  # round it, not through it
    # The straight line through the parked robot is rejected.
    straight = copy.deepcopy(body)
    straight["features"][0]["properties"]["segments"] = [
        {"type": "line", "points": [[1, 5], [19, 5]]}
    ]
    straight["features"][0]["properties"]["length"] = 18.0
    assert "standing" in {v.kind for v in nipath.verify(req, straight).violations}
    _executions_keep_apart(req, body)


def test_a_committed_robots_spot_on_a_new_way_is_driven_round_not_a_discard():
    # c parks at (10, 5), on a's straight way, for good: a goes round the spot.  (The
    # graph's square round the spot is as wide as the planner's reach, not only the
    # separation: a path hugging a narrower one still counted as passing it.)
    req = _floor(
        robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}],
        committed=[
            {"id": "c", "segments": [{"type": "line", "points": [[10.0, 0.5], [10.0, 5.0]]}],
             "distance": 1.0, "waits": []}
        ],
    )  # fmt: skip
    body = nipath.plan_json(req)
    assert body["summary"]["verified"], body["summary"]["violations"]
    a = body["features"][0]["properties"]
    assert a["status"] == "planned", a["blocked_by"]
    assert 18.0 < a["length"] < 19.0  # a small bend round the spot
    _executions_keep_apart(req, body)


def test_a_new_robot_whose_source_is_on_a_committed_path_is_discarded_blocked_by_it():
    req = _floor(
        robots=[{"id": "a", "source": [10, 7], "destination": [19, 5]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 0.0, "waits": []}],
    )
    body = nipath.plan_json(req)
    a = body["features"][0]["properties"]
    assert a["status"] == "discarded"
    assert [b["robot_id"] for b in a["blocked_by"]] == ["c"]
    # The floor is not safe as it stands: c, waiting for no one, drives into a.
    assert body["summary"]["verified"] is False
    (v,) = body["summary"]["violations"]
    assert v["robot_id"] == "c" and v["kind"] == "standing" and "'a'" in v["detail"]


@pytest.mark.parametrize(("spot", "safe"), [([10, 7], False), ([10.7, 7], True)])
def test_a_parked_robot_on_a_committed_path_makes_the_floor_unsafe(spot, safe):
    # Separation 0.6: at 0.7 from the committed line the parked robot is clear of it.
    req = _floor(
        robots=[{"id": "a", "source": [1, 1], "destination": [4, 1]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 0.0, "waits": []}],
        parked=[{"id": "p", "position": spot}],
    )
    body = nipath.plan_json(req)
    assert body["summary"]["verified"] is safe
    if not safe:
        assert [(v["robot_id"], v["kind"]) for v in body["summary"]["violations"]] == [
            ("c", "standing")
        ]


def test_a_committed_robot_waits_only_for_committed_ones_and_keeps_its_waits():
    seg_d = {"type": "line", "points": [[1.0, 5.0], [19.0, 5.0]]}
    req = _floor(
        robots=[{"id": "a", "source": [3, 9], "destination": [17, 9]}],
        committed=[
            {"id": "c", "segments": [LINE], "distance": 1.0, "waits": []},
            # d holds short of c's line until c (from its given start) is past y = 6.
            {"id": "d", "segments": [seg_d], "distance": 2.0,
             "waits": [{"at": 8.0, "robot_id": "c", "distance": 6.5}]},
        ],
    )  # fmt: skip
    body = nipath.plan_json(req)
    assert body["summary"]["verified"], body["summary"]["violations"]
    d = body["features"][2]["properties"]
    # Rebased: d is 2 along, c is 1 along its given path.
    assert d["waits"] == [{"at": 6.0, "robot_id": "c", "distance": 5.5}]
    _executions_keep_apart(req, body)
    # A committed wait on a new robot, or on a parked one, is refused.
    for other in ("a", "p"):
        bad = copy.deepcopy(req)
        bad["parked"] = [{"id": "p", "position": [3, 1]}]
        bad["committed"][1]["waits"][0]["robot_id"] = other
        with pytest.raises(nipath.InputError, match="committed robots wait only for each other"):
            nipath.plan_json(bad)


@pytest.mark.parametrize(
    ("change", "where"),
    [
        ({"committed": [{"id": "a", "segments": [LINE], "distance": 0}]}, "committed[0].id"),
        ({"parked": [{"id": "a", "position": [5, 5]}]}, "parked[0].id"),
        ({"strategy": "lanes", "parked": [{"id": "p", "position": [5, 5]}]}, "parked"),
        ({"committed": [{"id": "c", "segments": [LINE], "distance": 9}]}, "committed[0].distance"),
        ({"committed": [{"id": "c", "segments": [LINE], "distance": 12}]}, "committed[0].distance"),
        ({"committed": [{"id": "c", "segments": [], "distance": 0}]}, "committed[0].segments"),
        (
            {"committed": [{"id": "c", "distance": 0, "segments": [
                LINE, {"type": "line", "points": [[11, 9.5], [12, 9.5]]}]}]},
            "committed[0].segments[1]",
        ),
        ({"parked": [{"id": "p", "position": [1.2, 5]}]}, "parked[0].position"),
        ({"parked": [{"id": "p", "position": [30, 5]}]}, "parked[0].position"),
        ({"parked": [{"id": "p", "position": [5, 5], "x": 1}]}, "parked[0].x"),
    ],
)  # fmt: skip
def test_bad_fleets_are_refused_with_their_location(change, where):
    req = _floor(robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}], **change)
    with pytest.raises(nipath.InputError) as err:
        nipath.make_problem(req)
    assert err.value.location == where


def _dispatch_chain(seed, steps=3, first=6, batch=3, racks=16):
    """Plan a batch, advance, give idle robots new shelf faces, plan again; yield each."""
    rng = np.random.default_rng(seed)
    floor = aisles(racks, first + 4 * batch, seed=seed)
    base = {k: v for k, v in floor.request.items() if k != "robots"}
    spots = [r["destination"] for r in floor.request["robots"]]
    req = {**base, "strategy": "timed", "motion": MOTION,
           "robots": floor.request["robots"][:first]}  # fmt: skip
    body = nipath.plan_json(req)
    yield req, body
    free = spots[first:]
    for _ in range(steps):
        t = float(rng.uniform(5.0, 40.0))
        state = advance(req, body, t)
        if not state["parked"]:
            # Nobody idle yet: a little after the first arrival.
            t = min(
                f["properties"]["start_s"] + f["properties"]["duration_s"]
                for f in body["features"]
                if f["properties"]["status"] in ("planned", "committed")
            ) + float(rng.uniform(0.1, 5.0))
            state = advance(req, body, t)
        taken = {tuple(p["position"]) for p in state["parked"]}
        taken |= {tuple(c["segments"][-1]["points"][-1]) for c in state["committed"]}
        free = [s for s in free if tuple(s) not in taken]
        idle = state["parked"][:batch]
        robots = [{"id": p["id"], "source": p["position"], "destination": free.pop()} for p in idle]
        req = {**base, "strategy": "timed", "motion": MOTION, "robots": robots,
               "committed": state["committed"], "parked": state["parked"][batch:]}  # fmt: skip
        body = nipath.plan_json(req)
        yield req, body


@pytest.mark.parametrize("seed", [1, 2])
def test_a_chain_of_plans_on_a_warehouse_floor_is_certified_and_executes_apart(seed):
    planned_new = 0
    for k, (req, body) in enumerate(_dispatch_chain(seed)):
        s = body["summary"]
        assert s["verified"], s["violations"]
        if k:
            assert s["committed"] == len(req["committed"]) and s["parked"] == len(req["parked"])
            planned_new += s["planned"]
        _executions_keep_apart(req, body, runs=3, seed=seed + k)
    assert planned_new >= 3  # not a chain of discarded robots


def test_advance_parks_the_arrived_and_the_discarded_and_drops_satisfied_waits():
    req = _floor(
        motion=MOTION,
        robots=[
            {"id": "a", "source": [1, 5], "destination": [19, 5]},
            {"id": "b", "source": [10, 1], "destination": [10, 9]},
        ],
    )
    body = nipath.plan_json(req)
    assert body["summary"]["verified"]
    waiter = next(f for f in body["features"] if f["properties"]["waits"])["properties"]
    other = waiter["waits"][0]["robot_id"]
    # At 0 everyone is at the start, with every wait still ahead.
    start = advance(req, body, 0.0)
    assert {c["id"]: c["distance"] for c in start["committed"]} == {"a": 0.0, "b": 0.0}
    assert next(c for c in start["committed"] if c["waits"])["waits"] == waiter["waits"]
    # When the waited-for robot has arrived, it is parked and the wait is gone.
    done_other = next(f for f in body["features"] if f["properties"]["robot_id"] == other)
    t = done_other["properties"]["start_s"] + done_other["properties"]["duration_s"] + 1e-3
    later = advance(req, body, t)
    assert [p["id"] for p in later["parked"]] == [other]
    assert all(not c["waits"] for c in later["committed"])
    # Everyone home.
    end = advance(req, body, body["summary"]["makespan_s"] + 1.0)
    assert end["committed"] == [] and sorted(p["id"] for p in end["parked"]) == ["a", "b"]
    with pytest.raises(nipath.InputError, match="motion"):
        advance({k: v for k, v in req.items() if k != "motion"}, body, 1.0)
    with pytest.raises(nipath.InputError):
        advance(req, body, -1.0)


def test_a_discarded_robot_is_parked_at_its_source():
    req = _floor(
        motion=MOTION,
        robots=[{"id": "a", "source": [10, 7], "destination": [19, 5]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 0.0, "waits": []}],
    )
    body = nipath.plan_json(req)
    state = advance(req, body, 1.0)
    assert {"id": "a", "position": [10, 7]} in state["parked"]
    assert [c["id"] for c in state["committed"]] == ["c"]


def test_advance_at_the_nominal_time_matches_the_committed_timing():
    """A chain step's committed robots are where the earlier plan's times put them."""
    req = _floor(motion=MOTION, robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}])
    body = nipath.plan_json(req)
    t = 4.0
    state = advance(req, body, t)
    (c,) = state["committed"]
    # 0.5 m/s^2 to 1.5 m/s takes 3 s and 2.25 m; then 1 s at 1.5 m/s.
    assert c["distance"] == pytest.approx(3.75, abs=1e-6)
    assert c["speed"] == pytest.approx(1.5, abs=1e-3)
    nxt = {**req, "robots": [{"id": "n", "source": [5, 1], "destination": [5, 9]}], **state}
    out = nipath.plan_json(nxt)
    # The committed robot's remaining time: what is left of its first plan.
    rest = out["features"][1]["properties"]["duration_s"]
    first = body["features"][0]["properties"]["duration_s"]
    assert rest == pytest.approx(first - t, abs=1e-3)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000))
def test_random_dispatch_chains_are_certified_and_execute_apart(seed):
    for k, (req, body) in enumerate(_dispatch_chain(seed, steps=2, first=5, batch=2, racks=8)):
        assert body["summary"]["verified"], body["summary"]["violations"]
        _executions_keep_apart(req, body, runs=2, seed=seed + k)


def test_vda5050_orders_go_to_the_new_robots_and_release_on_committed_progress():
    req = _floor(
        robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 2.0, "waits": []}],
        parked=[{"id": "p", "position": [15, 8]}],
        vda5050={"timestamp": "2026-01-01T00:00:00Z"},
    )
    body = nipath.plan_json(req)
    out = nipath.to_vda5050(req, body)
    assert [o["robot_id"] for o in out["orders"]] == ["a"] and out["discarded"] == []
    (release,) = out["orders"][0]["releases"]
    wait = body["features"][0]["properties"]["waits"][0]
    # Along the committed robot's own order (its given path), not its rest of path.
    assert release["after"] == {"robot_id": "c", "node_id": None,
                                "distance_m": pytest.approx(wait["distance"] + 2.0)}  # fmt: skip


def test_a_robot_committed_through_two_plans_keeps_its_own_path_and_frame():
    long_way = {"id": "a", "source": [1, 1], "destination": [19, 9]}
    first = _floor(motion=MOTION, robots=[long_way])
    body1 = nipath.plan_json(first)
    own = body1["features"][0]["properties"]["segments"]
    s1 = advance(first, body1, 4.0)
    (c1,) = s1["committed"]
    second = {**first, **s1, "robots": [{"id": "n", "source": [3, 9], "destination": [5, 1]}]}
    body2 = nipath.plan_json(second)
    assert body2["summary"]["verified"]
    s2 = advance(second, body2, 3.0)
    c2 = next(c for c in s2["committed"] if c["id"] == "a")
    # The vehicle's own order: the first plan's path, the distance along it growing.
    assert c1["segments"] == own and c2["segments"] == own
    assert c2["distance"] > c1["distance"]
    # 7 s into the first plan's schedule, to the rounding of the re-timing.
    assert c2["distance"] == pytest.approx(advance(first, body1, 7.0)["committed"][0]["distance"],
                                           abs=1e-3)  # fmt: skip
    third = {**first, **s2, "robots": [{"id": "m", "source": [17, 1], "destination": [15, 9]}]}
    assert nipath.plan_json(third)["summary"]["verified"]


def test_advance_refuses_plans_it_cannot_time():
    req = _floor(motion=MOTION, robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}])
    body = nipath.plan_json(req)
    lanes = {**req, "strategy": "lanes"}
    with pytest.raises(nipath.InputError, match="timed") as err:
        advance(lanes, nipath.plan_json(lanes), 1.0)
    assert err.value.location == "request.strategy"
    untimed = {k: v for k, v in req.items() if k != "motion"}
    with pytest.raises(nipath.InputError, match="no times") as err:
        advance(req, nipath.plan_json(untimed), 1.0)
    assert err.value.location == "response.features[0]"
    broken = copy.deepcopy(body)
    broken["features"][0]["properties"] = None
    with pytest.raises(nipath.InputError):
        advance(req, broken, 1.0)
    assert advance(req, body, 0.0)["committed"][0]["speed"] == 0.0


def test_a_committed_speed_beyond_the_motion_limits_is_refused():
    req = _floor(
        motion=MOTION,
        robots=[{"id": "a", "source": [1, 5], "destination": [19, 5]}],
        committed=[{"id": "c", "segments": [LINE], "distance": 2.0, "waits": [], "speed": 100}],
    )
    with pytest.raises(nipath.InputError, match="max_speed") as err:
        nipath.plan_json(req)
    assert err.value.location == "committed[0].speed"
    req["committed"][0]["speed"] = 1.5
    assert nipath.plan_json(req)["summary"]["verified"]


def test_a_committed_robot_a_hair_from_its_end_comes_back_parked():
    first = _floor(motion=MOTION, robots=[{"id": "a", "source": [1, 1], "destination": [19, 9]}])
    body1 = nipath.plan_json(first)
    s1 = advance(first, body1, 4.0)
    second = {**first, **s1, "robots": [{"id": "n", "source": [3, 9], "destination": [5, 1]}]}
    body2 = nipath.plan_json(second)
    a = next(f["properties"] for f in body2["features"] if f["properties"]["robot_id"] == "a")
    end = a["start_s"] + a["duration_s"]
    for t in (end - 1e-9, end - 1e-5):
        state = advance(second, body2, t)
        # Either still driving short of the slack, or parked: never a state the next
        # request refuses.
        nxt = {**first, **state, "robots": [{"id": "m", "source": [17, 1], "destination": [15, 5]}]}
        assert nipath.plan_json(nxt)["summary"]["verified"]
    assert "a" in {p["id"] for p in advance(second, body2, end - 1e-9)["parked"]}
