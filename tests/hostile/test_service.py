"""Hostile requests against the app in-process (issue 10, items 3, 7 and 9).

The middleware is also driven directly over ASGI where a test needs a client that
stalls or leaves mid-upload, which a test client cannot do.
"""

import asyncio
import json
import re
import time
import xml.etree.ElementTree as ET

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nipath.cli import demo_request
from service.metrics import Metrics
from service.middleware import METHODS, AccessLog, BodyLimit, request_id
from service.problems import PROBLEM_TYPES
from tests.service.conftest import make_client

DEMO = demo_request()


@pytest.fixture(scope="module")
def client():
    with make_client(api_keys="k1") as c:
        yield c


AUTH = {"Authorization": "Bearer k1"}


def problem_of(r, status):
    assert r.status_code == status, r.text
    assert r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["title"] == PROBLEM_TYPES[body["type"].rsplit("/", 1)[1]]
    return body


@pytest.mark.parametrize(
    "sent",
    [
        "café".encode(),  # was echoed as mojibake
        b"x" * 129,  # was cut to 128 silently
        b"a\x01b",  # control bytes were echoed
        b"tab\there",
        b"\x7f",
    ],
)
def test_request_ids_outside_printable_ascii_are_replaced(client, sent):
    r = client.get("/healthz", headers={"X-Request-ID": sent})
    rid = r.headers["x-request-id"]
    assert re.fullmatch(r"[0-9a-f]{32}", rid), rid


@pytest.mark.parametrize("sent", ["order 17/a", "x" * 128, "~!@#$%^&*()"])
def test_printable_request_ids_are_kept(client, sent):
    assert client.get("/healthz", headers={"X-Request-ID": sent}).headers["x-request-id"] == sent


def test_replaced_request_ids_are_noted_in_one_log_line(client, caplog):
    with caplog.at_level("INFO", logger="nipath.access"):
        client.get("/healthz", headers={"X-Request-ID": b"evil\x01id"})
    (line,) = [
        json.loads(r.getMessage())
        for r in caplog.records
        if "request_id_replaced" in r.getMessage()
    ]
    assert (
        line["request_id_replaced"] == "evil\x01id" and "\n" not in caplog.records[-1].getMessage()
    )


def test_request_id_rule():
    assert request_id(b"abc") == ("abc", True)
    assert request_id(b"")[1] is False
    assert request_id(b"\xff")[1] is False


@pytest.mark.parametrize("path", ["/healthz", "/readyz"])
def test_head_on_health_routes(client, path):
    r = client.head(path)
    assert r.status_code == 200 and r.content == b""


def test_metrics_labels_stay_fixed_under_random_methods_and_401s(client):
    for k in range(30):
        client.request(f"BREW{k}", "/plan")  # 401: no key
        client.request(f"X{k}", "/nowhere", headers=AUTH)
    text = client.get("/metrics", headers=AUTH).text
    methods = set(re.findall(r'nipath_http_requests_total\{[^}]*method="([^"]*)"', text))
    routes = set(re.findall(r'nipath_http_requests_total\{[^}]*route="([^"]*)"', text))
    assert methods <= METHODS | {"other"} and "other" in methods
    assert "/nowhere" not in routes and "other" in routes
    series = re.findall(r"^nipath_http_requests_total\{", text, flags=re.M)
    assert len(series) < 20


def multipart(parts, boundary="b0undary"):
    body = b"".join(
        f'--{boundary}\r\nContent-Disposition: form-data; name="{name}"\r\n\r\n'.encode()
        + value
        + b"\r\n"
        for name, value in parts
    )
    return body + f"--{boundary}--\r\n".encode()


@pytest.mark.parametrize(
    ("content_type", "body"),
    [
        ("multipart/form-data", multipart([("request", b"{}")])),  # no boundary
        ("multipart/form-data; boundary=b0undary", multipart([("request", b"x" * 1_100_000)])),
        (
            "multipart/form-data; boundary=b0undary",
            multipart([(f"p{k}", b"1") for k in range(1100)]),
        ),
    ],
)
def test_multipart_parse_errors_are_400_with_their_title(client, content_type, body):
    r = client.post("/plan", content=body, headers={**AUTH, "content-type": content_type})
    problem = problem_of(r, 400)
    assert problem["title"] == "The request could not be parsed"


DOCUMENTED = {400, 413, 415, 422}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    boundary=st.one_of(st.none(), st.text("abcXYZ09-'", min_size=0, max_size=12)),
    parts=st.lists(
        st.tuples(
            st.sampled_from(["map", "request", "other", "", 'q"uote']),
            st.one_of(
                st.binary(max_size=64),
                st.sampled_from([b"{}", b"[1]", b"<svg", b'{"robots": 3}', b"\xff\xfe"]),
            ),
        ),
        max_size=4,
    ),
    declared=st.sampled_from(["multipart/form-data", "multipart/mixed", "text/plain", ""]),
    cut=st.integers(0, 64),
)
def test_fuzzed_multipart_shapes_get_a_documented_4xx(client, boundary, parts, declared, cut):
    body = multipart(parts, boundary or "zz")
    if cut:
        body = body[:-cut]  # truncated: no closing boundary
    ctype = declared + (f"; boundary={boundary}" if boundary is not None else "")
    r = client.post("/plan", content=body, headers={**AUTH, "content-type": ctype})
    assert r.status_code in DOCUMENTED, (r.status_code, r.text)
    problem_of(r, r.status_code)


