"""Lanes, orders and waves (issue 8): more robots planned, every plan certified."""

import copy
import math

import orjson
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import nipath
from tests.scenes import convex_scenes, path_line, request

# Two racks flush with the walls leave one aisle, x in [40, 50], between y = 0 and 10.
AISLE = {
    "map": {
        "obstacles": [[[0, 0], [40, 0], [40, 10], [0, 10]], [[50, 0], [90, 0], [90, 10], [50, 10]]],
        "bounds": [0, -20, 90, 30],
    },
    "robots": [
        {"id": "a", "source": [30, -10], "destination": [30, 20]},
        {"id": "b", "source": [25, -10], "destination": [25, 20]},
    ],
    "turning_radius": 1,
}


def strip_timings(body):
    body = copy.deepcopy(body)
    body["summary"].pop("timings_ms")
    return body


def statuses(out):
    return [f["properties"]["status"] for f in out["features"]]


def test_two_robots_share_one_aisle_under_lanes_where_the_thesis_discards_one():
    thesis = nipath.plan_json(dict(AISLE, strategy="thesis"))
    lanes = nipath.plan_json(AISLE)
    assert thesis["summary"]["verified"] and lanes["summary"]["verified"]
    assert sorted(statuses(thesis)) == ["discarded", "planned"]
    assert statuses(lanes) == ["planned", "planned"]
    a, b = (path_line(f["properties"]) for f in lanes["features"])
    aisle = shapely.box(40, 0, 50, 10)
    assert a.intersects(aisle) and b.intersects(aisle)


@pytest.mark.parametrize("radius", [0.5, 1.0, 2.0])
def test_a_robot_goes_round_the_end_of_an_earlier_path_within_its_turning_radius(radius):
    body = request(
        [],
        [((0, 0), (8, 0)), ((4, -5), (4, 5))],
        turning_radius=radius,
        order="shortest_first",
    )
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    first, second = (f["properties"] for f in out["features"])
    assert first["priority"] == 0 and statuses(out) == ["planned", "planned"]
    assert second["min_turn_radius"] >= radius * (1 - 1e-9)
    # It goes round an end of the first path, not across it.
    a, b = path_line(first), path_line(second)
    assert not a.intersects(b)
    assert b.bounds[0] < 0 or b.bounds[2] > 8


def test_a_cross_wave_meeting_is_held_by_a_wait_and_caught_without_it():
    # Under the thesis strategy the second robot cannot go round the first: wave 2,
    # which waits at its source for the first to arrive.
    body = request([], [((0, 0), (10, 10)), ((0, 10), (10, 0))], waves=True, strategy="thesis")
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    assert sorted(f["properties"]["wave"] for f in out["features"]) == [1, 2]
    first, second = sorted(out["features"], key=lambda f: f["properties"]["wave"])
    assert first["properties"]["waits"] == []
    (wait,) = second["properties"]["waits"]
    assert wait["robot_id"] == first["id"]
    # it drives up to just before the crossing (half its length), and holds there
    assert 0.0 < wait["at"] < second["properties"]["length"] / 2
    # until the first is past the crossing (at half its length) by the separation
    assert first["properties"]["length"] / 2 < wait["distance"] <= first["properties"]["length"]
    # The wave number alone orders nothing: without the wait the paths cross.
    planted = copy.deepcopy(out)
    for f in planted["features"]:
        f["properties"]["waits"] = []
    verdict = nipath.verify(body, planted)
    assert not verdict.ok and {v.kind for v in verdict.violations} == {"crossing"}
    for f in planted["features"]:
        f["properties"]["wave"] = 1
    assert {v.kind for v in nipath.verify(body, planted).violations} == {"crossing"}


def test_a_path_that_passes_a_robot_standing_still_is_caught():
    # The first robot ends where the second one's straight line passes.
    body = request([], [((0, 0), (5, 0)), ((5, -5), (5, 5))], waves=True, strategy="thesis")
    out = nipath.plan_json(body)
    assert out["summary"]["verified"]
    assert out["features"][0]["properties"]["wave"] == 1
    planted = copy.deepcopy(out)
    second = planted["features"][1]
    second["properties"].update(
        status="planned",
        wave=2,
        segments=[{"type": "line", "points": [[5, -5], [5, 5]]}],
        length=10.0,
        min_turn_radius=None,
    )
    # Waiting for the first to arrive does not help: it is parked on the way.
    first = planted["features"][0]
    second["properties"]["waits"] = [
        {"at": 0.0, "robot_id": first["id"], "distance": first["properties"]["length"]}
    ]
    verdict = nipath.verify(body, planted)
    assert {v.kind for v in verdict.violations} == {"time_collision"}
    # Not waiting, it meets the first path as well.
    second["properties"]["waits"] = []
    kinds = {v.kind for v in nipath.verify(body, planted).violations}
    assert "crossing" in kinds


