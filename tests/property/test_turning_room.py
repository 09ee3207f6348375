"""A robot whose endpoint lies right next to an obstacle, with a turning radius large
against it, plans on an open floor under lanes: when every route turns too sharply at
the corners next to an endpoint, the robot is offered waypoints in free space round
its endpoints (two rings, 8 directions, 2 R and 4 R out), for a wide loop.

The thesis strategy, kept as the thesis has it, still discards such robots
(``turning_radius_unmet``).  Cases found by a stress run (``tests/data``)."""

import json
import math
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

import nipath

CASES = json.loads((Path(__file__).parent.parent / "data" / "turning_room.json").read_text())


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_found_cases_plan_under_lanes(case):
    out = nipath.plan_json(case["request"])
    assert out["summary"]["verified"]
    props = out["features"][0]["properties"]
    assert props["status"] == "planned", props
    assert props["min_turn_radius"] >= case["request"]["turning_radius"] * (1 - 1e-9)


def test_the_thesis_strategy_keeps_the_thesis_graph():
    # Waypoints are a lanes addition: the thesis strategy still fails the first case.
    req = dict(CASES[0]["request"], strategy="thesis")
    props = nipath.plan_json(req)["features"][0]["properties"]
    assert (props["status"], props["reason"]) == ("discarded", "turning_radius_unmet")


@st.composite
def tight_endpoint(draw):
    """One convex obstacle, one endpoint within 0.3 R of it (grown), room all round."""
    n = draw(st.integers(3, 7))
    size = draw(st.floats(0.3, 2.0))
    rot = draw(st.floats(0, 2 * math.pi))
    pts = [
        (size * math.cos(rot + 2 * math.pi * k / n), size * math.sin(rot + 2 * math.pi * k / n))
        for k in range(n)
    ]
    poly = Polygon(pts)
    turn = draw(st.floats(1.5, 3.0))
    radius = draw(st.sampled_from([0.0, 0.3, 1.0]))
    grown = poly.buffer(radius, join_style="mitre", mitre_limit=10)
    half = 12 * turn + 2 * size + 4 * radius

    def near(angle, gap):
        # The point at ``gap`` beyond the grown obstacle in direction ``angle``.
        far = Point(half * math.cos(angle), half * math.sin(angle))
        edge = grown.exterior.intersection(
            Polygon([(0, 0), (far.x, far.y), (far.x * 1.0001, far.y * 1.0001)]).buffer(1e-9)
        )
        r = Point(0, 0).distance(edge) if not edge.is_empty else size + radius
        return [(r + gap) * math.cos(angle), (r + gap) * math.sin(angle)]

    a = draw(st.floats(0, 2 * math.pi))
    src = near(a, draw(st.floats(0.01, 0.3)) * turn)
    b = a + draw(st.floats(0.6 * math.pi, 1.4 * math.pi))
    dst = near(b, draw(st.floats(0.3, 1.5)) * turn)
    assume(grown.distance(Point(src)) > 1e-3 and grown.distance(Point(dst)) > 1e-3)
    assume(math.dist(src, dst) > turn)
    body = {
        "map": {"obstacles": [[list(p) for p in pts]], "bounds": [-half, -half, half, half]},
        "robots": [{"id": "r", "source": src, "destination": dst}],
        "turning_radius": turn,
        "robot_radius": radius,
    }
    if draw(st.booleans()):
        body["robots"][0]["source"], body["robots"][0]["destination"] = dst, src
    return body


@settings(max_examples=40, deadline=None)
@given(tight_endpoint())
def test_an_endpoint_next_to_an_obstacle_plans_on_an_open_floor(body):
    out = nipath.plan_json(body)
    assert out["summary"]["verified"]
    props = out["features"][0]["properties"]
    assert props["status"] == "planned", (props["reason"], body)
