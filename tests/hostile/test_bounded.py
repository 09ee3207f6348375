"""The server process does bounded work whatever the input (issue 28).

Against the app with a real worker pool (in-process ASGI client): ``POST /map`` in the
pool with its limits and budget, the cooperative deadline (no worker restart), HEAD on
every GET route, duplicate JSON keys, and the bytes of request bodies held at once.
The trickling and queued-bytes tests against a real server are in test_server_bounds.py.
"""

import json

import pytest
from fastapi.testclient import TestClient

from service.config import Settings
from service.main import create_app

NS = 'xmlns="http://www.w3.org/2000/svg"'
PLAN = {
    "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
}


def heavy_plan(n=60, size=40):
    """Robots across a grid of small obstacles: seconds of planning in Python steps.

    About 0.3 s at the defaults, 0.8 s at ``heavy_plan(160, 60)`` and 2 s at
    ``heavy_plan(300, 80)`` on the 2-core test
    host, two thirds of it in searches, lanes and checks (not in a compiled build).
    """
    obstacles = [
        [[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1]]
        for x in range(0, size, 3)
        for y in range(0, size, 3)
    ]
    step = (size - 1) / n
    robots = [
        {"id": f"r{k}", "source": [-2, k * step], "destination": [size + 2, size - 1 - k * step]}
        for k in range(n)
    ]
    bounds = [-3, -3, size + 3, size + 3]
    return {"map": {"obstacles": obstacles, "bounds": bounds}, "robots": robots}


@pytest.fixture(scope="module")
def client():
    settings = Settings(workers=1, queue_size=8, max_vertices=2_000, stop_grace=5)
    app = create_app(settings)
    with TestClient(app.state.asgi) as c:
        c.app_state = app.state
        yield c


def test_a_tiny_budget_stops_the_plan_and_keeps_the_worker(client):
    pool = client.app_state.pool
    pids, restarts = pool.pids(), pool.restarts()
    for _ in range(3):
        r = client.post("/plan?time_budget=1e-9", json=PLAN)
        assert r.status_code == 504, r.text
        assert "was stopped" in r.json()["detail"] and "replaced" not in r.json()["detail"]
    assert pool.pids() == pids and pool.restarts() == restarts
    # The same worker plans the next request in full.
    assert client.post("/plan", json=PLAN).json()["summary"]["planned"] == 1


def test_a_plan_past_its_budget_stops_mid_plan_without_a_restart(client):
    pool = client.app_state.pool
    pids, restarts = pool.pids(), pool.restarts()
    r = client.post("/plan?time_budget=0.3", json=heavy_plan(160, 60))  # about 0.8 s
    assert r.status_code == 504, r.text
    assert pool.pids() == pids and pool.restarts() == restarts
    assert client.post("/plan", json=PLAN).status_code == 200


def test_map_is_read_in_the_pool_and_refused_past_the_vertex_limit(client):
    d = "M0 0" + "h1v1" * 2_000 + "z"  # 4 000 vertices, over this app's 2 000
    r = client.post("/map", json={"map": {"svg": f'<svg {NS}><path d="{d}"/></svg>'}})
    assert r.status_code == 422, r.text
    assert "NIPATH_MAX_VERTICES" in r.json()["detail"]
    ok = client.post("/map", json={"map": {"svg": f'<svg {NS}><rect width="2" height="3"/></svg>'}})
    assert ok.status_code == 200 and len(ok.json()["obstacles"]) == 1


def test_map_obstacle_lists_are_counted_before_the_pool(client):
    ring = [[0, 0], [1, 0], [1, 1], [0, 1]]
    big = [[[x + 2 * k, y] for x, y in ring] for k in range(600)]  # 2 400 vertices
    r = client.post("/map", json={"map": {"obstacles": big}})
    assert r.status_code == 422 and "NIPATH_MAX_VERTICES" in r.json()["detail"]


def test_map_reads_past_the_budget_answer_504(client):
    # The budget is the service's: 4 096 rects (no vertex limit trips) but a tiny budget.
    settings = Settings(workers=1, queue_size=2, time_budget=0.05)
    rects = "".join(f'<rect x="{2 * k}" width="1" height="1"/>' for k in range(1_500))
    with TestClient(create_app(settings).state.asgi) as c:
        r = c.post("/map", json={"map": {"svg": f"<svg {NS}>{rects}</svg>"}})
        assert r.status_code == 504, r.text
        assert "reading the map took longer" in r.json()["detail"]


def test_head_answers_on_every_get_route(client):
    paths = ["/healthz", "/readyz", "/metrics", "/", "/viewer", "/openapi.json", "/docs"]
    paths += ["/redoc", "/favicon.ico", "/static/viewer.html"]
    for path in paths:
        got, head = client.get(path), client.head(path)
        assert got.status_code == 200, path
        assert head.status_code == 200, path
        assert head.content == b"", path
        assert head.headers.get("content-type") == got.headers.get("content-type"), path
    # A POST route still refuses HEAD, with its Allow header.
    r = client.head("/plan")
    assert r.status_code == 405 and "POST" in r.headers["allow"]


def test_favicon_is_an_image(client):
    r = client.get("/favicon.ico")
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    assert r.content[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('{"map": {"obstacles": []}, "robots": [], "robots": []}', "robots"),
        (
            '{"map": {"obstacles": []}, "robots": [{"id": "a", "id": "b", '
            '"source": [0, 0], "destination": [1, 1]}]}',
            "id",
        ),
        ('{"map": {"obstacles": [], "bounds": [0, 0, 1, 1], "bounds": null}}', "bounds"),
    ],
)
def test_duplicate_keys_are_refused_naming_the_key(client, body, key):
    r = client.post("/plan", content=body, headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text
    assert f"the key {key!r} appears twice" in r.json()["detail"]


def test_duplicate_keys_in_a_multipart_request_part(client):
    files = {
        "map": ("m.svg", f'<svg {NS}><rect width="1" height="1"/></svg>', "image/svg+xml"),
        "request": ("r.json", '{"robots": [], "robots": []}', "application/json"),
    }
    r = client.post("/plan", files=files)
    assert r.status_code == 422 and r.json()["errors"][0]["location"] == "request"


def test_nan_and_deep_nesting_are_still_not_json(client):
    for body in ('{"robots": [NaN]}', "[" * 5_000 + "]" * 5_000):
        r = client.post("/plan", content=body, headers={"content-type": "application/json"})
        assert r.status_code == 422, body[:20]
        assert "not valid JSON" in r.json()["detail"]


def test_the_same_key_in_different_objects_is_fine(client):
    body = json.dumps(PLAN)  # "id" in each robot, "map" holding objects: no duplicate
    r = client.post("/plan", content=body, headers={"content-type": "application/json"})
    assert r.status_code == 200
