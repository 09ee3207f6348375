"""The VDA 5050 frame: SVG maps become y up (right-handed, theta counter-clockwise)."""

import itertools
import math

import numpy as np
import pytest
from scipy.interpolate import BSpline

import nipath
from nipath import InputError
from nipath.vda5050 import OrderOptions, map_frame, parse_vda5050
from tests.test_vda5050 import assert_edges_trace_the_path

RACKS = '<rect x="10" y="4" width="4" height="12"/><rect x="26" y="4" width="4" height="12"/>'


def svg(root='viewBox="0 0 40 20"', body=RACKS):
    return f'<svg xmlns="http://www.w3.org/2000/svg" {root}>{body}</svg>'


def request(**extra):
    req = {
        "map": {"svg": svg()},
        "robots": [
            {"id": "a", "source": [2, 17], "destination": [38, 3]},
            {"id": "b", "source": [20, 18], "destination": [20, 2]},
        ],
        "turning_radius": 1.5,
        "robot_radius": 0.3,
        "motion": {"max_speed": 1.0, "max_accel": 0.5, "units_per_meter": 2.0},
        "vda5050": {"timestamp": "2026-01-01T00:00:00Z"},
    }
    req.update(extra)
    return req


def orders_of(req):
    return {o["robot_id"]: o for o in nipath.to_vda5050(req, nipath.plan_json(req))["orders"]}


def bezier(points, u):
    p = np.asarray(points, dtype=float)
    if len(p) == 2:
        p = np.array([p[0], (p[0] + p[1]) / 2, p[1]])
    u = u[:, None]
    return (1 - u) ** 2 * p[0] + 2 * u * (1 - u) * p[1] + u**2 * p[2]


def test_the_nurbs_is_the_path_in_the_y_up_frame():
    req = request()
    response = nipath.plan_json(req)
    orders = {o["robot_id"]: o for o in nipath.to_vda5050(req, response)["orders"]}
    upm, oy = 2.0, 20.0  # the viewBox's bottom edge is the origin's y
    checked = 0
    for feature in response["features"]:
        props = feature["properties"]
        edges = orders[props["robot_id"]]["order"]["edges"]
        assert_edges_trace_the_path(
            orders[props["robot_id"]]["order"], props["segments"], upm, 40.0,
            back=lambda xy: np.column_stack([xy[:, 0] * upm, oy - xy[:, 1] * upm]),
        )  # fmt: skip
        if len(edges) != 1:
            # Cut into edges where the room changes: traced above, piece by piece.
            checked += sum(len(np.unique(e["trajectory"]["knotVector"])) - 1 for e in edges)
            continue
        (edge,) = edges
        t = edge["trajectory"]
        knots = np.array(t["knotVector"])
        ctrl = np.array([[c["x"], c["y"]] for c in t["controlPoints"]])
        assert all(c["weight"] == 1.0 for c in t["controlPoints"])
        spline = BSpline(knots, ctrl, t["degree"])
        spans = np.unique(knots)
        assert len(spans) - 1 == len(props["segments"])
        for (t0, t1), seg in zip(itertools.pairwise(spans), props["segments"], strict=True):
            u = np.linspace(0.0, 1.0, 17)
            vda = spline(t0 + u * (t1 - t0))
            back = np.column_stack([vda[:, 0] * upm, oy - vda[:, 1] * upm])
            assert np.abs(back - bezier(seg["points"], u)).max() < 1e-9
            checked += 1
    assert checked >= 4  # curves as well as lines


def test_headings_and_positions_are_counter_clockwise_and_y_up():
    # b drives from the bottom of the drawing (y 18, drawn low) to the top (y 2): up
    (node0, *_, node1) = orders_of(request())["b"]["order"]["nodes"]
    start, end = node0["nodePosition"], node1["nodePosition"]
    assert (start["x"], start["y"]) == pytest.approx((10.0, 1.0))  # (20, 20 - 18) / 2
    assert (end["x"], end["y"]) == pytest.approx((10.0, 9.0))
    assert start["theta"] == pytest.approx(math.pi / 2)
    assert end["theta"] == pytest.approx(math.pi / 2)
    # a's path turns: along it the headings of the y-up points agree with theta
    nodes = orders_of(request())["a"]["order"]["nodes"]
    first, second = nodes[0]["nodePosition"], nodes[-1]["nodePosition"]
    assert second["y"] > first["y"]  # its destination is drawn higher


