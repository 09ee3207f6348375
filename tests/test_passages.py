"""Zero-width passages are closed: walls, corner contacts, and a peer's test cases (issue 13)."""

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon

import nipath
from tests.scenes import path_line

RACK = [[0, 40], [60, 40], [60, 60], [0, 60]]


def plan_one(obstacles, source, destination, *, bounds=None, **options):
    body = {
        "map": {"obstacles": obstacles, **({"bounds": bounds} if bounds else {})},
        "robots": [{"id": "r", "source": list(source), "destination": list(destination)}],
        **options,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    return out["features"][0]["properties"]


@pytest.mark.parametrize("radius", [0, 0.5, 2, 5])
def test_a_rack_flush_against_the_wall_is_passed_round_its_open_end(radius):
    props = plan_one([RACK], (10, 20), (10, 80), bounds=[0, 0, 100, 100], turning_radius=radius)
    assert props["status"] == "planned"
    path = path_line(props)
    # Nothing passes between the rack and the wall at x = 0: the way round is at x >= 60.
    crossing = path.intersection(LineString([(-1, 50), (100, 50)]))
    assert crossing.bounds[0] >= 60


@pytest.mark.parametrize("radius", [0, 0.5])
def test_two_squares_touching_at_a_corner_close_the_way_through_it(radius):
    a = [[0, 0], [10, 0], [10, 10], [0, 10]]
    b = [[10, 10], [20, 10], [20, 20], [10, 20]]
    props = plan_one([a, b], (15, 2), (5, 18), turning_radius=radius)
    assert props["status"] == "planned"
    path = path_line(props)
    assert path.distance(shapely.Point(10, 10)) > 1.0
    assert props["length"] > math.dist((15, 2), (5, 18)) + 1.0


@pytest.mark.parametrize(
    "second",
    [
        [[10, 3], [14, 0], [14, 6]],  # a vertex on the first square's edge
        [[10 + 1e-12, 3], [14, 0], [14, 6]],  # a gap far below the linear tolerance
    ],
)
def test_vertex_to_edge_contacts_are_merged(second):
    a = [[0, 0], [10, 0], [10, 10], [0, 10]]
    p = nipath.load_problem(
        {
            "map": {"obstacles": [a, second]},
            "robots": [{"id": "r", "source": [-1, -1], "destination": [20, 20]}],
        }
    )
    assert len(p.merged) == 1 and p.merged[0].sources == (0, 1)


def test_obstacles_crossing_the_bounds_become_part_of_the_walls():
    p = nipath.load_problem(
        {
            "map": {
                "obstacles": [[[-5, 40], [60, 40], [60, 60], [-5, 60]]],
                "bounds": [0, 0, 100, 100],
            },
            "robots": [{"id": "r", "source": [10, 20], "destination": [10, 80]}],
        }
    )
    assert len(p.merged) == 1 and p.merged[0].walls
    free = Polygon(p.merged[0].rings[1])
    assert free.area == pytest.approx(100 * 100 - 60 * 20)


def _peer_environment(boundary, holes):
    """extremitypathfinder's boundary + holes as nipath obstacles inside the bounding box."""
    outer = Polygon(boundary)
    x0, y0, x1, y1 = outer.bounds
    outside = shapely.box(x0, y0, x1, y1).difference(outer)
    obstacles = [
        np.asarray(g.exterior.coords)[:-1].tolist() for g in getattr(outside, "geoms", [outside])
    ]
    obstacles += [list(map(list, h)) for h in holes]
    return obstacles, [x0, y0, x1, y1]


# From extremitypathfinder's tests/test_cases.py (MIT, Jannik Michelfeit): its polygon
# and overlapping-polygons environments and their expected shortest-path lengths.
POLY_ENV = (
    [(0.0, 0.0), (10.0, 0.0), (9.0, 5.0), (10.0, 10.0), (0.0, 10.0)],
    [[(3.0, 7.0), (5.0, 9.0), (4.6, 7.0), (5.0, 4.0)]],
)
POLY_QUERIES = [
    ((9, 4), (9, 6), 2.0),
    ((9.1, 4), (9.1, 6), 2.009975124224178),
    ((4, 4.5), (6, 4.5), 2.23606797749979),
    ((4, 8.5), (6, 8.5), 2.23606797749979),
]
OVERLAP_ENV = (
    [
        (9.5, 10.5),
        (25.5, 10.5),
        (25.5, 0.5),
        (49.5, 0.5),
        (49.5, 49.5),
        (0.5, 49.5),
        (0.5, 16.5),
        (9.5, 16.5),
        (9.5, 45.5),
        (10.0, 45.5),
        (10.0, 30.5),
        (35.5, 30.5),
        (35.5, 14.5),
        (0.5, 14.5),
        (0.5, 0.5),
        (9.5, 0.5),
    ],
    [
        [(40.5, 4.5), (29.5, 4.5), (29.5, 15.0), (40.5, 15.0)],
        [(45.4, 14.5), (44.6, 14.5), (43.4, 20.5), (46.6, 20.5)],
        [(40, 34), (10.5, 34), (10.5, 40), (40, 40)],
        [(9, 34), (5, 34), (5, 40), (9, 40)],
        [
            (31.5, 5.390098048839718),
            (31.5, 10.909901951439679),
            (42.5, 13.109901951160282),
            (42.5, 7.590098048560321),
        ],
    ],
)
OVERLAP_QUERIES = [
    ((1, 1), (5, 20), 138.23115155299263),
    ((2, 38), (45, 45), 46.11017296417249),
    ((2, 38), (45, 2), 77.99506635830616),
    ((2, 38), (38, 2), 79.34355163003127),
    ((2, 38), (28, 2), 88.55556650808049),
]
PEER_CASES = [(POLY_ENV, q) for q in POLY_QUERIES] + [(OVERLAP_ENV, q) for q in OVERLAP_QUERIES]


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize(("env", "query"), PEER_CASES)
def test_the_peers_shortest_lengths(env, query, reverse):
    obstacles, bounds = _peer_environment(*env)
    source, destination, expected = query
    if reverse:
        source, destination = destination, source
    props = plan_one(obstacles, source, destination, bounds=bounds)
    assert props["status"] == "planned"
    assert props["length"] == pytest.approx(expected, rel=1e-9)


# Two racks meeting corner to corner, each flush with a wall: the floor is closed at
# the contact, and a point robot's straight line through it once planned and verified.
PINCHES = [
    (
        [[[5, 0], [10, 0], [10, 10], [5, 10]], [[10, 10], [15, 10], [15, 20], [10, 20]]],
        (2, 15),
        (18, 5),
    ),
    # The destination in a room that a rack on the bottom wall and one on the right
    # wall seal, meeting at (12, 10).
    (
        [[[8, 0], [12, 0], [12, 10], [8, 10]], [[12, 10], [20, 10], [20, 12], [12, 12]]],
        (4, 18),
        (16, 6),
    ),
]


@pytest.mark.parametrize(("obstacles", "source", "destination"), PINCHES)
@pytest.mark.parametrize(
    "options",
    [{}, {"turning_radius": 1}, {"strategy": "thesis"}, {"waves": True, "smoothing": "thesis"}],
)
def test_racks_meeting_at_a_corner_and_flush_with_the_walls_close_the_floor(
    obstacles, source, destination, options
):
    props = plan_one(obstacles, source, destination, bounds=[0, 0, 20, 20], **options)
    assert props["status"] == "discarded"
    assert props["reason"] == "no_path"


@pytest.mark.parametrize(("obstacles", "source", "destination"), PINCHES)
def test_the_verifier_rejects_a_path_through_a_contact(obstacles, source, destination):
    body = {
        "map": {"obstacles": obstacles, "bounds": [0, 0, 20, 20]},
        "robots": [{"id": "r", "source": list(source), "destination": list(destination)}],
    }

    def line(*points):
        segments = [
            {"type": "line", "points": [list(a), list(b)]} for a, b in itertools.pairwise(points)
        ]
        length = sum(math.dist(a, b) for a, b in itertools.pairwise(points))
        props = {"status": "planned", "segments": segments, "length": length, "wave": 1}
        geometry = {"type": "LineString", "coordinates": [list(p) for p in points]}
        feature = {"type": "Feature", "id": "r", "geometry": geometry, "properties": props}
        return {"type": "FeatureCollection", "features": [feature]}

    verdict = nipath.verify(body, line(source, destination))
    assert [v.kind for v in verdict.violations] == ["obstacle"]
    assert "where two pieces of material meet" in verdict.violations[0].detail
    # Touching a rack's corner away from the contact is allowed to a point robot.
    x0 = min(x for x, _ in obstacles[0])
    y1 = max(y for _, y in obstacles[0])
    home = (x0 - 2, y1 - 5)
    body["robots"][0]["destination"] = list(home)
    assert nipath.verify(body, line(source, (x0, y1), home)).ok


@st.composite
def pinch_floors(draw):
    """Two racks on an integer lattice meeting at one corner, either or both flush with
    the walls, and a robot whose straight line runs through the contact."""
    cx, cy = draw(st.integers(3, 17)), draw(st.integers(3, 17))
    flip = draw(st.booleans())
    lo_w, lo_h = draw(st.integers(1, cx)), draw(st.integers(1, cy))
    hi_w, hi_h = draw(st.integers(1, 20 - cx)), draw(st.integers(1, 20 - cy))
    if draw(st.booleans()):
        lo_h = cy  # flush with the bottom wall
    if draw(st.booleans()):
        hi_h = 20 - cy  # flush with the top wall
    a = [[cx - lo_w, cy - lo_h], [cx, cy - lo_h], [cx, cy], [cx - lo_w, cy]]
    b = [[cx, cy], [cx + hi_w, cy], [cx + hi_w, cy + hi_h], [cx, cy + hi_h]]
    if flip:  # meeting at the other diagonal: below-right and above-left
        a = [[2 * cx - x, y] for x, y in a]
        b = [[2 * cx - x, y] for x, y in b]
    t = draw(st.floats(0.2, 0.8))
    d = draw(st.floats(0.3, 1.5))
    sgn = 1 if flip else -1
    source = (cx + sgn * 10 * t * d, cy + 10 * t)
    destination = (cx - sgn * 10 * (1 - t) * d, cy - 10 * (1 - t))
    return [a, b], source, destination


def _inside(point):
    return all(0 < c < 20 for c in point)


@settings(max_examples=60, deadline=None)
@given(pinch_floors(), st.sampled_from(["lanes", "thesis"]))
def test_no_plan_passes_through_a_contact_of_two_racks(floor, strategy):
    obstacles, source, destination = floor
    racks = [Polygon(o) for o in obstacles]
    assume(_inside(source) and _inside(destination))
    assume(all(r.distance(shapely.Point(p)) >= 0.1 for r in racks for p in (source, destination)))
    props = plan_one(obstacles, source, destination, bounds=[0, 0, 20, 20], strategy=strategy)
    event(props["status"])
    if props["status"] == "planned":
        contact = racks[0].intersection(racks[1])
        assert path_line(props).distance(contact) > 1e-7
