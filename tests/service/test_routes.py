"""In-process tests of every route and every error status (real worker processes)."""

import copy
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import nipath
from nipath.cli import demo_request
from tests.service.conftest import make_client

DEMO = demo_request()
ROOT = Path(__file__).resolve().parents[2]
SVG_MAP = (
    '<svg xmlns="http://www.w3.org/2000/svg" width="100" height="60">'
    '<g transform="translate(40,20)"><rect id="shelf" width="20" height="20"/></g></svg>'
)
SVG_ROBOTS = {
    "robots": [{"id": "a", "source": [10, 30], "destination": [90, 30]}],
    "turning_radius": 2,
}


def without_timings(body):
    body = copy.deepcopy(body)
    body["summary"].pop("timings_ms", None)
    return body


def test_health_and_readiness(client):
    assert client.get("/healthz").json() == {"status": "ok"}
    ready = client.get("/readyz")
    assert ready.status_code == 200 and ready.json()["workers"] == 1


def test_plan_json_equals_the_library(client):
    r = client.post("/plan", json=DEMO)
    assert r.status_code == 200
    assert r.headers["content-type"] == "application/geo+json"
    assert without_timings(r.json()) == without_timings(nipath.plan_json(DEMO))
    assert client.post("/v1/plan", json=DEMO).status_code == 200


def test_request_id_is_echoed_or_generated(client):
    assert (
        client.get("/healthz", headers={"X-Request-ID": "abc-1"}).headers["x-request-id"] == "abc-1"
    )
    assert len(client.get("/healthz").headers["x-request-id"]) == 32


def test_inline_svg_map(client):
    r = client.post("/plan", json={"map": {"svg": SVG_MAP}, **SVG_ROBOTS})
    assert r.status_code == 200, r.text
    feat = r.json()["features"][0]
    assert feat["properties"]["status"] == "planned"
    assert r.json()["summary"]["verified"]


def test_multipart_svg_and_json_maps(client):
    r = client.post(
        "/plan",
        files={
            "map": ("floor.svg", SVG_MAP, "image/svg+xml"),
            "request": ("robots.json", json.dumps(SVG_ROBOTS), "application/json"),
        },
    )
    assert r.status_code == 200, r.text
    assert r.json()["features"][0]["properties"]["status"] == "planned"
    body = {k: v for k, v in DEMO.items() if k != "map"}
    r = client.post(
        "/plan",
        files={
            "map": ("map.json", json.dumps(DEMO["map"])),
            "request": ("r.json", json.dumps(body)),
        },
    )
    assert r.status_code == 200
    assert r.json()["summary"]["robots"] == len(DEMO["robots"])


def test_multipart_without_request_part_names_the_missing_part(client):
    r = client.post("/plan", files={"map": ("map.json", json.dumps(DEMO["map"]))})
    assert r.status_code == 422
    assert r.json()["detail"].startswith("request: the 'request' part is missing")
    assert r.json()["errors"][0]["location"] == "request"


@pytest.mark.parametrize(
    ("accept", "status"),
    [("image/svg+xml", 406), ("application/geo+json", 406), ("application/*", 200), (None, 200)],
)
def test_vda5050_route_honours_accept(client, accept, status):
    headers = {"Accept": accept} if accept else {}
    r = client.post("/plan/vda5050", json=DEMO, headers=headers)
    assert r.status_code == status, r.text
    if status == 406:
        assert r.json()["acceptable"] == ["application/json"]
    else:
        assert r.headers["content-type"].startswith("application/json")
        assert r.json()["orders"]


def test_svg_picture(client):
    r = client.post("/plan", json=DEMO, headers={"Accept": "image/svg+xml"})
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("image/svg+xml")
    root = ET.fromstring(r.content)
    assert root.tag.endswith("svg") and int(root.get("width")) > 640
    title = root.find("{http://www.w3.org/2000/svg}text[@id='title']").text
    assert f"/ {len(DEMO['robots'])} robots planned" in title


def test_discarded_robot_is_not_an_error(client):
    # a wall from bound to bound: nothing can reach the other side
    walled = {
        "map": {"obstacles": [[[4, 0], [6, 0], [6, 10], [4, 10]]], "bounds": [0, 0, 10, 10]},
        "robots": [
            {"id": "walled", "source": [1, 5], "destination": [9, 5]},
            {"id": "free", "source": [1, 1], "destination": [3, 1]},
        ],
    }
    r = client.post("/plan", json=walled)
    assert r.status_code == 200
    props = {f["id"]: f["properties"] for f in r.json()["features"]}
    assert props["walled"]["status"] == "discarded" and props["walled"]["reason"]
    assert props["free"]["status"] == "planned"


def problem_of(r, status):
    assert r.status_code == status, r.text
    assert r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["status"] == status and body["detail"] and body["type"] and body["title"]
    return body


def test_schema_validation_errors_have_locations(client):
    bad = copy.deepcopy(DEMO)
    bad["robots"][3]["source"] = [1, "x"]
    body = problem_of(client.post("/plan", json=bad), 422)
    assert body["errors"][0]["location"] == "robots[3].source[1]"
    bad = copy.deepcopy(DEMO)
    bad["turning_radius"] = -1
    assert (
        problem_of(client.post("/plan", json=bad), 422)["errors"][0]["location"] == "turning_radius"
    )


def test_nan_and_bad_json_are_422(client):
    body = problem_of(
        client.post("/plan", content=b'{"map": NaN}', headers={"content-type": "application/json"}),
        422,
    )
    assert "not valid JSON" in body["detail"]


