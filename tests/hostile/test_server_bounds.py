"""Hostile clients against a real server process (issue 28): bounded work in the server.

Trickling uploads, the bytes of request bodies held at once, clients leaving mid-plan
and mid-map (the worker is kept), and ``/healthz`` while hostile maps are handled.
"""

import json
import socket
import subprocess
import sys
import threading
import time

import httpx
import pytest

from tests.e2e.server import Server
from tests.hostile.corpus import svg_maps
from tests.hostile.test_bounded import heavy_plan
from tests.hostile.test_pool import SMALL
from tests.hostile.test_server import PROBE, log_lines, read_status, rss_mib

pytestmark = pytest.mark.slow

NS = 'xmlns="http://www.w3.org/2000/svg"'


def open_post(port, length, *, path="/plan"):
    sock = socket.create_connection(("127.0.0.1", port))
    head = (
        f"POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        f"Content-Length: {length}\r\n\r\n"
    )
    sock.sendall(head.encode())
    return sock


def test_trickling_uploads_lose_their_slot_within_seconds():
    server = Server(workers=1, max_uploads=16, upload_grace=2, min_upload_rate=1024)
    stop = threading.Event()
    try:
        socks = [open_post(server.port, 10_000) for _ in range(16)]

        def trickle():
            while not stop.is_set():
                for s in socks:
                    try:
                        s.send(b" ")
                    except OSError:
                        pass
                time.sleep(1.0)

        threading.Thread(target=trickle, daemon=True).start()
        time.sleep(0.5)
        t0 = time.monotonic()
        r = httpx.post(server.url + "/plan", json=SMALL, timeout=60)
        waited = time.monotonic() - t0
        assert r.status_code == 200
        # The tricklers held every slot; before, the fast client waited for the whole
        # 30 s read timeout.  Now about the 2 s grace, plus the plan.
        assert waited < 6, waited
        statuses = [read_status(s, 10) for s in socks]
        assert statuses == [408] * 16
    finally:
        stop.set()
        # Closed here: a socket left to the collector (the trickling threads hold them)
        # warns, as an error, in whichever test runs next.
        for s in locals().get("socks", []):
            s.close()
        server.close()


def geojson_body(n_features):
    features = [
        {
            "type": "Feature",
            "properties": {"name": f"shelf-{k}"},
            "geometry": {
                "type": "Polygon",
                "coordinates": [
                    [[3 * k, 0.0], [3 * k + 1, 0.0], [3 * k + 1, 1.0], [3 * k, 1.0], [3 * k, 0.0]]
                ],
            },
        }
        for k in range(n_features)
    ]
    return json.dumps(
        {"map": {"type": "FeatureCollection", "features": features}, "robots": SMALL["robots"]}
    ).encode()


def test_bodies_held_are_bounded_by_bytes_and_the_rest_get_503_at_once():
    body = geojson_body(30_000)  # about 6 MB: tens of MB once parsed
    server = Server(workers=1, queue_size=64, max_pending_bytes=4 * len(body) + 1000)
    try:
        before = rss_mib(server.proc.pid)
        # A long plan keeps the worker busy, so that admitted bodies wait in the queue.
        busy = threading.Thread(
            target=lambda: httpx.post(server.url + "/plan", json=heavy_plan(300, 80), timeout=120)
        )
        busy.start()
        time.sleep(0.3)
        socks = [open_post(server.port, len(body)) for _ in range(16)]
        statuses = {}
        # Refused before its body is read: the answer comes without sending the body.
        for k, s in enumerate(socks):
            s.settimeout(0.5)
            try:
                statuses[k] = read_status(s, 0.5)
            except TimeoutError:
                pass
        refused = dict(statuses)
        assert len(refused) >= 10 and set(refused.values()) == {503}, refused
        peak = before
        senders = []
        for k, s in enumerate(socks):
            if k not in refused:
                t = threading.Thread(target=s.sendall, args=(body,))
                t.start()
                senders.append(t)
        for t in senders:
            t.join(60)
        for k, s in enumerate(socks):
            if k not in refused:
                peak = max(peak, rss_mib(server.proc.pid))
                statuses[k] = read_status(s, 120)
        busy.join(120)
        codes = sorted(statuses.values())
        assert 408 not in codes, codes
        # What was admitted was planned or refused by the planner, never "did not arrive".
        assert set(codes) <= {422, 503}, codes
        # Sixteen parsed bodies held at once took gigabytes; four at most are held now.
        assert peak - before < 700, (before, peak)
        assert httpx.get(server.url + "/healthz", timeout=5).status_code == 200
    finally:
        # Closed whatever happened: a socket left to the collector warns in a later test.
        for s in locals().get("socks", []):
            s.close()
        server.close()