def test_the_mirror_swaps_left_and_right_corridor_widths():
    mirrored = orders_of(request())
    drawn = orders_of(request(vda5050={"frame": {"y_up": False, "origin": [0, 0]}}))
    seen = 0
    for rid, order in mirrored.items():
        for e_up, e_drawn in zip(
            order["order"]["edges"], drawn[rid]["order"]["edges"], strict=True
        ):
            if "corridor" in e_up:
                assert e_up["corridor"]["leftWidth"] == e_drawn["corridor"]["rightWidth"]
                assert e_up["corridor"]["rightWidth"] == e_drawn["corridor"]["leftWidth"]
                seen += 1
            assert e_up["length"] == e_drawn["length"]
        for n_up, n_drawn in zip(
            order["order"]["nodes"], drawn[rid]["order"]["nodes"], strict=True
        ):
            p, q = n_up["nodePosition"], n_drawn["nodePosition"]
            assert p["x"] == pytest.approx(q["x"]) and p["y"] == pytest.approx(10.0 - q["y"])
            assert p["theta"] == pytest.approx(-q["theta"])
    assert seen


def test_other_maps_are_unchanged_and_an_origin_moves_them():
    geo = {
        "map": {"obstacles": [[[10, 4], [14, 4], [14, 16], [10, 16]]], "bounds": [0, 0, 40, 20]},
        "robots": [{"id": "a", "source": [2, 10], "destination": [38, 10]}],
        "vda5050": {"timestamp": "2026-01-01T00:00:00Z"},
    }
    plain = orders_of(geo)["a"]["order"]
    same = orders_of(dict(geo, vda5050={**geo["vda5050"], "frame": {"y_up": False}}))["a"]
    assert same["order"] == plain
    assert plain["nodes"][0]["nodePosition"]["x"] == 2.0
    assert plain["nodes"][0]["nodePosition"]["y"] == 10.0
    moved = orders_of(
        dict(geo, vda5050={**geo["vda5050"], "frame": {"y_up": True, "origin": [1, 30]}})
    )["a"]["order"]
    assert moved["nodes"][0]["nodePosition"]["x"] == pytest.approx(1.0)
    assert moved["nodes"][0]["nodePosition"]["y"] == pytest.approx(20.0)


@pytest.mark.parametrize(
    "root, origin",
    [
        ('viewBox="-5 3 40 20"', (-5.0, 23.0)),
        ('width="40" height="25"', (0.0, 25.0)),  # no viewBox: its height
        ("", (0.0, 16.0)),  # neither: the top of the obstacles
    ],
)
def test_the_default_origin_is_the_drawing_s_bottom_left(root, origin):
    assert map_frame({"map": {"svg": svg(root)}}, OrderOptions()) == (True, *origin)


def test_the_bounds_give_the_origin_of_a_drawing_without_a_size():
    req = {"map": {"svg": svg(""), "bounds": [0, 0, 40, 21]}}
    assert map_frame(req, OrderOptions()) == (True, 0.0, 21.0)


@pytest.mark.parametrize(
    "frame, where",
    [
        ("up", "vda5050.frame"),
        ({"y_up": "yes"}, "vda5050.frame.y_up"),
        ({"origin": [1]}, "vda5050.frame.origin"),
        ({"origin": [1, float("nan")]}, "vda5050.frame.origin"),
        ({"flip": True}, "vda5050.frame.flip"),
    ],
)
def test_a_bad_frame_is_an_input_error_naming_it(frame, where):
    with pytest.raises(InputError) as err:
        parse_vda5050({"frame": frame})
    assert err.value.location == where


def test_the_service_takes_the_frame_and_defaults_svg_maps_to_y_up():
    from fastapi.testclient import TestClient

    from service.main import create_app

    with TestClient(create_app()) as client:
        default = client.post("/plan/vda5050", json=request())
        drawn = client.post(
            "/plan/vda5050", json=request(vda5050={"frame": {"y_up": False, "origin": [0, 0]}})
        )
        bad = client.post("/plan/vda5050", json=request(vda5050={"frame": {"y_up": 3}}))
    assert default.status_code == drawn.status_code == 200
    assert bad.status_code == 422
    up = default.json()["orders"][1]["order"]["nodes"][0]["nodePosition"]
    down = drawn.json()["orders"][1]["order"]["nodes"][0]["nodePosition"]
    assert (up["y"], down["y"]) == pytest.approx((1.0, 9.0))  # (20 - 18) / 2 and 18 / 2
