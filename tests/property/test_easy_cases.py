"""Easy cases always plan: one robot round one, two or three obstacles, or through a row
of racks, with a turning radius and a footprint small against every length involved,
in both smoothing modes, at any scale and far from the origin (issue 7)."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon

import nipath


@st.composite
def convex_polygon(draw, centre, size):
    """A regular or irregular convex polygon of 3-8 vertices round ``centre``."""
    n = draw(st.integers(3, 8))
    turn = draw(st.floats(0, 2 * math.pi))
    if draw(st.booleans()):
        angles = turn + 2 * math.pi * np.arange(n) / n
        radii = np.full(n, size)
    else:
        gaps = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n)))
        angles = turn + 2 * math.pi * np.cumsum(gaps) / gaps.sum()
        radii = size * np.array(draw(st.lists(st.floats(0.6, 1.0), min_size=n, max_size=n)))
    pts = np.stack([centre[0] + radii * np.cos(angles), centre[1] + radii * np.sin(angles)], 1)
    hull = Polygon(pts).convex_hull
    return np.asarray(hull.exterior.coords)[:-1]


@st.composite
def easy_scenes(draw):
    """One robot whose straight way is blocked, with R and robot_radius kept small."""
    kind = draw(st.sampled_from(["one", "row", "racks"]))
    if kind == "racks":
        # Racks side by side with aisles between: the robot crosses the row.
        count = draw(st.integers(2, 4))
        width, aisle, depth = 1.0, draw(st.floats(0.8, 1.5)), draw(st.floats(2.0, 4.0))
        obstacles = []
        for k in range(count):
            x0 = k * (width + aisle)
            obstacles.append(np.array([[x0, 0], [x0 + width, 0], [x0 + width, depth], [x0, depth]]))
        span = count * width + (count - 1) * aisle
        x = draw(st.floats(0.1, span - 0.1))
        source, destination = (x, -1.5), (span - x, depth + 1.5)
        lengths = [width, aisle, 1.5]
    else:
        count = 1 if kind == "one" else draw(st.integers(2, 3))
        obstacles = [draw(convex_polygon((3.0 * k, 0.0), 1.0)) for k in range(count)]
        y0, y1 = draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3))
        source, destination = (-2.5, y0), (3.0 * (count - 1) + 2.5, y1)
        lengths = []
        for ob in obstacles:
            lengths += np.hypot(*np.diff(np.vstack([ob, ob[:1]]), axis=0).T).tolist()
        lengths.append(1.0)  # the gaps between obstacles and to the endpoints
    shapes = [Polygon(o) for o in obstacles]
    assume(all(not s.contains(LineString([source, source])) for s in shapes))
    least = min(lengths)
    assume(least > 0.05)
    radius = draw(st.sampled_from([0.0, draw(st.floats(0.01, 0.15)) * least]))
    footprint = draw(st.sampled_from([0.0, draw(st.floats(0.01, 0.2)) * least]))
    return {
        "map": {"obstacles": [o.tolist() for o in obstacles]},
        "robots": [{"id": "r", "source": list(source), "destination": list(destination)}],
        "turning_radius": radius,
        "robot_radius": footprint,
        "smoothing": draw(st.sampled_from(["curvature", "thesis"])),
    }


def moved(body, scale, offset):
    """The same request drawn ``scale`` times larger and moved by ``offset``."""

    def pt(p):
        return [p[0] * scale + offset[0], p[1] * scale + offset[1]]

    out = dict(body)
    out["map"] = {"obstacles": [[pt(p) for p in o] for o in body["map"]["obstacles"]]}
    out["robots"] = [
        {"id": r["id"], "source": pt(r["source"]), "destination": pt(r["destination"])}
        for r in body["robots"]
    ]
    out["turning_radius"] = body["turning_radius"] * scale
    out["robot_radius"] = body["robot_radius"] * scale
    return out


def planned(body):
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    return [f["properties"]["status"] == "planned" for f in out["features"]], out


@given(easy_scenes())
def test_an_easy_robot_always_plans(body):
    ok, out = planned(body)
    props = out["features"][0]["properties"]
    assert ok == [True], props
    if body["smoothing"] == "curvature" and props["min_turn_radius"] is not None:
        assert props["min_turn_radius"] >= body["turning_radius"] * (1 - 1e-9)


@given(
    easy_scenes(),
    st.integers(-6, 6),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.integers(0, 9),
)
def test_moved_or_scaled_it_plans_the_same(body, exponent, ox, oy, far):
    scale = 10.0**exponent
    # Offsets up to 1e9, but never more than 1e6 extents from the origin: beyond that a
    # float cannot hold the map's detail (and 1e8 extents are refused).
    reach = min(10.0**far, 1e6 * scale)
    ok, _ = planned(body)
    ok2, _ = planned(moved(body, scale, (ox * reach, oy * reach)))
    assert ok == ok2 == [True]


@given(st.floats(0.0, 0.9), st.floats(0.3, 1.0), st.sampled_from([-1.0, 1.0]))
def test_a_robot_parked_by_a_rack_face_plans(gap, radius, side):
    # The robot starts `gap` from the 2 x 2 rack's left face, R up to half the rack, and
    # must get round it: it may drive along the face before it turns (its start has no
    # heading of its own).
    body = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]], "bounds": [-5, -5, 15, 5]},
        "robots": [{"id": "r", "source": [4.0 - gap, 0.0], "destination": [10.0, 0.5 * side]}],
        "turning_radius": radius,
    }
    ok, out = planned(body)
    assert ok == [True], out["features"][0]["properties"]


@st.composite
def parallel_lanes(draw):
    """Robots on parallel straight lanes, any direction and offsets, on an empty floor:
    every straight line keeps more than the separation from every other robot's lane."""
    k = draw(st.integers(2, 4))
    radius = draw(st.floats(0.05, 0.5))
    sep = 2 * radius
    pitch = sep * draw(st.floats(1.2, 8.0))
    turn = draw(st.floats(0, 2 * math.pi))
    along = np.array([math.cos(turn), math.sin(turn)])
    across = np.array([-along[1], along[0]])
    robots = []
    for i in range(k):
        a, b = draw(st.floats(0, 10)), draw(st.floats(0, 10))
        assume(abs(a - b) > 1.0)
        base = i * pitch * across + np.array([20.0, 20.0])
        robots.append(
            {
                "id": f"p{i}",
                "source": (base + a * along).tolist(),
                "destination": (base + b * along).tolist(),
            }
        )
    body = {
        "map": {"obstacles": [], **({"bounds": [0, 0, 60, 60]} if draw(st.booleans()) else {})},
        "robots": robots,
        "robot_radius": radius,
        "turning_radius": draw(st.sampled_from([0.0, 0.5, 1.0, 3.0, 4.25, 6.0])),
        "strategy": draw(st.sampled_from(["lanes", "thesis"])),
    }
    return body


