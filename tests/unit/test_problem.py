import copy
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

import nipath
from nipath import InputError, make_problem

BASE = {
    "map": {
        "obstacles": [[[10, 10], [20, 10], [20, 20], [10, 20]], [[40, 10], [50, 10], [45, 20]]],
        "bounds": [0, 0, 100, 100],
    },
    "robots": [
        {"id": "a", "source": [1, 1], "destination": [90, 90]},
        {"id": "b", "source": [1, 50], "destination": [90, 50]},
    ],
    "turning_radius": 2,
    "max_attempts": 10,
}


def edited(path, value):
    body = copy.deepcopy(BASE)
    target = body
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return body


CASES = [
    (("robots", 0, "source"), [1, math.nan], "robots[0].source", "finite"),
    (("robots", 0, "source"), [1, math.inf], "robots[0].source", "finite"),
    (("robots", 0, "source"), ["1", 2], "robots[0].source", "numbers"),
    (("robots", 0, "source"), [1, True], "robots[0].source", "numbers"),
    (("robots", 0, "source"), [1, 2, 3], "robots[0].source", "point"),
    (("robots", 1, "source"), [15, 15], "robots[1].source", "inside map.obstacles[0]"),
    (("robots", 1, "destination"), [150, 15], "robots[1].destination", "outside map.bounds"),
    (("robots", 1, "id"), "a", "robots[1].id", "duplicates"),
    (("robots", 1, "id"), "", "robots[1].id", "non-empty"),
    (("robots", 1, "id"), 7, "robots[1].id", "string"),
    (("robots", 1, "destination"), [90, 90], "robots[1].destination", "share an endpoint"),
    (("robots", 1, "destination"), [1, 50], "robots[1].destination", "own source"),
    (("robots", 1, "source"), KeyError, "robots[1].source", "required"),
    (("robots",), [], "robots", "at least one"),
    (("map", "obstacles", 0), [[0, 0], [1, 1]], "map.obstacles[0]", "3 distinct"),
    (("map", "obstacles", 0), [[0, 0], [1, 1], [0, 0]], "map.obstacles[0]", "3 distinct"),
    (
        ("map", "obstacles", 0),
        [[30, 30], [40, 40], [40, 30], [30, 40]],
        "map.obstacles[0]",
        "self-intersecting",
    ),
    (("map", "obstacles", 0), [[30, 30], [40, 40], [50, 50]], "map.obstacles[0]", "zero area"),
    (("map", "obstacles", 1, 2), [45, "x"], "map.obstacles[1][2]", "numbers"),
    (("map", "bounds"), [0, 0, -1, 100], "map.bounds", "xmin < xmax"),
    (("map", "bounds"), [0, 0, 100], "map.bounds", "xmin, ymin"),
    (("map", "bounds"), [0, 0, float("nan"), 100], "map.bounds", "four finite numbers"),
    # Finite, but past the limit: say which limit (it once said "finite").
    (("map", "bounds"), [0, 0, 1.5e100, 100], "map.bounds", "above 1e+100 are too large"),
    (("turning_radius",), -1, "turning_radius", ">= 0"),
    (("turning_radius",), "big", "turning_radius", "number"),
    (("max_attempts",), 0, "max_attempts", "from 1 to 10000"),
    (("max_attempts",), 2.5, "max_attempts", "integer"),
    (("smoothing",), "g2", "smoothing", "one of"),
    (("turning_raduis",), 3, "turning_raduis", "unknown field"),
    (("map", "obstacle"), [], "map.obstacle", "unknown field"),
]


@pytest.mark.parametrize(("path", "value", "where", "words"), CASES)
def test_invalid_input_names_location_and_problem(path, value, where, words):
    with pytest.raises(InputError) as err:
        make_problem(edited(path, value))
    assert err.value.location == where
    assert words in err.value.message
    assert isinstance(err.value, ValueError)


def test_valid_request_and_closing_point_optional():
    body = edited(("map", "obstacles", 0), [[10, 10], [20, 10], [20, 20], [10, 20], [10, 10]])
    p = make_problem(body)
    assert p.obstacles[0].shape == (4, 2)
    assert not p.obstacles[0].flags.writeable


