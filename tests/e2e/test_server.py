"""End-to-end: a real server process on loopback, driven over HTTP."""

from __future__ import annotations

import asyncio
import copy
import json
import os
import signal
import threading
import time

import httpx
import pytest

import nipath
from nipath.scenarios import scenario
from tests.e2e.server import Server

pytestmark = pytest.mark.slow

# About 1.5 s of planning here (a worker is killed 0.5 s in; 80 robots now take 0.4 s).
SLOW = scenario("hexagon", 9, 1, 1, robots=200).request


def without_timings(body):
    body = copy.deepcopy(body)
    body["summary"].pop("timings_ms", None)
    return body


def post_in_background(url, body):
    """Start a POST in a thread; return the thread and the dict its response lands in."""
    result = {}

    def call():
        result["r"] = httpx.post(url, json=body, timeout=60)

    t = threading.Thread(target=call)
    t.start()
    return t, result


def requests_32():
    out = []
    for i in range(32):
        shape = ("triangle", "square", "hexagon")[i % 3]
        req = scenario(shape, 2 + i % 4, 1 + i % 2, 1 + i % 4, robots=4 + i % 5).request
        out.append(req)
    return out


async def post_all(url, bodies, **kw):
    async with httpx.AsyncClient(timeout=120, limits=httpx.Limits(max_connections=64)) as c:
        return await asyncio.gather(*(c.post(url, json=b, **kw) for b in bodies))


def test_32_concurrent_requests_equal_the_library():
    server = Server(workers=2)
    try:
        bodies = requests_32()
        responses = asyncio.run(post_all(server.url + "/plan", bodies))
        assert [r.status_code for r in responses] == [200] * 32
        for body, r in zip(bodies, responses, strict=True):
            assert without_timings(r.json()) == without_timings(nipath.plan_json(body))
    finally:
        server.close()


def test_overflow_gets_503_with_retry_after():
    server = Server(workers=1, queue_size=1)
    try:
        responses = asyncio.run(post_all(server.url + "/plan", [SLOW] * 6))
        codes = sorted(r.status_code for r in responses)
        assert codes.count(503) >= 3 and codes.count(200) >= 1, codes
        for r in responses:
            if r.status_code == 503:
                assert r.headers["retry-after"] == "1"
                assert r.headers["content-type"] == "application/problem+json"
    finally:
        server.close()


def test_time_budget_gives_504_and_the_next_request_succeeds():
    server = Server(workers=1, time_budget=30)
    try:
        before = server.workers()
        r = httpx.post(server.url + "/plan?time_budget=0.05", json=SLOW, timeout=60)
        assert r.status_code == 504 and "budget" in r.json()["detail"]
        small = scenario("square", 2, 1, 1, robots=4).request
        assert httpx.post(server.url + "/plan", json=small, timeout=60).status_code == 200
        # Stopped at its budget by the worker itself, which was kept (issue 28).
        assert server.workers() == before
        assert "replaced" not in r.json()["detail"]
    finally:
        server.close()


def test_killed_worker_gives_5xx_and_the_service_keeps_serving():
    server = Server(workers=1)
    try:
        t, result = post_in_background(server.url + "/plan", SLOW)
        time.sleep(0.5)
        for pid in server.workers():
            os.kill(pid, signal.SIGKILL)
        t.join(60)
        r = result["r"]
        assert 500 <= r.status_code < 600
        assert r.json()["type"].endswith("worker-crashed")
        small = scenario("square", 2, 1, 1, robots=4).request
        assert httpx.post(server.url + "/plan", json=small, timeout=60).status_code == 200
        assert httpx.get(server.url + "/readyz").status_code == 200
    finally:
        server.close()


def test_graceful_shutdown_finishes_the_request_in_flight():
    server = Server(workers=1)
    t, result = post_in_background(server.url + "/plan", SLOW)
    time.sleep(0.5)
    code = server.stop(signal.SIGTERM)
    t.join(60)
    assert result["r"].status_code == 200
    # uvicorn re-raises the signal after its graceful shutdown
    assert code in (0, -signal.SIGTERM)
    log = server.log()
    lines = [json.loads(line) for line in log.splitlines() if line.startswith("{")]
    assert any(line.get("event") == "shutdown" for line in lines)
    requests = [line for line in lines if line.get("event") == "request"]
    assert requests and all("request_id" in line for line in requests)
    server.close()
