"""Hostile clients against a real server process on loopback (issue 10, items 1, 5, 6, 8, 9)."""

import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import time

import httpx
import pytest

from tests.e2e.server import Server
from tests.hostile.test_pool import LONG, SMALL, vm_size

pytestmark = pytest.mark.slow


def rss_mib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return 0.0


def raw_post(port, body, *, length=None, path="/plan"):
    """Open a connection and send a POST's headers and ``body``; return the socket."""
    sock = socket.create_connection(("127.0.0.1", port))
    head = (
        f"POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        f"Content-Length: {length if length is not None else len(body)}\r\n\r\n"
    )
    sock.sendall(head.encode() + body)
    return sock


def read_status(sock, timeout):
    sock.settimeout(timeout)
    data = b""
    while b"\r\n" not in data:
        chunk = sock.recv(4096)
        if not chunk:
            break
        data += chunk
    return int(data.split(b" ", 2)[1]) if data else None


def log_lines(server):
    out = []
    for line in server.log().splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            pass
    return out


@pytest.fixture
def server(request):
    s = Server(workers=1, **getattr(request, "param", {}))
    yield s
    s.close()


# Twenty 8 MB bodies held at once: NIPATH_MAX_PENDING_BYTES raised to let them in.
@pytest.mark.parametrize(
    "server",
    [{"read_timeout": 1, "max_uploads": 32, "max_pending_bytes": 200_000_000}],
    indirect=True,
)
def test_stalled_uploads_get_408_and_their_memory_back(server):
    def stall_twenty():
        socks = [
            raw_post(server.port, b"[" + b" " * 4_000_000, length=8_000_000) for _ in range(20)
        ]
        statuses = [read_status(s, 10) for s in socks]
        for s in socks:
            s.close()
        time.sleep(0.5)
        return statuses

    before = rss_mib(server.proc.pid)
    assert stall_twenty() == [408] * 20
    first = rss_mib(server.proc.pid)
    assert stall_twenty() == [408] * 20
    assert stall_twenty() == [408] * 20
    third = rss_mib(server.proc.pid)
    # 80 MB arrived each round; the allocator may keep what the first round freed, and
    # now and then a round grows it by 30-35 MB more (freed chunks not yet coalesced),
    # but two more rounds reuse it instead of holding another 160 MB.
    assert first - before < 80 and third - first < 80, (before, first, third)
    assert httpx.get(server.url + "/healthz").status_code == 200


@pytest.mark.parametrize("server", [{"max_obstacles": 5000, "max_vertices": 20_000}], indirect=True)
def test_abandoned_plans_do_not_delay_the_next_request(server):
    body = json.dumps(LONG).encode()
    socks = [raw_post(server.port, body) for _ in range(6)]
    time.sleep(1.0)
    for s in socks:
        s.close()  # six clients leave after a second
    t0 = time.monotonic()
    r = httpx.post(server.url + "/plan", json=SMALL, timeout=120)
    assert r.status_code == 200
    assert time.monotonic() - t0 < 20  # not six long plans
    time.sleep(0.5)
    gone = [line for line in log_lines(server) if line.get("status") == 499]
    assert len(gone) == 6
    metrics = httpx.get(server.url + "/metrics").text
    assert 'route="/plan",status="499"' in metrics


def test_a_client_leaving_mid_upload_is_logged_as_499(server):
    sock = raw_post(server.port, b'{"robots": [', length=1_000_000)
    time.sleep(0.3)
    sock.close()
    time.sleep(0.5)
    statuses = [line["status"] for line in log_lines(server) if line.get("path") == "/plan"]
    assert statuses == [499]


PROBE = """
import sys, time, httpx
url, seconds = sys.argv[1], float(sys.argv[2])
latencies, end = [], time.monotonic() + seconds
with httpx.Client(timeout=10) as c:
    while time.monotonic() < end:
        t0 = time.perf_counter()
        c.get(url)
        latencies.append(time.perf_counter() - t0)
        time.sleep(0.01)
print(" ".join(map(str, latencies)))
"""


def test_health_checks_are_answered_while_a_large_body_is_parsed(server):
    obstacles = [
        [[3 * i, 3 * j], [3 * i + 1, 3 * j], [3 * i + 1, 3 * j + 1], [3 * i, 3 * j + 1]]
        for i in range(400)
        for j in range(400)
    ]
    big = json.dumps({"map": {"obstacles": obstacles}, "robots": SMALL["robots"]}).encode()
    del obstacles
    assert len(big) > 6_000_000
    # The probe is its own process: this one's GIL, busy sending, must not time itself.
    probe = subprocess.Popen(
        [sys.executable, "-c", PROBE, server.url + "/healthz", "6"], stdout=subprocess.PIPE
    )
    time.sleep(0.5)
    for _ in range(3):
        r = httpx.post(
            server.url + "/plan",
            content=big,
            headers={"content-type": "application/json"},
            timeout=60,
        )
        assert r.status_code == 422  # over the obstacle limit, after validation
    out, _ = probe.communicate(timeout=60)
    latencies = [float(v) for v in out.split()]
    # Parsed on the event loop, each body would stall every probe for the whole parse.
    assert statistics.median(latencies) < 0.05, sorted(latencies)[-10:]


def test_readyz_recovers_by_itself_after_an_idle_worker_dies(server):
    (pid,) = server.workers()
    os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline and server.workers() in ([], [pid]):
        time.sleep(0.05)
    assert server.workers() not in ([], [pid])  # replaced within a second
    deadline = time.monotonic() + 30
    while httpx.get(server.url + "/readyz").status_code != 200:
        assert time.monotonic() < deadline
        time.sleep(0.1)
    assert "nipath_worker_restarts_total 1.0" in httpx.get(server.url + "/metrics").text


def test_a_plan_over_the_memory_cap_is_422_and_others_are_untouched():
    probe = Server(workers=1)
    try:
        (pid,) = probe.workers()
        idle = vm_size(pid)
    finally:
        probe.close()
    # 160 000 squares (a 6.5 MB body): their Python objects alone pass a cap 128 MiB
    # above an idle worker, whatever the planner's own memory use.
    limits = {"max_obstacles": 10**6, "max_vertices": 10**7}
    server = Server(workers=1, worker_memory=idle + 128 * 1024**2, **limits)
    try:
        (pid,) = server.workers()
        obstacles = [
            [[3 * i, 3 * j], [3 * i + 1, 3 * j], [3 * i + 1, 3 * j + 1], [3 * i, 3 * j + 1]]
            for i in range(400)
            for j in range(400)
        ]
        big = {"map": {"obstacles": obstacles}, "robots": SMALL["robots"]}
        r = httpx.post(server.url + "/plan", json=big, timeout=120)
        assert r.status_code == 422, r.text
        assert "memory limit" in r.json()["detail"]
        assert server.workers() != [pid]
        assert httpx.post(server.url + "/plan", json=SMALL, timeout=60).status_code == 200
    finally:
        server.close()