@pytest.mark.parametrize(
    "robot_id",
    ['x" onmouseover="alert(document.domain)" style="pointer-events:all', "a\u0001b", "<b>&amp;"],
)
def test_pictures_escape_ids_and_stay_well_formed(client, robot_id):
    request = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]], "bounds": [-5, -5, 15, 5]},
        "robots": [{"id": robot_id, "source": [0, 0], "destination": [10, 0]}],
    }
    r = client.post("/plan", json=request, headers={**AUTH, "Accept": "image/svg+xml"})
    assert r.status_code == 200
    root = ET.fromstring(r.content)  # a strict parser: a stray quote or \x01 fails here
    for node in root.iter():
        assert not any(name.lower().startswith("on") for name in node.attrib)


# ---- the body reader, driven over ASGI ------------------------------------------


async def _app(scope, receive, send):
    while (await receive()).get("more_body"):
        pass
    await send({"type": "http.response.start", "status": 200, "headers": []})
    await send({"type": "http.response.body", "body": b"ok"})


def _scope():
    return {"type": "http", "method": "POST", "path": "/plan", "headers": [], "state": {}}


async def _call(app, messages, *, stall=False):
    """Run ``app`` with a client sending ``messages`` (then stalling or leaving)."""
    sent = []
    queue = list(messages)

    async def receive():
        if queue:
            return queue.pop(0)
        if stall:
            await asyncio.sleep(3600)
        return {"type": "http.disconnect"}

    async def send(message):
        sent.append(message)

    await app(_scope(), receive, send)
    return sent


def test_a_stalled_upload_gets_408():
    reader = BodyLimit(_app, 10_000_000, read_timeout=0.2)
    chunk = {"type": "http.request", "body": b"x" * 100_000, "more_body": True}
    sent = asyncio.run(_call(reader, [chunk], stall=True))
    assert sent[0]["status"] == 408
    assert json.loads(sent[1]["body"])["title"] == "The request body did not arrive in time"
    assert reader.uploads == 0


def test_concurrent_uploads_are_capped_and_the_others_wait_unread():
    reader = BodyLimit(_app, 10_000_000, read_timeout=0.3, max_uploads=1)
    chunk = {"type": "http.request", "body": b"x", "more_body": True}
    whole = {"type": "http.request", "body": b"{}", "more_body": False}
    order = []

    async def run():
        async def stalled():
            order.append(("stalled", (await _call(reader, [chunk], stall=True))[0]["status"]))

        async def complete():
            await asyncio.sleep(0.05)
            assert reader.uploads == 1  # the stalled one holds the only slot
            order.append(("complete", (await _call(reader, [whole]))[0]["status"]))

        await asyncio.gather(stalled(), complete())

    asyncio.run(run())
    # The complete body waited for the slot, unread, and was served once it was free.
    assert order == [("stalled", 408), ("complete", 200)]
    assert reader.uploads == 0


def test_an_upload_that_waits_too_long_for_a_slot_gets_503_not_408():
    reader = BodyLimit(_app, 10_000_000, read_timeout=0.2, max_uploads=1)
    chunk = {"type": "http.request", "body": b"x", "more_body": True}

    async def run():
        return await asyncio.gather(
            _call(reader, [chunk], stall=True), _call(reader, [chunk], stall=True)
        )

    first, second = asyncio.run(run())
    # The first stalled its own body: 408.  The second was never read (issue 28: no
    # 408 for a body the service did not take): 503, to retry.
    assert first[0]["status"] == 408 and second[0]["status"] == 503
    assert (b"retry-after", b"1") in second[0]["headers"]


def test_a_client_that_leaves_mid_upload_is_499_not_500():
    metrics = Metrics()
    app = AccessLog(BodyLimit(_app, 10_000_000), metrics)
    chunk = {"type": "http.request", "body": b"x" * 1000, "more_body": True}
    sent = asyncio.run(_call(app, [chunk]))
    assert sent == []
    text = metrics.render().decode()
    assert 'status="499"' in text and 'status="500"' not in text


def _squares(n):
    return [[[3 * k, 0], [3 * k + 1, 0], [3 * k + 1, 1], [3 * k, 1]] for k in range(n)]


ROBOTS = [{"id": "a", "source": [-5, -5], "destination": [-9, -9]}]


def test_50000_geojson_features_are_refused_at_the_first_excess():
    features = [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}}
        for ring in _squares(50_000)
    ]
    raw = json.dumps({"map": {"type": "FeatureCollection", "features": features}, "robots": ROBOTS})
    with make_client() as c:  # the default limits
        t0 = time.perf_counter()
        r = c.post("/plan", content=raw, headers={"content-type": "application/json"})
        seconds = time.perf_counter() - t0
    body = problem_of(r, 422)
    assert "NIPATH_MAX_OBSTACLES" in body["detail"]
    assert seconds < 5  # was 11 s: read, validated and merged in full before the 422


def test_the_documented_limits_refuse_10000_squares(client):
    r = client.post(
        "/plan", json={"map": {"obstacles": _squares(10_000)}, "robots": ROBOTS}, headers=AUTH
    )
    assert "NIPATH_MAX_OBSTACLES" in problem_of(r, 422)["detail"]