def test_orientation_does_not_matter():
    cw = edited(("map", "obstacles", 0), [[10, 10], [10, 20], [20, 20], [20, 10]])
    a = make_problem(cw).merged
    b = make_problem(BASE).merged
    assert [len(m.rings[0]) for m in a] == [len(m.rings[0]) for m in b]


def test_overlapping_obstacles_are_merged_and_shared_edge_point_is_inside():
    body = copy.deepcopy(BASE)
    body["map"]["obstacles"].append([[20, 10], [30, 10], [30, 20], [20, 20]])
    p = make_problem(body)
    pieces = [m for m in p.merged if not m.walls]
    assert len(pieces) == 2 and pieces[0].sources == (0, 2)
    assert [m.walls for m in p.merged] == [True, False, False]
    body["robots"][1]["source"] = [20, 15]  # on the shared edge: inside the merged one
    with pytest.raises(InputError, match="merged"):
        make_problem(body)


@pytest.mark.parametrize("radius", [0, 0.5])
def test_errors_keep_their_order_with_a_footprint(radius):
    # With a robot_radius the bare obstacles are merged only when the grown ones reject
    # an endpoint; the more specific message must still win, as it did before.
    body = copy.deepcopy(BASE)
    body["robot_radius"] = radius
    body["map"]["obstacles"].append([[20, 10], [30, 10], [30, 20], [20, 20]])
    body["robots"][1]["source"] = [20, 15]  # on the shared edge of two touching squares
    with pytest.raises(InputError, match="merged") as err:
        make_problem(body)
    assert err.value.location == "robots[1].source"
    body["robots"][1]["source"] = [9.8, 15]  # outside the bare square, within the radius
    if radius:
        with pytest.raises(InputError, match=r"closer than robot_radius 0\.5") as err:
            make_problem(body)
        assert "map.obstacles[0]" in err.value.message
    else:
        make_problem(body)
    # Two robots too close together, one of them also too close to an obstacle: the
    # check that robots stand apart speaks before the grown-obstacle check.
    body["robots"][0]["source"] = [9.8, 15.5]
    if radius:
        with pytest.raises(InputError, match="need 2 \\* robot_radius") as err:
            make_problem(body)
        assert err.value.location == "robots[1].source"
    else:
        make_problem(body)


def test_point_on_boundary_is_allowed():
    make_problem(edited(("robots", 1, "source"), [10, 15]))


@given(
    st.recursive(
        st.none() | st.booleans() | st.floats() | st.integers() | st.text(),
        lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(), c, max_size=4),
        max_leaves=20,
    )
)
def test_totality_arbitrary_input_is_a_problem_or_an_input_error(junk):
    for body in (
        junk,
        {"map": junk, "robots": junk},
        {"map": {"obstacles": junk}, "robots": BASE["robots"]},
    ):
        try:
            make_problem(body)
        except InputError:
            pass