def test_a_503_for_held_bytes_carries_retry_after():
    server = Server(workers=1, max_pending_bytes=2048, max_body_bytes=1_000_000)
    try:
        first = open_post(server.port, 2000)  # held while its body trickles in
        second = open_post(server.port, 2000)
        second.settimeout(5)
        data = b""
        while b"}" not in data:  # headers and body may come in two segments
            chunk = second.recv(4096)
            if not chunk:
                break
            data += chunk
        assert data.startswith(b"HTTP/1.1 503")
        assert b"retry-after: 1" in data.lower()
        assert b"NIPATH_MAX_PENDING_BYTES" in data
        first.close()
        second.close()
    finally:
        server.close()


def test_a_client_leaving_mid_plan_costs_no_worker():
    server = Server(workers=1)
    try:
        before = server.workers()
        body = json.dumps(heavy_plan(300, 80)).encode()  # about 2 s: mid-plan at 0.8 s
        sock = open_post(server.port, len(body))
        sock.sendall(body)
        time.sleep(0.8)  # mid-plan
        sock.close()
        # The stop lands at the worker's next step: on a loaded machine that may take
        # a few seconds, so wait for the 499 to be logged (at most 15 s).
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline and not any(
            line.get("status") == 499 for line in log_lines(server)
        ):
            time.sleep(0.2)
        assert any(line.get("status") == 499 for line in log_lines(server))
        assert server.workers() == before
        metrics = httpx.get(server.url + "/metrics").text
        assert "nipath_worker_restarts_total 0.0" in metrics
        assert httpx.post(server.url + "/plan", json=SMALL, timeout=60).status_code == 200
    finally:
        server.close()


def test_a_client_leaving_mid_map_stops_the_read_and_keeps_the_worker():
    server = Server(workers=1)
    try:
        before = server.workers()
        d = "M0 0" + "h1v1" * 4_900 + "z"  # 9 800 vertices: under the default limit
        rects = "".join(f'<rect x="{3 * k}" y="-5" width="1" height="1"/>' for k in range(1_500))
        body = json.dumps({"map": {"svg": f'<svg {NS}><path d="{d}"/>{rects}</svg>'}}).encode()
        t0 = time.monotonic()
        r = httpx.post(
            server.url + "/map",
            content=body,
            headers={"content-type": "application/json"},
            timeout=60,
        )
        full = time.monotonic() - t0
        assert r.status_code in (200, 422), r.text
        sock = open_post(server.port, len(body), path="/map")
        sock.sendall(body)
        time.sleep(min(0.3, full / 3))
        sock.close()
        t0 = time.monotonic()
        small = {"map": {"svg": f'<svg {NS}><rect width="1" height="1"/></svg>'}}
        assert httpx.post(server.url + "/map", json=small, timeout=60).status_code == 200
        assert time.monotonic() - t0 < full  # the abandoned read was stopped, not finished
        assert server.workers() == before
    finally:
        server.close()


def hostile_maps():
    """The review's /map inputs, as request bodies."""
    maps = svg_maps()
    names = ["30 KB width", "30 KB points", "2 MB path h1v1", "100 KB comments in a sheet"]
    return [{"map": {"svg": maps[name]}} for name in [*names, "60 nested scale(1.5)"]]


def test_healthz_answers_within_half_a_second_while_hostile_maps_are_handled():
    server = Server(workers=2)
    try:
        before = rss_mib(server.proc.pid)
        probe = subprocess.Popen(
            [sys.executable, "-c", PROBE, server.url + "/healthz", "12"], stdout=subprocess.PIPE
        )
        time.sleep(0.5)
        bodies = hostile_maps()
        t0 = time.monotonic()
        with httpx.Client(timeout=120) as c:
            codes = [c.post(server.url + "/map", json=b).status_code for b in bodies]
        # Eight 2 MB paths at once (the server went to 4.1 GiB).
        path_body = json.dumps(bodies[2]).encode()
        socks = [open_post(server.port, len(path_body), path="/map") for _ in range(8)]
        for s in socks:
            s.sendall(path_body)
        codes += [read_status(s, 60) for s in socks]
        peak = rss_mib(server.proc.pid)
        took = time.monotonic() - t0
        out, _ = probe.communicate(timeout=60)
        latencies = [float(v) for v in out.split()]
        assert max(latencies) < 0.5, sorted(latencies)[-5:]
        assert set(codes) <= {200, 422}, codes
        # The review measured 27 s for one 30 KB width, 12.9 s for one 2 MB path.
        assert took < 30, took
        assert peak - before < 300, (before, peak)
    finally:
        for s in locals().get("socks", []):
            s.close()
        server.close()
