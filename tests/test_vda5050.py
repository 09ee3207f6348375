"""VDA 5050 orders: schema, exact NURBS (checked with scipy), lengths, corridors, options."""

import copy
import itertools
import json
import math
import re
from datetime import UTC, datetime
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from scipy.interpolate import BSpline

import nipath
from nipath.cli import demo_request
from nipath.motion import pieces_from_segments
from nipath.vda5050 import parse_vda5050, to_vda5050
from tests.scenes import convex_scenes, request

# The VDA 5050 2.1.0 order schema, as published (MIT licence, next to it).
SCHEMA = json.loads((Path(__file__).parent / "data" / "vda5050" / "order.schema.json").read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA, format_checker=jsonschema.FormatChecker())
ISO = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z$")


def demo(**extra):
    req = demo_request()
    req["motion"] = {"max_speed": 1.5, "max_accel": 0.5, "units_per_meter": 2.0}
    req.update(extra)
    return req


@pytest.fixture(scope="module")
def demo_orders():
    req = demo(
        vda5050={
            "manufacturer": "acme",
            "serial_numbers": {"tug-1": "AGV-0001"},
            "map_id": "hall-3",
            "order_id_prefix": "job-17-",
        }
    )
    out = nipath.plan_json(req)
    return req, out, to_vda5050(req, out)


def evaluate_nurbs(trajectory):
    knots = np.array(trajectory["knotVector"])
    cps = np.array([[p["x"], p["y"]] for p in trajectory["controlPoints"]])
    assert all(p["weight"] == 1.0 for p in trajectory["controlPoints"])
    return knots, BSpline(knots, cps, trajectory["degree"], extrapolate=False)


def assert_nurbs_matches(trajectory, segments, upm, scale):
    knots, spline = evaluate_nurbs(trajectory)
    # The piece boundaries are the distinct interior knots (each doubled).
    bounds = np.unique(knots)
    assert len(bounds) == len(segments) + 1
    for k, seg in enumerate(segments):
        p = np.array(seg["points"], dtype=float)
        if seg["type"] == "line":
            p = np.array([p[0], (p[0] + p[1]) / 2, p[1]])
        tau = np.linspace(0.0, 1.0, 200)
        u = bounds[k] + tau * (bounds[k + 1] - bounds[k])
        u[-1] = np.nextafter(bounds[k + 1], bounds[k])  # stay inside the piece's span
        tau = (u - bounds[k]) / (bounds[k + 1] - bounds[k])
        s = 1 - tau[:, None]
        bezier = s * s * p[0] + 2 * s * tau[:, None] * p[1] + tau[:, None] ** 2 * p[2]
        got = spline(u) * upm
        assert np.max(np.hypot(*(got - bezier).T)) <= 1e-9 * scale


def _exact_line(segments, per_piece=4000):
    pts = []
    for seg in segments:
        p = np.array(seg["points"], dtype=float)
        if len(p) == 2:
            p = np.array([p[0], (p[0] + p[1]) / 2, p[1]])
        t = np.linspace(0.0, 1.0, per_piece)[:, None]
        pts.append((1 - t) ** 2 * p[0] + 2 * t * (1 - t) * p[1] + t * t * p[2])
    return shapely.LineString(np.concatenate(pts))