@given(parallel_lanes())
def test_robots_on_parallel_free_lanes_all_plan(body):
    # A corridor's end disc once covered the lane beside the start of a path, and the
    # robot on it (its straight line free) was discarded.
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    assert [f["properties"]["status"] for f in out["features"]] == ["planned"] * len(body["robots"])


PARALLEL = [
    {
        "map": {"obstacles": [], "bounds": [0, 0, 39, 12]},
        "robots": [
            {"id": "p0", "source": [27, 5], "destination": [3, 5]},
            {"id": "p1", "source": [5, 7], "destination": [32, 7]},
            {"id": "p2", "source": [34.5, 9], "destination": [9.7, 9]},
        ],
        "turning_radius": 4.25,
        "robot_radius": 0.128,
    },
    {
        "map": {"obstacles": []},
        "robots": [
            {"id": "p0", "source": [4.311, 5.0], "destination": [12.04, 5.0]},
            {"id": "p1", "source": [14.644, 5.377], "destination": [5.243, 5.377]},
            {"id": "p2", "source": [11.393, 5.754], "destination": [2.324, 5.754]},
        ],
        "turning_radius": 3.644,
        "robot_radius": 0.104,
    },
]


@pytest.mark.parametrize("body", PARALLEL)
def test_the_lane_beside_an_earlier_start_stays_open(body):
    out = nipath.plan_json(body)
    assert out["summary"]["verified"]
    props = [f["properties"] for f in out["features"]]
    assert [p["status"] for p in props] == ["planned"] * 3
    # Straight on, every one.
    assert all(len(p["segments"]) == 1 and p["segments"][0]["type"] == "line" for p in props)


