"""The verifier keeps a robot's disk off the obstacles, overlapping ones included.

With a ``robot_radius`` the verifier measures each chord's distance to the obstacles as
given, one by one (the distance to their union is the least of them; the union was most
of the check on a floor of racks, issue 9).  A path is planted on random floors of
overlapping and touching squares: one that the exact GEOS distance to the union puts
clearly inside the radius must be rejected, one clearly outside it accepted.
"""

import copy

import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import nipath


@st.composite
def floors(draw):
    squares = []
    for _ in range(draw(st.integers(1, 6))):
        x, y = draw(st.integers(0, 16)), draw(st.integers(0, 16))
        s = draw(st.integers(2, 5))
        squares.append([[x, y], [x + s, y], [x + s, y + s], [x, y + s]])
    radius = draw(st.sampled_from([0.25, 0.5, 1.0]))
    # A path of two legs through a point anywhere on the floor.
    via = [draw(st.floats(-2.0, 24.0)), draw(st.floats(-2.0, 24.0))]
    return squares, radius, via


@settings(max_examples=80, deadline=None)
@given(floors())
def test_obstacle_verdict_follows_the_distance_to_the_union(floor):
    squares, radius, via = floor
    source, destination = [-6.0, -6.0], [28.0, -6.0]
    body = {
        "map": {"obstacles": squares},
        "robots": [{"id": "a", "source": source, "destination": destination}],
        "robot_radius": radius,
    }
    union = shapely.unary_union([shapely.Polygon(s) for s in squares])
    path = shapely.LineString([source, via, destination])
    d = union.distance(path)
    # Well inside or well outside the radius; the tolerance band between is the
    # verifier's to call.
    assume(d < 0.9 * radius or d > 1.1 * radius)
    out = nipath.plan_json(copy.deepcopy(body))
    out["features"][0]["properties"]["status"] = "planned"
    out["features"][0]["properties"]["segments"] = [
        {"type": "line", "points": [source, via]},
        {"type": "line", "points": [via, destination]},
    ]
    kinds = {v.kind for v in nipath.verify(body, out).violations}
    assert ("obstacle" in kinds) == (d < radius), (d, kinds)


def test_a_path_through_the_overlap_of_two_obstacles_is_rejected():
    # Two squares overlapping in [4, 6] x [0, 6]; the path crosses only the overlap.
    body = {
        "map": {
            "obstacles": [[[0, 0], [6, 0], [6, 6], [0, 6]], [[4, 0], [10, 0], [10, 6], [4, 6]]]
        },
        "robots": [{"id": "a", "source": [5, -3], "destination": [5, 9]}],
        "robot_radius": 0.5,
    }
    out = nipath.plan_json(copy.deepcopy(body))
    out["features"][0]["properties"]["status"] = "planned"
    out["features"][0]["properties"]["segments"] = [
        {"type": "line", "points": [[5, -3], [5, 9]]},
    ]
    assert "obstacle" in {v.kind for v in nipath.verify(body, out).violations}