def assert_edges_trace_the_path(order, segments, upm, scale, back=None):
    """Every edge's NURBS lies on the exact path, the edges join exactly and in order.

    An order is cut into edges at holds, at the distances others wait for and where the
    room beside the path changes; a single edge is checked piece by piece
    (:func:`assert_nurbs_matches`), several by their points' distance to the path.
    """
    edges = order["edges"]
    if len(edges) == 1 and back is None:
        assert_nurbs_matches(edges[0]["trajectory"], segments, upm, scale)
    back = back or (lambda xy: xy * upm)
    line = _exact_line(segments)
    start = np.array(segments[0]["points"][0], dtype=float)
    end = np.array(segments[-1]["points"][-1], dtype=float)
    prev = None
    for k, edge in enumerate(edges):
        assert edge["sequenceId"] == 2 * k + 1
        if k:
            assert edge["startNodeId"] == edges[k - 1]["endNodeId"]
        cps = np.array([[c["x"], c["y"]] for c in edge["trajectory"]["controlPoints"]])
        if prev is not None:
            assert cps[0].tolist() == prev.tolist()  # the pieces join exactly
        prev = cps[-1]
        _, spline = evaluate_nurbs(edge["trajectory"])
        u = np.linspace(0.0, 1.0, 300)
        u[-1] = np.nextafter(1.0, 0.0)
        got = back(spline(u))
        assert shapely.distance(shapely.points(got), line).max() <= 1e-6 * scale
    first = back(np.array([[c["x"], c["y"]] for c in edges[0]["trajectory"]["controlPoints"]]))
    assert np.hypot(*(first[0] - start)) <= 1e-9 * scale
    assert np.hypot(*(back(prev[None, :])[0] - end)) <= 1e-9 * scale
    total = sum(e["length"] for e in edges) * upm
    assert total == pytest.approx(line.length, rel=1e-6)


def test_every_order_validates_against_the_vda5050_schema(demo_orders):
    _, _, out = demo_orders
    assert out["orders"]
    for entry in out["orders"]:
        VALIDATOR.validate(entry["order"])
        assert ISO.match(entry["order"]["timestamp"])


def test_the_nurbs_is_the_exact_path(demo_orders):
    _, body, out = demo_orders
    by_id = {f["id"]: f for f in body["features"]}
    scale = 100.0  # the demo map's extent
    for entry in out["orders"]:
        segs = by_id[entry["robot_id"]]["properties"]["segments"]
        assert_edges_trace_the_path(entry["order"], segs, 2.0, scale)


def test_the_knot_vector_has_the_size_the_schema_says(demo_orders):
    _, body, out = demo_orders
    by_id = {f["id"]: f for f in body["features"]}
    for entry in out["orders"]:
        edges = entry["order"]["edges"]
        n = len(by_id[entry["robot_id"]]["properties"]["segments"])
        # Cut into edges, a piece cut in two counts in both.
        assert n <= sum(len(np.unique(e["trajectory"]["knotVector"])) - 1 for e in edges)
        for edge in edges:
            traj = edge["trajectory"]
            spans = len(np.unique(traj["knotVector"])) - 1
            assert len(traj["controlPoints"]) == 2 * spans + 1
            assert len(traj["knotVector"]) == len(traj["controlPoints"]) + traj["degree"] + 1
            knots = traj["knotVector"]
            assert knots[:3] == [0.0, 0.0, 0.0] and knots[-3:] == [1.0, 1.0, 1.0]
            assert all(a <= b for a, b in itertools.pairwise(knots))
            assert knots[3:-3:2] == knots[4:-3:2]  # each boundary knot is doubled


def test_edge_length_and_nodes_are_in_metres(demo_orders):
    _, body, out = demo_orders
    by_id = {f["id"]: f for f in body["features"]}
    for entry in out["orders"]:
        feat = by_id[entry["robot_id"]]
        order = entry["order"]
        edges = order["edges"]
        total = sum(e["length"] for e in edges)
        assert total == pytest.approx(feat["properties"]["length"] / 2.0, rel=1e-12)
        assert all(e["maxSpeed"] == 1.5 for e in edges)
        src, dst = order["nodes"][0], order["nodes"][-1]
        segs = feat["properties"]["segments"]
        first, last = np.array(segs[0]["points"]), np.array(segs[-1]["points"])
        assert [src["nodePosition"]["x"], src["nodePosition"]["y"]] == pytest.approx(
            list(first[0] / 2.0)
        )
        assert [dst["nodePosition"]["x"], dst["nodePosition"]["y"]] == pytest.approx(
            list(last[-1] / 2.0)
        )
        head0 = math.atan2(*(first[1] - first[0])[::-1])
        head1 = math.atan2(*(last[-1] - last[-2])[::-1])
        assert src["nodePosition"]["theta"] == pytest.approx(head0)
        assert dst["nodePosition"]["theta"] == pytest.approx(head1)
        assert edges[0]["startNodeId"] == src["nodeId"]
        assert edges[-1]["endNodeId"] == dst["nodeId"]
        seq = [n["sequenceId"] for n in order["nodes"]] + [e["sequenceId"] for e in edges]
        assert sorted(seq) == list(range(2 * len(edges) + 1))