@pytest.mark.parametrize(
    ("obstacle", "source", "radius"),
    [
        # A square rack: the source 1.84 off its corner, along the diagonal.
        ([[10, 10], [20, 10], [20, 20], [10, 20]], [8.7, 8.7], 1.5),
        # A thin triangle: its bevelled tip reaches far past the round sum.
        ([[65.47, 67.13], [60.21, 67.5], [57.03, 61.9]], [55, 60], 1.5),
    ],
)
def test_an_endpoint_off_an_obstacle_corner_by_more_than_the_radius_is_valid(
    obstacle, source, radius
):
    # Found by a stress run: the grown obstacle's mitred corner covered the endpoint
    # and the request was refused ("closer than robot_radius"), though the robot's
    # disk clears the obstacle.  That corner is now grown round where it must be.
    from shapely.geometry import Point, Polygon

    assert Polygon(obstacle).distance(Point(source)) > radius
    body = {
        "map": {"obstacles": [obstacle], "bounds": [0, 0, 100, 100]},
        "robots": [{"id": "r", "source": source, "destination": [90, 90]}],
        "robot_radius": radius,
    }
    p = make_problem(body)
    grown = [Polygon(m.rings[0]) for m in p.merged if not m.walls]
    # Still conservative: every point nearer than the radius to the obstacle is inside.
    ring = Polygon(obstacle).buffer(radius * (1 - 1e-9), quad_segs=64).exterior
    for t in range(0, 1000, 7):
        assert any(g.covers(ring.interpolate(t / 1000, normalized=True)) for g in grown)
    assert not any(g.contains(Point(source)) for g in grown)
    out = nipath.plan_json(body)
    assert out["summary"]["verified"] and out["summary"]["planned"] == 1
    # Nearer than the radius is refused as before.
    near = Polygon(obstacle).exterior.interpolate(Polygon(obstacle).exterior.project(Point(source)))
    toward = [near.x + (source[0] - near.x) * 0.9, near.y + (source[1] - near.y) * 0.9]
    body["robots"][0]["source"] = (
        toward if Polygon(obstacle).distance(Point(toward)) < radius else [near.x, near.y]
    )
    with pytest.raises(InputError, match="closer than robot_radius"):
        make_problem(body)


RACK = {
    "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
}


@pytest.mark.parametrize(
    "key, value",
    [
        ("clearance", 2e9),
        ("turning_radius", 1e10),
        ("robot_radius", 1e20),
        ("turning_radius", 1.7e308),
    ],
)
def test_a_size_far_beyond_the_map_is_refused_by_name(key, value):
    # The tolerances follow the largest length in the problem: such a size used to
    # swallow the rack, and the straight line through it came back certified (or the
    # robot's endpoints merged, reported as "equals the robot's own source").
    with pytest.raises(InputError, match=rf"^{key}: .*over 1000 times the extent"):
        nipath.plan_json(dict(RACK, **{key: value}))


@pytest.mark.parametrize("radius", [20.0, 900.0, 10_000.0])
def test_a_large_turning_radius_never_passes_through_the_rack(radius):
    shapely = pytest.importorskip("shapely")
    out = nipath.plan_json(dict(RACK, turning_radius=radius))
    assert out["summary"]["verified"]
    rack = shapely.Polygon(RACK["map"]["obstacles"][0])
    for f in out["features"]:
        if f["geometry"] is not None:
            assert not shapely.LineString(f["geometry"]["coordinates"]).crosses(rack)
            assert not shapely.LineString(f["geometry"]["coordinates"]).within(rack)
    # With the way clear, the robot drives straight whatever its radius.
    clear = dict(RACK, map={"obstacles": [[[4, 2], [6, 2], [6, 4], [4, 4]]]}, turning_radius=radius)
    assert nipath.plan_json(clear)["summary"]["planned"] == 1


def test_a_room_whose_door_the_robot_cannot_pass_keeps_its_inside():
    # One C-shaped wall; the door (0.8) is narrower than the robot (1.0), so the grown
    # wall closes round the room.  The room was filled in: a robot inside it was
    # refused as "closer than robot_radius" to the wall (stress run 2).
    body = {
        "map": {
            "obstacles": [
                [[-6, -6], [6, -6], [6, 6], [0.4, 6], [0.4, 5], [5, 5], [5, -5], [-5, -5],
                 [-5, 5], [-0.4, 5], [-0.4, 6], [-6, 6]]
            ],
            "bounds": [-10, -10, 10, 10],
        },
        "robots": [{"id": "r", "source": [-3, -3], "destination": [3, 2]}],
        "robot_radius": 0.5,
    }  # fmt: skip
    out = nipath.plan_json(body)
    assert out["summary"]["planned"] == 1 and out["summary"]["verified"]
    # A robot outside cannot get in, and says so.
    body["robots"] = [{"id": "r", "source": [-3, -3], "destination": [0, 8]}]
    out = nipath.plan_json(body)
    assert out["features"][0]["properties"]["reason"] == "no_path"


