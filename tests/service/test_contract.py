"""The HTTP contract a new user meets: OpenAPI that explains itself and whose examples
plan, errors that list every problem, content negotiation, and the offline pages."""

import json
import re
from pathlib import Path

import pytest

import nipath
from nipath.cli import demo_request
from nipath.render import REASON_TEXT
from service.main import negotiate
from tests.service.conftest import make_client

ROOT = Path(__file__).resolve().parents[2]
DOC = json.loads((ROOT / "openapi" / "openapi.json").read_text())
DEMO = demo_request()
SVG_TEXT = (ROOT / "examples" / "warehouse.svg").read_text()


def resolve(schema):
    while "$ref" in schema:
        schema = DOC["components"]["schemas"][schema["$ref"].rsplit("/", 1)[1]]
    return schema


def request_examples():
    body = DOC["paths"]["/plan"]["post"]["requestBody"]["content"]["application/json"]
    found = [(name, ex["value"]) for name, ex in body.get("examples", {}).items()]
    for schema in DOC["components"]["schemas"].values():
        for i, ex in enumerate(schema.get("examples", [])):
            if isinstance(ex, dict) and "robots" in ex and "map" in ex:
                found.append((f"schema-{i}", ex))
    return found


@pytest.mark.parametrize(("name", "example"), request_examples())
def test_every_request_example_in_the_document_plans(name, example):
    out = nipath.plan_json(example)
    assert out["summary"]["planned"] >= 1, name
    assert out["summary"]["verified"] is True, name


def test_there_are_examples_for_each_map_form():
    kinds = set()
    for _, ex in request_examples():
        m = ex["map"]
        kinds.add("svg" if "svg" in m else m.get("type", "obstacles"))
    assert kinds >= {"svg", "FeatureCollection", "obstacles"}


def test_robot_example_is_valid():
    robot = DOC["components"]["schemas"]["Robot"]
    for ex in robot["examples"]:
        assert ex["source"] != ex["destination"]


def fields_of(name):
    return resolve({"$ref": f"#/components/schemas/{name}"})["properties"]


@pytest.mark.parametrize("model", ["PlanRequest", "ObstacleMap", "SvgMap", "GeoJsonMap", "Robot"])
def test_every_request_field_has_a_description(model):
    for field, schema in fields_of(model).items():
        assert len(schema.get("description", "")) > 20, (model, field)


def test_numeric_request_fields_state_units_default_and_bounds():
    props = fields_of("PlanRequest")
    for field in ("turning_radius", "robot_radius", "clearance"):
        text = props[field]["description"]
        assert "map units" in text and "Default" in text and ">= 0" in text, field
        assert props[field]["minimum"] == 0
    assert props["max_attempts"]["minimum"] == 1 and props["max_attempts"]["maximum"] == 10000
    assert props["max_attempts"]["default"] == 40
    for field in ("strategy", "order", "waves"):
        assert field in props


def test_response_schemas_list_status_and_reason_values():
    resp = DOC["paths"]["/plan"]["post"]["responses"]["200"]["content"]["application/geo+json"]
    top = resolve(resp["schema"])
    feature = resolve(top["properties"]["features"]["items"])
    props = resolve(feature["properties"]["properties"])
    assert set(props["properties"]["status"]["enum"]) == {
        "planned", "discarded", "committed", "parked"}  # fmt: skip
    reasons = {v for alt in props["properties"]["reason"]["anyOf"] for v in alt.get("enum", [])}
    assert reasons == set(REASON_TEXT)
    summary = resolve(top["properties"]["summary"])
    assert {"robots", "planned", "discarded", "verified", "violations"} <= set(summary["required"])
    segment = DOC["components"]["schemas"]["Segment"]
    assert set(segment["properties"]["type"]["enum"]) == {"line", "quadratic", "cubic"}


def test_the_document_points_only_inside_the_repository():
    text = json.dumps(DOC)
    assert "SPEC" not in text
    assert "docs/design.md" in text
    assert (ROOT / "docs" / "design.md").exists()


def subset(example, real, where="body"):
    # every value the example shows is in the real answer (floats to 6 digits)
    if isinstance(example, dict):
        for key, value in example.items():
            assert key in real, f"{where}.{key}"
            subset(value, real[key], f"{where}.{key}")
    elif isinstance(example, list):
        assert len(example) == len(real), where
        for i, (a, b) in enumerate(zip(example, real, strict=True)):
            subset(a, b, f"{where}[{i}]")
    elif isinstance(example, float):
        assert example == pytest.approx(real, rel=1e-6), where
    else:
        assert example == real, where


def test_the_example_response_is_the_real_answer_to_its_request():
    content = DOC["paths"]["/plan"]["post"]["responses"]["200"]["content"]
    example = content["application/geo+json"]["example"]
    body = DOC["paths"]["/plan"]["post"]["requestBody"]["content"]["application/json"]
    real = nipath.plan_json(body["examples"]["straight"]["value"])
    example = json.loads(json.dumps(example))
    example["summary"].pop("timings_ms")
    subset(example, real)
    assert example["features"][0]["properties"]["reason"] is None  # nulls survive