def walled_in():
    """Three robots; the middle one's destination is inside a closed ring of walls."""
    ring = [
        [[40, 40], [60, 40], [60, 42], [40, 42]],
        [[40, 58], [60, 58], [60, 60], [40, 60]],
        [[40, 40], [42, 40], [42, 60], [40, 60]],
        [[58, 40], [60, 40], [60, 60], [58, 60]],
    ]
    req = request(ring, [((5, 5), (95, 5)), ((5, 12), (50, 50)), ((5, 95), (95, 95))])
    req["map"]["bounds"] = [0, 0, 100, 100]
    req["motion"] = {"max_speed": 1.0, "max_accel": 0.5}
    return req


def test_discarded_robots_get_no_order():
    req = walled_in()
    body = nipath.plan_json(req)
    out = to_vda5050(req, body)
    status = {f["id"]: f["properties"]["status"] for f in body["features"]}
    assert status == {"r0": "planned", "r1": "discarded", "r2": "planned"}
    assert [e["robot_id"] for e in out["orders"]] == [
        k for k, v in status.items() if v == "planned"
    ]
    assert [d["robot_id"] for d in out["discarded"]] == [
        k for k, v in status.items() if v == "discarded"
    ]
    assert all(d["reason"] for d in out["discarded"])


def test_order_fields_come_from_the_request(demo_orders):
    _, body, out = demo_orders
    timing = {f["id"]: f["properties"] for f in body["features"]}
    for entry in out["orders"]:
        order, rid = entry["order"], entry["robot_id"]
        assert order["manufacturer"] == "acme"
        assert order["serialNumber"] == ("AGV-0001" if rid == "tug-1" else rid)
        assert order["orderId"] == f"job-17-{rid}"
        assert order["version"] == "2.1.0"
        assert {n["nodePosition"]["mapId"] for n in order["nodes"]} == {"hall-3"}
        assert entry["wave"] == (timing[rid].get("wave") or 1)
        assert entry["start_s"] == timing[rid]["start_s"]
        assert entry["duration_s"] == timing[rid]["duration_s"]


def test_same_plan_same_orders_outside_the_timestamp():
    req = demo()
    body = nipath.plan_json(req)
    a, b = to_vda5050(req, body), to_vda5050(copy.deepcopy(req), copy.deepcopy(body))
    for out in (a, b):
        for entry in out["orders"]:
            stamp = entry["order"].pop("timestamp")
            age = datetime.now(UTC) - datetime.fromisoformat(stamp)
            assert 0 <= age.total_seconds() < 60
    assert a == b
    fixed = to_vda5050({**req, "vda5050": {"timestamp": "2026-03-11T11:40:03.12Z"}}, body)
    assert {e["order"]["timestamp"] for e in fixed["orders"]} == {"2026-03-11T11:40:03.12Z"}


def test_without_motion_there_is_no_max_speed_and_no_timing():
    req = demo()
    del req["motion"]
    out = to_vda5050(req, nipath.plan_json(req))
    for entry in out["orders"]:
        VALIDATOR.validate(entry["order"])
        assert "maxSpeed" not in entry["order"]["edges"][0]
        assert entry["start_s"] is None and entry["duration_s"] is None


def walls(robots, **opts):
    """A corridor: bounds, walls below y=-5 and above y=5."""
    obstacles = [
        [[-10, -10], [40, -10], [40, -5], [-10, -5]],
        [[-10, 5], [40, 5], [40, 10], [-10, 10]],
    ]
    req = request(obstacles, robots, **opts)
    req["map"]["bounds"] = [-10, -10, 40, 10]
    return req


def corridor(out, rid):
    entry = next(e for e in out["orders"] if e["robot_id"] == rid)
    return entry["order"]["edges"][0].get("corridor")