@st.composite
def packed_docks(draw):
    """A row of docks at the least pitch the input allows (2 r + c), up to 5 % more,
    every robot driving straight out side by side, any direction, open or bounded
    floor, with or without a rack face at the docks."""
    k = draw(st.integers(3, 6))
    radius = draw(st.sampled_from([0.1, 0.25, 0.5]))
    clearance = draw(st.sampled_from([0.0, 0.1, 0.3]))
    sep = 2 * radius + clearance
    pitch = sep * (1 + draw(st.sampled_from([0.0, 1e-3, 1e-2, 5e-2])))
    turn = draw(st.sampled_from([0.0, math.pi / 2, draw(st.floats(0, 2 * math.pi))]))
    along = np.array([math.cos(turn), math.sin(turn)])
    across = np.array([-along[1], along[0]])
    length = draw(st.floats(6.0, 20.0))
    origin = np.array([30.0, 30.0])
    robots = [
        {
            "id": f"d{i}",
            "source": (origin + i * pitch * across).tolist(),
            "destination": (origin + i * pitch * across + length * along).tolist(),
        }
        for i in range(k)
    ]
    obstacles = []
    if draw(st.booleans()):
        # A rack face the robots start against, at exactly their radius behind them.
        back = origin - radius * along
        w = (k + 1) * pitch
        corners = [back - 2 * across, back - 2 * across - 2 * along]
        corners += [back + w * across - 2 * along, back + w * across]
        obstacles.append([c.tolist() for c in corners])
    body = {
        "map": {
            "obstacles": obstacles,
            **({"bounds": [0, 0, 80, 80]} if draw(st.booleans()) else {}),
        },
        "robots": robots,
        "robot_radius": radius,
        "clearance": clearance,
        "turning_radius": draw(st.sampled_from([0.0, 0.5, 1.0])),
        "order": draw(st.sampled_from(["shortest_first", "fewest_crossings"])),
    }
    return body


@settings(max_examples=60, deadline=None)
@given(packed_docks())
def test_robots_docked_side_by_side_at_the_least_pitch_all_plan_in_one_wave(body):
    # A lane at the spacing from an earlier path lay inside that corridor's margin (7 %
    # over the spacing): every other robot of the row went round, or was discarded,
    # though the straight lines together are a valid plan.
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    props = [f["properties"] for f in out["features"]]
    assert [p["status"] for p in props] == ["planned"] * len(body["robots"])
    assert all(p["wave"] == 1 for p in props)


@given(
    st.floats(1.0, 3.0),
    st.floats(0.0, 0.5),
    st.floats(0.2, 0.8),
    st.sampled_from(["curvature", "thesis"]),
)
def test_a_robot_docks_at_both_end_faces_of_a_lone_rack(radius, gap, height, smoothing):
    # From one end face of a 10 x 3 rack to the other, on an open floor: the thesis's
    # arcs, which cut inside corners, ran into the rack on both routes round it, and
    # (no misfit, so no waypoints) the robot was discarded alone.
    y = 24 + 3 * height
    body = {
        "map": {"obstacles": [[[10, 24], [20, 24], [20, 27], [10, 27]]]},
        "robots": [{"id": "d", "source": [10 - gap, y], "destination": [20 + gap, y]}],
        "turning_radius": radius,
        "smoothing": smoothing,
    }
    ok, out = planned(body)
    assert ok == [True], out["features"][0]["properties"]