# ----- negotiation and errors ------------------------------------------------------------


@pytest.mark.parametrize(
    ("accept", "answer"),
    [
        (None, "application/geo+json"),
        ("", "application/geo+json"),
        ("*/*", "application/geo+json"),
        ("application/json", "application/json"),
        ("image/svg+xml", "image/svg+xml"),
        ("image/*", "image/svg+xml"),
        ("image/svg+xml;q=0.5, application/geo+json", "application/geo+json"),
        ("application/geo+json;q=0.2, image/svg+xml", "image/svg+xml"),
        ("text/html,application/xml;q=0.9,*/*;q=0.8", "application/geo+json"),
        ("image/png", None),
        ("text/html, application/xml", None),
        ("application/geo+json;q=0, */*;q=0", None),
    ],
)
def test_negotiation(accept, answer):
    assert negotiate(accept) == answer


def test_unacceptable_accept_is_406_listing_the_servable_types(client):
    r = client.post("/plan", json=DEMO, headers={"Accept": "image/png"})
    assert r.status_code == 406
    assert r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["acceptable"] == ["application/geo+json", "application/json", "image/svg+xml"]
    assert "image/svg+xml" in body["detail"] and "image/png" in body["detail"]


def test_application_json_is_answered_as_json(client):
    r = client.post("/plan", json=DEMO, headers={"Accept": "application/json"})
    assert r.status_code == 200
    assert r.headers["content-type"] == "application/json"
    assert r.json()["type"] == "FeatureCollection"


def test_unknown_fields_list_the_allowed_ones_and_every_error_is_reported(client):
    bad = json.loads(json.dumps(DEMO))
    bad["turning_raduis"] = 2
    bad["robots"][1]["sorce"] = [1, 1]
    bad["map"]["bound"] = [0, 0, 1, 1]
    bad["max_attempts"] = 0
    r = client.post("/plan", json=bad)
    assert r.status_code == 422
    body = r.json()
    by_loc = {e["location"]: e["detail"] for e in body["errors"]}
    assert set(by_loc) == {"turning_raduis", "robots[1].sorce", "map.bound", "max_attempts"}
    assert "allowed: clearance, committed, map, max_attempts" in by_loc["turning_raduis"]
    assert "turning_radius" in by_loc["turning_raduis"]
    assert by_loc["robots[1].sorce"] == "unknown field; allowed: destination, id, source"
    assert by_loc["map.bound"] == "unknown field; allowed: bounds, obstacles"
    assert "3 more errors" in body["detail"]


def test_unknown_svg_map_field_lists_the_svg_fields(client):
    r = client.post("/plan", json={**DEMO, "map": {"svg": SVG_TEXT, "unit": "mm"}})
    assert r.status_code == 422
    assert r.json()["errors"] == [
        {"location": "map.unit", "detail": "unknown field; allowed: bounds, svg, tolerance, units"}
    ]


@pytest.mark.parametrize(
    ("method", "path", "kwargs"),
    [
        ("post", "/plan", {"json": DEMO}),
        ("post", "/plan", {"json": {"robots": []}}),
        ("post", "/plan", {"content": b"x", "headers": {"content-type": "text/plain"}}),
        ("post", "/plan", {"json": DEMO, "headers": {"Accept": "image/png"}}),
        ("post", "/map", {"json": {"map": DEMO["map"]}}),
        ("get", "/healthz", {}),
        ("get", "/readyz", {}),
        ("get", "/metrics", {}),
        ("get", "/openapi.json", {}),
        ("get", "/nope", {}),
    ],
)
def test_json_and_text_responses_end_with_a_newline(client, method, path, kwargs):
    r = getattr(client, method)(path, **kwargs)
    assert r.content.endswith(b"\n"), (path, r.status_code, r.content[-40:])


# ----- the map route -----------------------------------------------------------------------


def test_map_route_reads_svg_as_drawn_and_json_y_up(client):
    svg = client.post("/map", json={"map": {"svg": SVG_TEXT}})
    assert svg.status_code == 200, svg.text
    out = svg.json()
    assert out["y_up"] is False
    assert len(out["obstacles"]) == len(
        nipath.load_problem(
            {
                "map": {"svg": SVG_TEXT},
                "robots": [{"id": "a", "source": [1, 1], "destination": [2, 1]}],
            }
        ).obstacles
    )
    plain = client.post("/map", json={"map": DEMO["map"]}).json()
    assert plain["y_up"] is True and plain["bounds"] == DEMO["map"]["bounds"]
    assert plain["obstacles"][0][:2] == DEMO["map"]["obstacles"][0][:2]