def test_corridor_of_a_straight_robot_between_walls():
    req = walls([((0, 1), (30, 1))], robot_radius=0.5)
    out = to_vda5050(req, nipath.plan_json(req))
    c = corridor(out, "r0")
    # Left (towards +y): 4 to the wall, less the radius; right: 6 less the radius.
    h = 50 / 64  # the sample spacing: the map's extent / 64
    assert 3.5 - h <= c["leftWidth"] <= 3.5
    assert 5.5 - h <= c["rightWidth"] <= 5.5
    assert c["corridorRefPoint"] == "KINEMATICCENTER"


def test_corridor_splits_the_gap_to_another_robot_of_the_same_wave():
    req = walls([((0, 2), (30, 2)), ((0, -2), (30, -2))], robot_radius=0.5, clearance=0.2)
    body = nipath.plan_json(req)
    assert body["summary"]["planned"] == 2
    h = 50 / 64
    out = to_vda5050(req, body)
    # 4 apart, footprints 2 * 0.5 + 0.2: each may take half of the remaining 2.8.
    for rid, side in (("r0", "rightWidth"), ("r1", "leftWidth")):
        assert 1.4 - 1.5 * h <= corridor(out, rid)[side] <= 1.4
    # Ordered by waits, a robot of another wave may drive at the same time: the gap
    # stays split whatever the wave.
    body["features"][1]["properties"]["wave"] = 2
    out = to_vda5050(req, body)
    assert 1.4 - 1.5 * h <= corridor(out, "r0")["rightWidth"] <= 1.4
    # A body from before waits keeps its waves apart: their paths do not narrow each
    # other, but r1 waits at its source while r0 drives: r0 keeps the full separation.
    for f in body["features"]:
        del f["properties"]["waits"]
    out = to_vda5050(req, body)
    assert 2.8 - h <= corridor(out, "r0")["rightWidth"] <= 2.8
    # And r0 has arrived when r1 drives: r1's room is up to r0's destination.
    assert 2.8 - h <= corridor(out, "r1")["leftWidth"] <= 2.8


def test_corridor_keeps_off_a_robot_parked_at_its_source():
    req = walled_in()
    req["robot_radius"] = 1.0
    body = nipath.plan_json(req)
    out = to_vda5050(req, body)
    # r1 (discarded) stands at (5, 12), 7 above r0's start: no corridor may bring r0 or r2
    # nearer than 2 to it.
    for rid in ("r0", "r2"):
        feat = next(f for f in body["features"] if f["id"] == rid)
        c = corridor(out, rid)
        path = shapely.LineString(feat["geometry"]["coordinates"])
        for side, width in ((1, c["leftWidth"]), (-1, c["rightWidth"])):
            band = shapely.buffer(path, side * width, single_sided=True)
            assert shapely.distance(band, shapely.Point(5, 12)) >= 2.0 - 1e-9
    assert 5.0 - 100 / 64 <= corridor(out, "r0")["leftWidth"] <= 5.0


def test_no_corridor_rather_than_one_of_zero_width():
    # A robot in a slot a hair wider than itself: no room to speak of on either side.
    # (The map is 300 wide: samples 300 / 64 apart take half that of room each side.)
    lo, hi = -1.5, 1.5
    obstacles = [
        [[-50, -50], [250, -50], [250, lo], [-50, lo]],
        [[-50, hi], [250, hi], [250, 50], [-50, 50]],
    ]
    req = request(obstacles, [((0, 0), (200, 0))], robot_radius=1.0)
    req["map"]["bounds"] = [-50, -50, 250, 50]
    out = to_vda5050(req, nipath.plan_json(req))
    assert corridor(out, "r0") is None
    VALIDATOR.validate(out["orders"][0]["order"])