def test_geometric_errors_from_the_planner_are_422(client):
    bad = copy.deepcopy(DEMO)
    bad["robots"][0]["source"] = [20, 12]
    body = problem_of(client.post("/plan", json=bad), 422)
    assert body["errors"][0]["location"] == "robots[0].source"
    assert "inside map.obstacles[0]" in body["detail"]


def test_unsupported_media_type_is_415(client):
    problem_of(client.post("/plan", content=b"x", headers={"content-type": "text/plain"}), 415)


def test_unknown_route_is_problem_404(client):
    problem_of(client.get("/nope"), 404)


def test_bad_time_budget_is_422(client):
    problem_of(client.post("/plan?time_budget=-3", json=DEMO), 422)


def test_body_over_the_limit_is_413_before_reading():
    with make_client(max_body_bytes=2048) as c:
        big = json.dumps({**DEMO, "pad": "x" * 5000})
        body = problem_of(
            c.post("/plan", content=big, headers={"content-type": "application/json"}), 413
        )
        assert "2048" in body["detail"]

        def chunks():
            for _ in range(10):
                yield b" " * 1000

        problem_of(
            c.post("/plan", content=chunks(), headers={"content-type": "application/json"}), 413
        )


def test_limits_on_robots_and_obstacles():
    with make_client(max_robots=2, max_obstacles=3) as c:
        body = problem_of(c.post("/plan", json=DEMO), 422)
        locations = [e["location"] for e in body["errors"]]
        assert locations == ["robots", "map.obstacles"]


def test_api_keys():
    with make_client(api_keys=["k1", "k2"]) as c:
        assert c.get("/healthz").status_code == 200
        assert c.get("/readyz").status_code == 200
        problem_of(c.post("/plan", json=DEMO), 401)
        problem_of(c.get("/metrics"), 401)
        problem_of(c.post("/plan", json=DEMO, headers={"Authorization": "Bearer nope"}), 401)
        ok = c.post("/plan", json=DEMO, headers={"Authorization": "Bearer k2"})
        assert ok.status_code == 200


def test_metrics_content(client):
    client.post("/plan", json=DEMO)
    text = client.get("/metrics").text
    assert 'nipath_http_requests_total{method="POST",route="/plan",status="200"}' in text
    assert "nipath_http_request_duration_seconds_bucket" in text
    assert 'nipath_plan_duration_seconds_count{outcome="ok"}' in text
    assert "nipath_queue_depth" in text
    assert 'nipath_robots_total{status="planned"}' in text
    assert 'nipath_robots_total{status="discarded"}' in text


def test_openapi_document_matches_the_committed_file(client):
    committed = json.loads((ROOT / "openapi" / "openapi.json").read_text())
    served = client.get("/openapi.json").json()
    assert served == committed, "run: python scripts/export_openapi.py"
    assert client.get("/docs").status_code == 200
    plan = committed["paths"]["/plan"]["post"]
    assert {"200", "401", "413", "415", "422", "500", "503", "504"} <= set(plan["responses"])
    assert plan["requestBody"]["content"]["application/json"]["examples"]


def test_limits_apply_to_svg_maps_once_read():
    with make_client(max_obstacles=1) as c:
        two = SVG_MAP.replace("</svg>", '<rect id="x" x="80" y="0" width="5" height="5"/></svg>')
        body = problem_of(c.post("/plan", json={"map": {"svg": two}, **SVG_ROBOTS}), 422)
        assert "NIPATH_MAX_OBSTACLES" in body["detail"]
        assert c.post("/plan", json={"map": {"svg": SVG_MAP}, **SVG_ROBOTS}).status_code == 200


def test_multipart_svg_takes_bounds_and_units_from_the_request_part(client):
    def post(map_extra, svg=SVG_MAP, name="floor.svg"):
        body = dict(SVG_ROBOTS, map=map_extra) if map_extra is not None else SVG_ROBOTS
        return client.post(
            "/plan",
            files={"map": (name, svg, "image/svg+xml"), "request": ("r.json", json.dumps(body))},
        )

    # Bounds that leave the destination (90, 30) outside: no longer silently dropped.
    r = post({"bounds": [0, 0, 50, 60]})
    assert r.status_code == 422, r.text
    assert r.json()["errors"][0]["location"].startswith("robots[0].destination")
    r = post({"bounds": [0, 0, 100, 60]})
    assert r.status_code == 200 and r.json()["summary"]["planned"] == 1
    # Units: a drawing 100 mm wide over a viewBox 200 wide.  In user units the shelf
    # (y 40 .. 80) is off the robot's straight line at y = 30; in millimetres it is
    # halved onto y 20 .. 40, across it, and the robot goes round.
    mm = (
        '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="60mm" '
        'viewBox="0 0 200 120"><rect x="80" y="40" width="40" height="40"/></svg>'
    )

    def turns(units):
        r = post({"units": units, "bounds": [0, 0, 200, 120]}, svg=mm)
        assert r.status_code == 200, r.text
        return len(r.json()["features"][0]["properties"]["reference_path"]) - 2

    assert turns("user") == 0 and turns("mm") > 0
    # A drawing in both parts, or a JSON map file beside a request map, is refused.
    r = post({"obstacles": []})
    assert r.status_code == 422
    assert r.json()["errors"][0]["location"] == "request.map.obstacles"
    r = post({"bounds": [0, 0, 100, 60]}, svg=json.dumps(DEMO["map"]), name="map.json")
    assert r.status_code == 422
    assert "given twice" in r.json()["detail"]


def test_a_wrong_method_is_a_405_that_says_what_is_allowed(client):
    r = client.put("/plan", json=DEMO)
    assert r.status_code == 405
    assert "POST" in r.headers["allow"]
    assert r.headers["content-type"] == "application/problem+json"
    assert "GET" in client.post("/healthz").headers["allow"]