def test_map_route_takes_a_multipart_file(client):
    r = client.post("/map", files={"map": ("warehouse.svg", SVG_TEXT, "image/svg+xml")})
    assert r.status_code == 200, r.text
    assert r.json()["y_up"] is False and r.json()["obstacles"]


def test_map_route_errors_name_the_place(client):
    r = client.post(
        "/map", json={"map": {"svg": "<svg xmlns='http://www.w3.org/2000/svg'><line/>"}}
    )
    assert r.status_code == 422
    assert r.json()["errors"][0]["location"].startswith("map")
    r = client.post("/map", json={"map": {"obstacles": []}, "robots": []})
    assert r.status_code == 422
    assert r.json()["errors"][0]["detail"] == "unknown field; allowed: map"


@pytest.mark.parametrize(
    ("ring", "says"),
    [
        ([[0, 0], [2, 2], [2, 0], [0, 2]], "self-intersecting"),
        ([[0, 0], [1, 1], [2, 2]], "zero area"),
        ([[0, 0], [1e300, 0], [0, 1]], "too large"),
    ],
)
def test_map_route_refuses_what_a_plan_refuses(client, ring, says):
    body = {"map": {"obstacles": [[[5, 5], [6, 5], [6, 6]], ring]}}
    r = client.post("/map", json=body)
    assert r.status_code == 422, r.text
    assert r.json()["errors"][0]["location"].startswith("map.obstacles[1]")
    assert says in r.json()["detail"]
    robots = [{"id": "a", "source": [10, 10], "destination": [12, 10]}]
    plan = client.post("/plan", json={**body, "robots": robots})
    assert plan.status_code == 422 and plan.json()["detail"] == r.json()["detail"]


def test_map_route_answers_the_rings_the_planner_reads(client):
    # A closing point and a repeated vertex are dropped, as the planner drops them.
    ring = [[0, 0], [4, 0], [4, 0], [4, 3], [0, 3], [0, 0]]
    out = client.post("/map", json={"map": {"obstacles": [ring]}}).json()
    assert out["obstacles"] == [[[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]]


# ----- the pages: served by the service itself, no CDN -----------------------------------


def local_assets(html):
    refs = re.findall(r'(?:src|href)=["\']([^"\']+)["\']', html)
    return [r for r in refs if not r.startswith("#")]


@pytest.mark.parametrize("page", ["/", "/viewer", "/docs", "/redoc"])
def test_pages_load_only_assets_the_service_serves(client, page):
    r = client.get(page)
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/html")
    refs = local_assets(r.text)
    assert refs, page
    for ref in refs:
        assert not re.match(r"(https?:)?//", ref), ref
        if ref.startswith("/") and not ref.startswith("/docs") and not ref.startswith("/redoc"):
            asset = client.get(ref)
            assert asset.status_code == 200, ref
            assert len(asset.content) > 100, ref
    assert "cdn" not in r.text.lower()


def test_viewer_script_loads_nothing_from_elsewhere(client):
    js = client.get("/static/viewer.js").text
    assert not re.search(r"https?://(?!www\.w3\.org/2000/svg)", js)


def test_viewer_says_reasons_in_the_same_words_as_the_pictures(client):
    js = client.get("/static/viewer.js").text
    block = re.search(r"const REASON_TEXT = \{(.*?)\};", js, re.S).group(1)
    pairs = dict(re.findall(r'(\w+): "([^"]+)"', block))
    assert pairs == REASON_TEXT


def test_pages_and_assets_need_no_key_but_the_api_does():
    with make_client(api_keys=["k1"]) as c:
        for page in ("/", "/viewer", "/docs", "/redoc", "/static/viewer.js", "/openapi.json"):
            assert c.get(page).status_code == 200, page
        assert c.get("/static/docs/swagger-ui-bundle.js").status_code == 200
        assert c.post("/map", json={"map": DEMO["map"]}).status_code == 401
        assert c.post("/plan", json=DEMO).status_code == 401
        ok = c.post("/map", json={"map": DEMO["map"]}, headers={"Authorization": "Bearer k1"})
        assert ok.status_code == 200


def test_the_picture_over_http_keeps_hostile_ids_as_text(client):
    import xml.etree.ElementTree as ET

    hostile = 'x" onmouseover="alert(document.domain)" style="pointer-events:all'
    body = {
        "map": {"obstacles": [], "bounds": [0, 0, 10, 10]},
        "robots": [
            {"id": hostile, "source": [1, 1], "destination": [9, 1]},
            {"id": "a\u0001b", "source": [1, 5], "destination": [9, 5]},
        ],
    }
    r = client.post("/plan", json=body, headers={"Accept": "image/svg+xml"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("image/svg+xml")
    root = ET.fromstring(r.content)  # strict: fails on anything not well-formed
    for el in root.iter():
        assert not any(name.startswith("on") for name in el.attrib), el.attrib
    ids = [el.get("data-robot") for el in root.iter() if el.get("data-robot")]
    assert ids == [hostile, "a\ufffdb"]