@settings(max_examples=15, deadline=None)
@given(convex_scenes(radii=(0.5, 2.0), footprints=True))
def test_random_plans_give_valid_exact_orders_and_safe_corridors(body):
    body["motion"] = {"max_speed": 1.0, "max_accel": 0.5, "units_per_meter": 10.0}
    out = nipath.plan_json(body)
    assume(out["summary"]["planned"])
    orders = to_vda5050(body, out)
    problem = nipath.load_problem(body)
    obstacles = shapely.union_all([shapely.Polygon(o) for o in problem.obstacles])
    r = problem.options.robot_radius
    by_id = {f["id"]: f for f in out["features"]}
    assert len(orders["orders"]) == out["summary"]["planned"]
    for entry in orders["orders"]:
        VALIDATOR.validate(entry["order"])
        feat = by_id[entry["robot_id"]]
        order = entry["order"]
        assert_edges_trace_the_path(order, feat["properties"]["segments"], 10.0, 100.0)
        total = sum(e["length"] for e in order["edges"]) * 10.0
        assert total == pytest.approx(feat["properties"]["length"], rel=1e-12)
        for edge in order["edges"]:
            if "corridor" not in edge:
                continue
            # The corridor's edges (offsets of the edge's own stretch by its widths) keep
            # the radius from every obstacle (checked with GEOS, to within the
            # verifier's tolerance).
            _, spline = evaluate_nurbs(edge["trajectory"])
            u = np.linspace(0.0, 1.0, 400)
            u[-1] = np.nextafter(1.0, 0.0)
            stretch = shapely.LineString(spline(u) * 10.0)
            for side, width in (
                (1, edge["corridor"]["leftWidth"]),
                (-1, edge["corridor"]["rightWidth"]),
            ):
                if width <= 0:
                    continue
                band = shapely.buffer(stretch, side * width * 10.0, single_sided=True)
                if not obstacles.is_empty:
                    assert shapely.distance(band, obstacles) >= r - 1e-6 * 100.0


def test_an_unverified_plan_gives_no_orders():
    req = demo()
    body = nipath.plan_json(req)
    body["summary"]["verified"] = False
    with pytest.raises(ValueError, match="not verified"):
        to_vda5050(req, body)


@pytest.mark.parametrize(
    ("options", "location"),
    [
        ({"serial_numbers": {"nobody": "x"}}, "vda5050.serial_numbers.nobody"),
        ({"serial_numbers": {"tug-1": 7}}, "vda5050.serial_numbers.tug-1"),
        ({"serial_numbers": ["tug-1"]}, "vda5050.serial_numbers"),
        ({"manufacturer": 3}, "vda5050.manufacturer"),
        ({"map_id": None}, "vda5050.map_id"),
        ({"timestamp": "yesterday"}, "vda5050.timestamp"),
        ({"timestamp": "2026-03-11T11:40:03"}, "vda5050.timestamp"),
        ({"headerId": 3}, "vda5050.headerId"),
        ("acme", "vda5050"),
    ],
)
def test_invalid_vda5050_options_are_refused_before_planning(monkeypatch, options, location):
    def no_planning(*args, **kwargs):
        raise AssertionError("planned an invalid request")

    monkeypatch.setattr("nipath.api.plan", no_planning)
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(demo(vda5050=options))
    assert err.value.location == location


def test_parse_defaults():
    opts = parse_vda5050(None)
    assert (opts.manufacturer, opts.map_id, opts.order_id_prefix) == ("nipath", "map", "nipath-")
    assert opts.timestamp is None and dict(opts.serial_numbers) == {}


def test_pieces_from_segments_round_trip(demo_orders):
    _, body, _ = demo_orders
    for f in body["features"]:
        if f["properties"]["status"] == "planned":
            pieces = pieces_from_segments(f["properties"]["segments"])
            total = math.fsum(p.length() for p in pieces)
            assert total == pytest.approx(f["properties"]["length"], rel=1e-12)


def test_the_service_answers_orders(tmp_path):
    from tests.service.conftest import make_client

    req = demo(vda5050={"manufacturer": "acme", "timestamp": "2026-03-11T11:40:03.12Z"})
    with make_client() as client:
        res = client.post("/plan/vda5050", json=req)
        assert res.status_code == 200, res.text
        assert res.headers["content-type"].startswith("application/json")
        out = res.json()
        bad = client.post("/plan/vda5050", json=demo(vda5050={"serial_numbers": {"x": "1"}}))
        slow = client.post("/plan", json={**req, "motion": {"max_speed": 0, "max_accel": 1}})
    body = nipath.plan_json(req)
    assert out == to_vda5050(req, body)
    for entry in out["orders"]:
        VALIDATOR.validate(entry["order"])
    assert bad.status_code == 422
    assert bad.json()["errors"][0]["location"] == "vda5050.serial_numbers.x"
    assert slow.status_code == 422
    assert slow.json()["errors"][0]["location"] == "motion.max_speed"


