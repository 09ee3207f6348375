"""Start-up and stop of a real server: ready fast from the compiled cache, stops at once.

The figures are promises of the README: ready in seconds once ``scripts/setup`` has run
(about 9 s measured on a quiet machine; held here to 30 s, which a recompile at start
far exceeds, so that a busy CI machine does not fail it); a stop during start-up within
5 s; plans in flight drained for ``NIPATH_DRAIN_TIMEOUT`` seconds, then answered 503.
"""

from __future__ import annotations

import signal
import subprocess
import time

import httpx
import pytest

from nipath.scenarios import scenario
from tests.e2e.server import Server
from tests.e2e.test_server import post_in_background

pytestmark = pytest.mark.slow

# About 1.5 s of planning.
SLOW = scenario("hexagon", 9, 1, 1, robots=200).request


def test_ready_in_seconds_once_the_kernels_are_compiled():
    # scripts/setup compiled the kernels into their cache, as for a user.  Ready in
    # about 9 s on a quiet 2-core machine (README); compiling at start took 80 s or
    # more.  The bound leaves room for a busy machine, and still fails on a recompile.
    server = Server(workers=2, wait=False)
    try:
        server.wait_ready(timeout=90)
        assert time.monotonic() - server.started < 30.0, server.log()
    finally:
        server.close()


def test_sigterm_while_the_workers_compile_stops_within_5_s(tmp_path):
    # An empty kernel cache: the workers compile for a minute or more.
    server = Server(workers=2, wait=False, env={"NUMBA_CACHE_DIR": str(tmp_path)})
    try:
        deadline = time.monotonic() + 30
        while len(server.workers()) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert len(server.workers()) == 2
        time.sleep(2.0)  # well into the imports and compiling
        with pytest.raises(httpx.HTTPError):  # not ready: nothing listens yet
            httpx.get(server.url + "/readyz", timeout=1)
        workers = server.workers()
        t0 = time.monotonic()
        server.proc.send_signal(signal.SIGTERM)
        try:
            server.proc.wait(5.0)
        except subprocess.TimeoutExpired:
            pytest.fail("still running 5 s after SIGTERM\n" + server.log())
        assert time.monotonic() - t0 < 5.0
        assert server.proc.returncode in (0, -signal.SIGTERM), server.log()
        # and no worker is left behind
        time.sleep(0.5)
        for pid in workers:
            try:
                state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            assert state == "Z", f"worker {pid} still running"
    finally:
        server.close()


def test_ctrl_c_while_the_workers_compile_stops_within_5_s(tmp_path):
    server = Server(workers=1, wait=False, env={"NUMBA_CACHE_DIR": str(tmp_path)})
    try:
        time.sleep(3.0)
        t0 = time.monotonic()
        server.proc.send_signal(signal.SIGINT)
        server.proc.wait(5.0)
        assert time.monotonic() - t0 < 5.0
    finally:
        server.close()


def test_a_plan_past_the_drain_timeout_is_answered_503_and_the_server_stops():
    server = Server(workers=1, drain_timeout=0.3)
    try:
        t, result = post_in_background(server.url + "/plan", SLOW)
        time.sleep(0.4)  # the plan is running
        t0 = time.monotonic()
        code = server.stop(signal.SIGTERM, timeout=15)
        t.join(30)
        elapsed = time.monotonic() - t0
        r = result["r"]
        assert r.status_code == 503, r.text
        assert r.json()["type"].endswith("shutting-down")
        assert r.headers["Retry-After"] == "1"
        assert code in (0, -signal.SIGTERM)
        assert elapsed < 10.0
    finally:
        server.close()
