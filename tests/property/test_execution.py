"""Certified timed plans survive random executions, and every wait the planner gives
is one the certifier needs or one it could do without.

Wave plans on random floors (random convex obstacles) and warehouse aisles, with
footprints: a randomised execution that honours the waits (random speeds, pauses and
start delays) never brings two robots closer than the separation, less the tolerance
and the simulator's own step, and always brings every planned robot home.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nipath
from nipath.scenarios import aisles, random_pairs
from tests.execution import simulate

FLOORS = st.one_of(
    st.builds(
        lambda seed, n, r: ("random", random_pairs(9, n, seed=seed, robot_radius=r).request),
        st.integers(0, 10_000),
        st.integers(6, 14),
        st.sampled_from([0.3, 0.5, 0.8]),
    ),
    st.builds(
        lambda seed, n: ("aisles", aisles(8, n, seed=seed).request),
        st.integers(0, 10_000),
        st.integers(6, 14),
    ),
)


def _plan(request, strategy):
    req = {**request, "waves": True, "strategy": strategy}
    return req, nipath.plan_json(req)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(floor=FLOORS, strategy=st.sampled_from(["lanes", "thesis"]), seed=st.integers(0, 2**32 - 1))
def test_random_executions_of_certified_wave_plans_keep_the_separation(floor, strategy, seed):
    _kind, request = floor
    req, body = _plan(request, strategy)
    assert body["summary"]["verified"], body["summary"]["violations"]
    sep = 2 * float(req.get("robot_radius", 0.0)) + float(req.get("clearance", 0.0))
    rng = np.random.default_rng(seed)
    for _ in range(3):
        run = simulate(req, body, rng)
        assert run.finished, "the waits deadlocked an execution"
        # the dense polyline is within about 1e-4 of the curves at these sizes
        assert run.closest >= sep - 1e-3, (run.closest, run.pair)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(floor=FLOORS, strategy=st.sampled_from(["lanes", "thesis"]), data=st.data())
def test_removing_a_wait_is_rejected_unless_nothing_depended_on_it(floor, strategy, data):
    _kind, request = floor
    req, body = _plan(request, strategy)
    assert body["summary"]["verified"]
    waiting = [
        (k, j) for k, f in enumerate(body["features"]) for j in range(len(f["properties"]["waits"]))
    ]
    if not waiting:
        return
    k, j = data.draw(st.sampled_from(waiting))
    bad = copy.deepcopy(body)
    bad["features"][k]["properties"]["waits"].pop(j)
    verdict = nipath.verify(req, bad)
    if verdict.ok:
        # Then the wait was not needed: the two whole paths keep apart, or other waits
        # still order the pair (through a third robot).  Random executions agree.
        sep = 2 * float(req.get("robot_radius", 0.0)) + float(req.get("clearance", 0.0))
        rng = np.random.default_rng(len(waiting))
        for _ in range(3):
            run = simulate(req, bad, rng)
            assert run.finished and run.closest >= sep - 1e-3, (run.closest, run.pair)
    else:
        assert {v.kind for v in verdict.violations} <= {"crossing", "time_collision"}


@pytest.mark.parametrize("strategy", ["lanes", "thesis"])
def test_shortening_a_distance_to_the_start_of_the_other_path_is_rejected(strategy):
    request = aisles(20, 24, seed=0).request
    req, body = _plan(request, strategy)
    assert body["summary"]["verified"] and body["summary"]["waves"] > 1
    checked = 0
    for k, f in enumerate(body["features"]):
        for w in f["properties"]["waits"]:
            bad = copy.deepcopy(body)
            # B has barely moved: A may then drive while B is anywhere on its way.  (All
            # of A's waits on B: a staircase of them keeps A behind B step by step, and
            # the step before one shortened would still hold A back.)
            for v in bad["features"][k]["properties"]["waits"]:
                if v["robot_id"] == w["robot_id"]:
                    v["distance"] = 1e-6 * v["distance"]
            other = next(g for g in body["features"] if g["id"] == w["robot_id"])
            a = shapely.LineString(f["geometry"]["coordinates"])
            b = shapely.LineString(other["geometry"]["coordinates"])
            if a.distance(b) < 0.5 * (2 * req["robot_radius"]):
                kinds = {v.kind for v in nipath.verify(req, bad).violations}
                assert "time_collision" in kinds
                checked += 1
            if checked >= 5:
                return
    assert checked > 0


def test_the_simulator_finds_the_meeting_that_a_removed_wait_allowed():
    # Two robots cross; without the wait some random execution brings them together,
    # so a simulator that never looks would fail here.
    req = {
        "map": {"obstacles": [], "bounds": [-5, -15, 25, 15]},
        "robots": [
            {"id": "A", "source": [0, 0], "destination": [20, 0]},
            {"id": "B", "source": [10, -10], "destination": [10, 10]},
        ],
        "robot_radius": 0.5,
    }

    def feature(rid, a, b, waits):
        return {
            "id": rid,
            "properties": {
                "status": "planned",
                "segments": [{"type": "line", "points": [a, b]}],
                "length": 20.0,
                "waits": waits,
            },
        }

    held = {
        "features": [
            feature("A", [0, 0], [20, 0], [{"at": 8.5, "robot_id": "B", "distance": 11.0}]),
            feature("B", [10, -10], [10, 10], []),
        ]
    }
    free = copy.deepcopy(held)
    free["features"][0]["properties"]["waits"] = []
    rng = np.random.default_rng(7)
    held_runs = [simulate(req, held, rng) for _ in range(20)]
    free_runs = [simulate(req, free, rng) for _ in range(20)]
    assert all(r.finished and r.closest >= 1.0 - 1e-6 for r in held_runs)
    assert min(r.closest for r in free_runs) < 1.0


def test_the_simulator_reports_a_cycle_of_waits_as_a_deadlock():
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "A", "source": [0, 0], "destination": [20, 0]},
            {"id": "B", "source": [0, 5], "destination": [20, 5]},
        ],
    }
    feats = []
    for rid, y, other in (("A", 0, "B"), ("B", 5, "A")):
        feats.append(
            {
                "id": rid,
                "properties": {
                    "status": "planned",
                    "segments": [{"type": "line", "points": [[0, y], [20, y]]}],
                    "length": 20.0,
                    "waits": [{"at": 5.0, "robot_id": other, "distance": 10.0}],
                },
            }
        )
    run = simulate(req, {"features": feats}, np.random.default_rng(0))
    assert not run.finished