def test_the_cli_writes_orders(tmp_path, capsys):
    from nipath.cli import main

    src = tmp_path / "req.json"
    src.write_text(json.dumps(demo()))
    out = tmp_path / "orders.json"
    assert main(["plan", str(src), "-o", str(tmp_path / "plan.json"), "--vda5050", str(out)]) == 0
    orders = json.loads(out.read_text())
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert len(orders["orders"]) == plan["summary"]["planned"]
    for entry in orders["orders"]:
        VALIDATOR.validate(entry["order"])


def test_the_fleet_example_of_the_readme():
    req = json.loads((Path(__file__).resolve().parents[1] / "examples" / "fleet.json").read_text())
    body = nipath.plan_json(req)
    assert body["summary"]["verified"] and body["summary"]["makespan_s"] > 0
    out = to_vda5050(req, body)
    assert len(out["orders"]) == body["summary"]["planned"] >= 2
    for entry in out["orders"]:
        VALIDATOR.validate(entry["order"])
        assert entry["order"]["serialNumber"] == req["vda5050"]["serial_numbers"][entry["robot_id"]]
        assert entry["order"]["manufacturer"] == "acme"


def test_piece_boundaries_sit_at_their_fraction_of_the_length(demo_orders):
    _, body, out = demo_orders
    by_id = {f["id"]: f for f in body["features"]}
    checked = 0
    for entry in out["orders"]:
        if len(entry["order"]["edges"]) != 1:
            continue  # cut into edges: each edge's knots are its own pieces' fractions
        pieces = pieces_from_segments(by_id[entry["robot_id"]]["properties"]["segments"])
        lengths = np.array([p.length() for p in pieces])
        want = np.cumsum(lengths)[:-1] / lengths.sum()
        knots = entry["order"]["edges"][0]["trajectory"]["knotVector"]
        np.testing.assert_allclose(knots[3:-3:2], want, rtol=1e-12, atol=1e-15)
        assert knots[3:-3:2] == knots[4:-3:2]  # each boundary knot is doubled
        checked += 1
    assert checked


def test_a_hold_is_a_node_the_order_is_released_up_to_and_a_release_says_when():
    # Two robots cross: under timed one holds short of the crossing until the other is
    # past it.  The waiting robot's order has a node at the hold and is released up to
    # it; the other's order has a node at the distance waited for.
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [10, -10], "destination": [10, 10]},
        ],
        "robot_radius": 0.5,
        "strategy": "timed",
        "motion": {"max_speed": 1.0, "max_accel": 0.5},
        "vda5050": {"timestamp": "2026-01-01T00:00:00Z"},
    }
    body = nipath.plan_json(req)
    out = to_vda5050(req, body)
    by = {o["robot_id"]: o for o in out["orders"]}
    waiter = next(f for f in body["features"] if f["properties"]["waits"])
    (wait,) = waiter["properties"]["waits"]
    mine, theirs = by[waiter["id"]], by[wait["robot_id"]]
    for o in (mine, theirs):
        VALIDATOR.validate(o["order"])
        edges = o["order"]["edges"]
        # the split edges join exactly, and their lengths add up
        for e, f in itertools.pairwise(edges):
            assert e["trajectory"]["controlPoints"][-1] == f["trajectory"]["controlPoints"][0]
        total = next(x for x in body["features"] if x["id"] == o["robot_id"])
        assert sum(e["length"] for e in edges) == pytest.approx(total["properties"]["length"])
    nodes = mine["order"]["nodes"]
    assert [n["released"] for n in nodes] == [True, True, False]
    assert [e["released"] for e in mine["order"]["edges"]] == [True, False]
    hold = nodes[1]["nodePosition"]
    assert math.dist((hold["x"], hold["y"]), (0, 0) if waiter["id"] == "a" else (10, -10)) == (
        pytest.approx(wait["at"])
    )
    (release,) = mine["releases"]
    assert release["node_sequence_id"] == 2
    assert release["after"]["robot_id"] == wait["robot_id"]
    assert release["after"]["distance_m"] == pytest.approx(wait["distance"])
    their_ids = [n["nodeId"] for n in theirs["order"]["nodes"]]
    assert release["after"]["node_id"] in their_ids[1:]
    # the robot waited for is fully released and has no releases of its own
    assert all(n["released"] for n in theirs["order"]["nodes"]) and theirs["releases"] == []