@settings(max_examples=25)
@given(
    convex_scenes(max_robots=5, footprints=True),
    st.sampled_from(["lanes", "thesis"]),
    st.booleans(),
)
def test_every_plan_verifies_in_every_strategy(body, strategy, waves):
    body = dict(body, strategy=strategy, waves=waves)
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    feats = out["features"]
    waves_used = max((f["properties"]["wave"] or 0 for f in feats), default=0)
    assert out["summary"]["waves"] == waves_used
    # Nothing the planner returns is rejected by the verifier in the first place.
    assert "not_certified" not in {f["properties"]["reason"] for f in feats}, body
    if not waves:
        assert all(f["properties"]["wave"] in (1, None) for f in feats)
    if waves:
        # A robot left over was tried last on a floor where nobody else drove, every
        # other robot standing: at its destination if planned, else at its source.  If
        # it plans alone round those robots (drawn as obstacles a little larger than
        # their disks) at its first attempt, and its path keeps clear of them, it cannot
        # have been left over.
        radius = body.get("robot_radius", 0)
        sep = 2 * radius + body.get("clearance", 0)
        planned = [f["properties"]["status"] == "planned" for f in feats]
        for i, f in enumerate(feats):
            if planned[i]:
                continue
            standing = [
                r["destination"] if planned[j] else r["source"]
                for j, r in enumerate(body["robots"])
                if j != i
            ]
            alone = dict(body, robots=[body["robots"][i]], waves=False)
            if sep > radius:
                rc = (sep - radius) / math.cos(math.pi / 16) * 1.001
                discs = [
                    [[x + rc * math.cos(a * math.pi / 8), y + rc * math.sin(a * math.pi / 8)]
                     for a in range(16)]
                    for x, y in standing
                ]  # fmt: skip
                alone["map"] = dict(body["map"], obstacles=body["map"]["obstacles"] + discs)
            try:
                solo = nipath.plan_json(alone)["features"][0]["properties"]
            except nipath.InputError:
                continue  # a disc over its own endpoint: it could not leave
            if solo["status"] != "planned" or solo["attempts"] > 1:
                continue
            path = path_line(solo)
            if all(path.distance(shapely.Point(p)) > sep + 1e-6 for p in standing):
                raise AssertionError(f"robot {f['id']} plans alone but waves left it over")


@settings(max_examples=100)
@given(convex_scenes(max_robots=5, footprints=True), st.booleans())
def test_every_plan_verifies_without_bounds(body, waves):
    # Without bounds the roadmap's grids span a box that grows, and are drawn again,
    # when corridors or waypoints leave it.
    body = dict(body, waves=waves, map={"obstacles": body["map"]["obstacles"]})
    try:
        out = nipath.plan_json(body)
    except nipath.InputError:
        return  # (an endpoint on the old bounds may now be too near nothing: fine)
    assert out["summary"]["verified"], out["summary"]["violations"]
    assert "not_certified" not in {f["properties"]["reason"] for f in out["features"]}


@settings(max_examples=10)
@given(convex_scenes(max_robots=5), st.sampled_from(["lanes", "thesis"]), st.booleans())
def test_same_request_same_bytes_in_every_strategy(body, strategy, waves):
    body = dict(body, strategy=strategy, waves=waves)
    a = orjson.dumps(strip_timings(nipath.plan_json(copy.deepcopy(body))))
    b = orjson.dumps(strip_timings(nipath.plan_json(copy.deepcopy(body))))
    assert a == b


@pytest.mark.parametrize(
    ("field", "value"), [("strategy", "fast"), ("order", "random"), ("waves", "yes")]
)
def test_bad_strategy_order_or_waves_is_an_input_error(field, value):
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(dict(AISLE, **{field: value}))
    assert err.value.location == field


def test_a_path_grazing_a_robot_standing_at_exactly_the_separation_is_not_returned():
    # r0's straight line passes r1's source at exactly 2 * robot_radius: allowed, to the
    # tolerance, and the planner and the verifier must agree on it.
    body = request([], [((8, 3), (2, 3)), ((5, 2), (2, 8))], robot_radius=0.5, strategy="lanes")
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    assert "not_certified" not in {f["properties"]["reason"] for f in out["features"]}


@pytest.mark.parametrize("strategy", ["thesis", "lanes"])
def test_waves_go_round_a_robot_standing_near_the_straight_line(strategy):
    # Found by a stress run: in wave 2 robot a stands at its destination, 0.3 from b's
    # straight line.  The thesis graph had no node round it, so b was discarded with
    # no_path although it plans alone and there is room all round.
    body = {
        "map": {"obstacles": [], "bounds": [0, 0, 100, 30]},
        "robots": [
            {"id": "a", "source": [2, 17], "destination": [95, 10]},
            {"id": "b", "source": [2, 20], "destination": [98, 10]},
        ],
        "robot_radius": 0.3,
        "strategy": strategy,
        "waves": True,
    }
    out = nipath.plan_json(body)
    props = {f["id"]: f["properties"] for f in out["features"]}
    assert out["summary"]["verified"]
    assert props["a"]["status"] == props["b"]["status"] == "planned", props
    assert {props["a"]["wave"], props["b"]["wave"]} <= {1, 2}
    if strategy == "thesis":
        # Wave 1 is the thesis's, bit for bit: it plans only a.
        assert (props["a"]["wave"], props["b"]["wave"]) == (1, 2)
