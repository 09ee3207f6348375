"""The time certifier: every promise of the waits, broken just past and just inside the
tolerance.

Two robots cross: A drives east along y = 0 from (0, 0) to (20, 0), B north along
x = 10 from (10, -10) to (10, 10); robot radius 0.5 and no clearance, a separation of
1.  A holds at ``a = 8.5`` (its centre 1.5 from B's line) until B has passed the
crossing: B is 1 from A's line at arc length 11.  So ``distance = 11`` is exactly
enough; less by twice the tolerance lets A meet B, less by half of it does not.
"""

from __future__ import annotations

import copy

import pytest

from nipath import load_problem, verify


def _request(**extra):
    return {
        "map": {"obstacles": [], "bounds": [-5, -15, 25, 15]},
        "robots": [
            {"id": "A", "source": [0, 0], "destination": [20, 0]},
            {"id": "B", "source": [10, -10], "destination": [10, 10]},
            {"id": "C", "source": [0, 12], "destination": [20, 12]},
        ],
        "robot_radius": 0.5,
        **extra,
    }


def _feature(rid, a, b, waits=()):
    length = ((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5
    return {
        "type": "Feature",
        "id": rid,
        "geometry": None,
        "properties": {
            "robot_id": rid,
            "status": "planned",
            "segments": [{"type": "line", "points": [list(a), list(b)]}],
            "length": length,
            "min_turn_radius": None,
            "waits": list(waits),
        },
    }


def _plan(a_waits=({"at": 8.5, "robot_id": "B", "distance": 11.0},), b_waits=()):
    return {
        "type": "FeatureCollection",
        "features": [
            _feature("A", (0, 0), (20, 0), a_waits),
            _feature("B", (10, -10), (10, 10), b_waits),
            _feature("C", (0, 12), (20, 12)),
        ],
    }


@pytest.fixture(scope="module")
def problem():
    return load_problem(_request())


@pytest.fixture(scope="module")
def tol(problem):
    return problem.tolerance.separation


def kinds(problem, plan):
    return sorted({v.kind for v in verify(problem, plan).violations})


def test_the_exact_wait_certifies(problem):
    assert kinds(problem, _plan()) == []


def test_without_the_wait_the_crossing_is_rejected(problem):
    assert kinds(problem, _plan(a_waits=())) == ["crossing"]


def test_a_distance_short_by_twice_the_tolerance_is_rejected(problem, tol):
    w = {"at": 8.5, "robot_id": "B", "distance": 11.0 - 2 * tol}
    assert kinds(problem, _plan(a_waits=(w,))) == ["time_collision"]


def test_a_distance_short_by_half_the_tolerance_passes(problem, tol):
    w = {"at": 8.5, "robot_id": "B", "distance": 11.0 - 0.5 * tol}
    assert kinds(problem, _plan(a_waits=(w,))) == []


def test_a_distance_before_the_conflict_is_rejected(problem):
    # B at 5 is far from the crossing, but A may then drive on while B crosses.
    w = {"at": 8.5, "robot_id": "B", "distance": 5.0}
    assert kinds(problem, _plan(a_waits=(w,))) == ["time_collision"]


def test_a_hold_point_inside_the_conflict_is_rejected(problem, tol):
    # Held at 9 + 2 tol, A's centre is nearer than 1 to B's line while B passes.
    w = {"at": 9.0 + 2 * tol, "robot_id": "B", "distance": 11.0}
    assert kinds(problem, _plan(a_waits=(w,))) == ["time_collision"]


def test_a_hold_point_just_outside_the_conflict_passes(problem, tol):
    w = {"at": 9.0 - 0.5 * tol, "robot_id": "B", "distance": 11.0}
    assert kinds(problem, _plan(a_waits=(w,))) == []


def test_a_wait_on_the_wrong_robot_is_rejected(problem):
    w = {"at": 8.5, "robot_id": "C", "distance": 20.0}
    assert kinds(problem, _plan(a_waits=(w,))) == ["crossing"]


def test_the_wait_the_other_way_round_certifies_too(problem):
    # B holds before the crossing until A has passed it.
    w = {"at": 8.5, "robot_id": "A", "distance": 11.0}
    assert kinds(problem, _plan(a_waits=(), b_waits=(w,))) == []


def test_a_transitive_order_certifies(problem):
    # A waits for C's arrival, C waits for B's arrival: B has crossed before A starts.
    plan = _plan(a_waits=({"at": 0.0, "robot_id": "C", "distance": 20.0},))
    plan["features"][2]["properties"]["waits"] = [{"at": 0.0, "robot_id": "B", "distance": 20.0}]
    assert kinds(problem, plan) == []
    # and breaking the middle link breaks the order
    plan["features"][2]["properties"]["waits"] = []
    assert kinds(problem, plan) == ["crossing"]


def test_a_cycle_of_waits_is_a_deadlock(problem):
    a = {"at": 8.5, "robot_id": "B", "distance": 11.0}
    b = {"at": 8.5, "robot_id": "A", "distance": 11.0}
    assert "deadlock" in kinds(problem, _plan(a_waits=(a,), b_waits=(b,)))


def test_a_cycle_through_three_robots_is_a_deadlock(problem):
    plan = _plan(a_waits=({"at": 0.0, "robot_id": "C", "distance": 20.0},))
    plan["features"][2]["properties"]["waits"] = [{"at": 0.0, "robot_id": "B", "distance": 20.0}]
    plan["features"][1]["properties"]["waits"] = [{"at": 0.0, "robot_id": "A", "distance": 20.0}]
    assert "deadlock" in kinds(problem, plan)


def test_waiting_at_the_start_for_a_robot_whose_path_covers_the_source_is_rejected():
    # B drives through A's source: A waiting there (a = 0) for B's arrival is hit.
    req = _request()
    req["robots"][1] = {"id": "B", "source": [0, -10], "destination": [0, 10]}
    problem = load_problem(req)
    plan = _plan(a_waits=({"at": 0.0, "robot_id": "B", "distance": 20.0},))
    plan["features"][1] = _feature("B", (0, -10), (0, 10))
    assert kinds(problem, plan) == ["time_collision"]


def test_a_robot_parked_on_a_later_path_is_rejected():
    # B parks at (10, 0), on A's way: no wait of A for B can help (B stays there).
    req = _request()
    req["robots"][1] = {"id": "B", "source": [10, -10], "destination": [10, 0]}
    problem = load_problem(req)
    plan = _plan(a_waits=({"at": 0.0, "robot_id": "B", "distance": 10.0},))
    plan["features"][1] = _feature("B", (10, -10), (10, 0))
    assert kinds(problem, plan) == ["time_collision"]


@pytest.mark.parametrize(
    ("wait", "words"),
    [
        ({"at": 8.5, "robot_id": "A", "distance": 11.0}, "itself"),
        ({"at": 8.5, "robot_id": "nobody", "distance": 11.0}, "unknown"),
        ({"at": float("nan"), "robot_id": "B", "distance": 11.0}, "finite"),
        ({"at": 8.5, "robot_id": "B", "distance": float("inf")}, "finite"),
        ({"at": -1.0, "robot_id": "B", "distance": 11.0}, "outside"),
        ({"at": 20.0, "robot_id": "B", "distance": 11.0}, "outside"),
        ({"at": 8.5, "robot_id": "B", "distance": 0.0}, "outside"),
        ({"at": 8.5, "robot_id": "B", "distance": 20.5}, "outside"),
        ({"at": 8.5, "robot_id": "B"}, "must be"),
        ({"at": True, "robot_id": "B", "distance": 11.0}, "numbers"),
    ],
)
def test_malformed_waits_are_rejected(problem, wait, words):
    verdict = verify(problem, _plan(a_waits=(wait,)))
    found = [v for v in verdict.violations if v.kind == "wait"]
    assert found and words in found[0].detail and found[0].robot_id == "A"


def test_a_wait_on_a_discarded_robot_is_rejected(problem):
    plan = _plan()
    plan["features"][1]["properties"].update(status="discarded", segments=None)
    found = [v for v in verify(problem, plan).violations if v.kind == "wait"]
    assert found and "not planned" in found[0].detail


def test_the_verdict_does_not_depend_on_wave(problem):
    plan = _plan()
    for f, w in zip(plan["features"], (2, 1, 7), strict=True):
        f["properties"]["wave"] = w
    assert kinds(problem, plan) == []
    bad = copy.deepcopy(plan)
    bad["features"][0]["properties"]["waits"] = []
    assert kinds(problem, bad) == ["crossing"]


@pytest.mark.parametrize(("offset", "ok"), [(-2.0, False), (0.5, True)])
def test_a_discarded_robot_standing_at_its_source_keeps_the_separation(tol, offset, ok):
    # C is discarded and stands at its source, 1 + offset * tol above A's line.
    req = _request()
    req["robots"][2] = {"id": "C", "source": [15, 1 + offset * tol], "destination": [15, 12]}
    problem = load_problem(req)
    plan = _plan()
    plan["features"][2]["properties"].update(status="discarded", segments=None, waits=[])
    assert kinds(problem, plan) == ([] if ok else ["standing"])


@pytest.mark.parametrize(("offset", "ok"), [(-2.0, False), (0.5, True)])
def test_a_robot_waiting_at_its_source_keeps_the_separation(tol, offset, ok):
    # C waits at its source, 1 + offset * tol above A's line, until A has arrived.
    req = _request()
    req["robots"][2] = {"id": "C", "source": [15, 1 + offset * tol], "destination": [15, 12]}
    problem = load_problem(req)
    plan = _plan()
    plan["features"][2] = _feature(
        "C", (15, 1 + offset * tol), (15, 12), [{"at": 0.0, "robot_id": "A", "distance": 20.0}]
    )
    assert kinds(problem, plan) == ([] if ok else ["time_collision"])


@pytest.mark.parametrize(("offset", "ok"), [(-2.0, False), (0.5, True)])
def test_a_robot_parked_at_its_destination_keeps_the_separation(tol, offset, ok):
    # C parks 1 + offset * tol above A's line before A starts.
    req = _request()
    req["robots"][2] = {"id": "C", "source": [15, 12], "destination": [15, 1 + offset * tol]}
    problem = load_problem(req)
    c_len = 11 - offset * tol
    plan = _plan(a_waits=({"at": 8.5, "robot_id": "B", "distance": 11.0},
                          {"at": 0.0, "robot_id": "C", "distance": c_len}))  # fmt: skip
    plan["features"][2] = _feature("C", (15, 12), (15, 1 + offset * tol))
    assert kinds(problem, plan) == ([] if ok else ["time_collision"])


def test_a_fleet_wait_for_arrival_measured_a_hair_longer_is_arrival():
    # The planner measured d's arc 4e-15 longer than the verifier's quadrature does; a
    # committed robot waiting for d to arrive (its planner length) must count it as
    # arrived at the verifier's length, or no execution meets the wait: a false deadlock
    # (it failed a fleet of 300 committed robots).
    from nipath.coordination import Wait, incomplete
    from nipath.verify import _fleet_waits

    lengths = {0: 8.0, 1: 10.062963721402127}
    got = _fleet_waits([(0.0, "d", 10.06296372140213)], {"d": 1}, lengths, 1e-8)
    assert got == [Wait(0.0, 1, lengths[1])]
    assert incomplete({0: got}, lengths) == {}
    # Beyond the slack it is kept as given: no execution meets it.
    far = _fleet_waits([(0.0, "d", 10.1)], {"d": 1}, lengths, 1e-8)
    assert far == [Wait(0.0, 1, 10.1)] and incomplete({0: far}, lengths) == {0: 0.0}