def test_a_crossing_held_by_a_wait_does_not_narrow_the_corridors():
    # Under timed b holds short of the crossing until a is past it: b past its hold
    # never meets a short of the distance waited for, and a there never meets b past
    # its hold, so those stretches do not narrow each other's corridors.  Heeding
    # every stretch of the other path instead leaves no corridor at the crossing (a
    # ray along the other path hits it at once); what is left narrows the corridor
    # towards where b waits, half the gap to it.
    req = {
        "map": {"obstacles": [], "bounds": [-15, -15, 35, 15]},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [10, -10], "destination": [10, 10]},
        ],
        "robot_radius": 0.5,
        "strategy": "timed",
        "motion": {"max_speed": 1.0, "max_accel": 0.5},
    }
    body = nipath.plan_json(req)
    (hold,) = body["features"][1]["properties"]["waits"]
    out = to_vda5050(req, body)
    for entry in out["orders"]:
        edges = entry["order"]["edges"]
        assert edges and all("corridor" in e for e in edges), entry["robot_id"]
        least = min(min(e["corridor"]["leftWidth"], e["corridor"]["rightWidth"]) for e in edges)
        assert least >= 0.2, entry["robot_id"]
    # a's corridor at the crossing keeps half the gap from b held at (10, -2.04): a
    # robot of radius 0.5 drives there (gap 1), so at most (2.04 - 1) / 2 to the right.
    crossing = next(
        e for e in out["orders"][0]["order"]["edges"]
        if e["startNodeId"] != "a:source" and e["endNodeId"] != "a:destination"
        and e["length"] > 5.0
    )  # fmt: skip
    assert crossing["corridor"]["rightWidth"] <= (10.0 - hold["at"] - 1.0) / 2.0 + 1e-9


def test_edges_are_cut_where_the_room_beside_the_path_changes():
    # The warehouse example: one robot's path runs along racks (little room) and
    # across open floor (much): its order is cut into edges of their own corridors.
    req = json.loads(
        (Path(__file__).parents[1] / "examples" / "warehouse-request.json").read_text()
    )
    req["motion"] = {"max_speed": 1.0, "max_accel": 0.5}
    body = nipath.plan_json(req)
    out = to_vda5050(req, body)
    edges = [e for o in out["orders"] for e in o["order"]["edges"]]
    assert len(edges) > len(out["orders"])  # cut beyond holds (this plan has none)
    with_room = [e for e in edges if "corridor" in e]
    assert len(with_room) >= len(edges) // 2
    widths = {round(e["corridor"]["leftWidth"] + e["corridor"]["rightWidth"], 6) for e in with_room}
    assert len(widths) > 1  # each edge its own stretch's room
    for entry in out["orders"]:
        VALIDATOR.validate(entry["order"])


def test_a_plan_with_no_robot_planned_gives_no_orders_and_says_why():
    # The only robot's destination is walled in: it is discarded, and the orders are
    # an empty list with the reason (no corridor to trace at all).
    walls = [
        [[4, 4], [6, 4], [6, 4.5], [4, 4.5]],
        [[4, 5.5], [6, 5.5], [6, 6], [4, 6]],
        [[4, 4], [4.5, 4], [4.5, 6], [4, 6]],
        [[5.5, 4], [6, 4], [6, 6], [5.5, 6]],
    ]
    req = {
        "map": {"obstacles": walls, "bounds": [0, 0, 10, 10]},
        "robots": [{"id": "a", "source": [1, 1], "destination": [5, 5]}],
        "robot_radius": 0.1,
    }
    body = nipath.plan_json(req)
    assert body["summary"]["planned"] == 0
    out = to_vda5050(req, body)
    assert out["orders"] == []
    assert [d["robot_id"] for d in out["discarded"]] == ["a"]