def test_rounding_one_corner_leaves_the_faces_at_the_radius():
    # Another robot in a corner's wedge makes the rack grow round corners; its faces
    # stood out by 2 % of the radius and refused an endpoint 1.01 r from one.
    rack = [[10, 10], [20, 10], [20, 14], [10, 14]]
    body = {
        "map": {"obstacles": [rack], "bounds": [0, 0, 40, 40]},
        "robots": [
            {"id": "a", "source": [15, 10 - 1.01], "destination": [35, 35]},
            {"id": "b", "source": [9.2, 9.2], "destination": [35, 5]},
        ],
        "robot_radius": 1,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["verified"]
    assert {f["properties"]["status"] for f in out["features"]} == {"planned"}


@pytest.mark.parametrize("attempts", [0, 10_001, 10**9])
def test_max_attempts_has_the_service_s_range(attempts):
    with pytest.raises(InputError, match=r"^max_attempts: must be from 1 to 10000"):
        nipath.plan_json(dict(RACK, max_attempts=attempts))


def _corridor(y, radius=0.5):
    return {
        "map": {
            "obstacles": [[[8, 2], [14, 2], [14, 5], [8, 5]], [[8, 6], [14, 6], [14, 9], [8, 9]]],
            "bounds": [0, 0, 24, 12],
        },
        "robots": [{"id": "a", "source": [11, y], "destination": [20, 5.5]}],
        "robot_radius": radius,
    }


def test_an_endpoint_wedged_exactly_between_two_racks_is_refused_as_no_room():
    # Exactly r from both faces of a corridor 2 r wide: refused (the robot could not
    # move), and not as "closer than robot_radius", which it is not.
    with pytest.raises(InputError) as err:
        make_problem(_corridor(5.5))
    assert err.value.location == "robots[0].source"
    assert "no room between map.obstacles[0] and map.obstacles[1]" in err.value.message
    assert "closer" not in err.value.message


def test_an_endpoint_nearer_than_the_radius_to_a_face_is_still_closer():
    with pytest.raises(InputError) as err:
        make_problem(_corridor(5.4, radius=0.45))
    assert "closer than robot_radius 0.45 to map.obstacles[0]" in err.value.message


def test_a_lone_robot_going_nowhere_is_blamed_not_the_map():
    # An empty map and one robot whose destination is its source: the extent is 0, and
    # the error named the map's extent instead of the robot.
    body = {
        "map": {"obstacles": []},
        "robots": [{"id": "r1", "source": [0, 0], "destination": [0, 0]}],
    }
    with pytest.raises(
        InputError, match=r"^robots\[0\]\.destination: equals the robot's own source"
    ):
        nipath.plan_json(body)


FLAT = [[30, 30], [40, 40], [50, 50]]
CROSSED = [[30, 30], [40, 40], [40, 30], [30, 40]]
BAD_VERTEX = [[0, 0], [1, "x"], [0, 1]]


@pytest.mark.parametrize(
    ("obstacles", "where", "words"),
    [
        # The area and crossing tests run for all obstacles at once: the first invalid
        # obstacle in order is still the one blamed, whatever is wrong with it.
        ([FLAT, BAD_VERTEX], "map.obstacles[1]", "zero area"),
        ([CROSSED, BAD_VERTEX], "map.obstacles[1]", "self-intersecting"),
        ([BAD_VERTEX, FLAT], "map.obstacles[1][1]", "numbers"),
        ([CROSSED, FLAT], "map.obstacles[1]", "self-intersecting"),
        ([FLAT, CROSSED], "map.obstacles[1]", "zero area"),
        # Same vertex counts batched together, a flat one among them.
        ([[[0, 0], [5, 0], [5, 5]], [[9, 9], [9, 9.5], [9, 10]]], "map.obstacles[2]", "zero area"),
    ],
)
def test_the_first_invalid_obstacle_is_blamed(obstacles, where, words):
    body = copy.deepcopy(BASE)
    body["map"]["obstacles"] = body["map"]["obstacles"][:1] + obstacles
    with pytest.raises(InputError) as err:
        make_problem(body)
    assert err.value.location == where
    assert words in err.value.message
