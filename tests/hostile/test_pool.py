"""The worker pool heals itself (issue 10, items 1, 5 and 8), with real worker processes."""

import math
import os
import signal
import time

import pytest

from service.pool import TOO_LARGE, PlanPool

pytestmark = pytest.mark.slow

SMALL = {
    "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    "robots": [{"id": "r", "source": [0, 0], "destination": [10, 0]}],
}


def squares(n):
    """A grid of ``n`` unit squares two apart, with 4 robots across it."""
    side = math.ceil(math.sqrt(n))
    obstacles = [
        [[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1]]
        for x, y in ((2 * (k % side), 2 * (k // side)) for k in range(n))
    ]
    robots = [
        {
            "id": f"r{i}",
            "source": [-3, 0.5 + i * side / 2],
            "destination": [2 * side + 2, 1.5 + i * side / 2],
        }
        for i in range(4)
    ]
    return {"map": {"obstacles": obstacles}, "robots": robots}


# Minutes of planning for today's planner (over 40 s at 1600 squares, bench/limits.py).
LONG = squares(2500)


def star(n):
    """One star polygon of ``n`` corners: a 1 MB body whose graph needs gigabytes."""
    corners = []
    for k in range(n):
        r = 100 if k % 2 == 0 else 60
        a = 2 * math.pi * k / n
        corners.append([500 + r * math.cos(a), 500 + r * math.sin(a)])
    return {
        "map": {"obstacles": [corners]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [1000, 1000]}],
    }


@pytest.fixture
def pool():
    p = PlanPool(1, 4, memory=1024**3)
    assert p.wait_ready(60)
    yield p
    p.close()


def wait_until(check, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(0.05)
    return False


def test_a_dead_idle_worker_is_replaced_without_traffic(pool):
    (pid,) = pool.pids()
    os.kill(pid, signal.SIGKILL)
    # Replaced (a new process started) within a second, ready soon after.
    assert wait_until(lambda: pool.pids()[0] != pid, 1.0)
    assert wait_until(pool.alive, 30)
    assert pool.restarts() == 1
    assert pool.submit(SMALL, picture=False, budget=30).result(60).kind == "ok"


def vm_size(pid):
    """Virtual size of a process in bytes: what ``RLIMIT_AS`` counts."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise AssertionError("no VmSize")


def test_a_plan_over_the_memory_cap_is_too_large_and_the_worker_replaced(pool):
    # A cap 256 MiB above an idle worker, and a map whose Python objects alone need
    # more: the cap is hit whatever the planner's own memory use.
    (pid,) = pool.pids()
    capped = PlanPool(1, 4, memory=vm_size(pid) + 256 * 1024**2)
    try:
        assert capped.wait_ready(60)
        (pid,) = capped.pids()
        outcome = capped.submit(squares(800_000), picture=False, budget=120).result(180)
        assert outcome.kind == "input_error" and outcome.message == TOO_LARGE
        assert capped.pids()[0] != pid and capped.restarts() == 1
        assert capped.submit(SMALL, picture=False, budget=30).result(60).kind == "ok"
    finally:
        capped.close()


def test_abandoned_plans_are_dropped_or_their_worker_replaced(pool):
    running = pool.submit(LONG, picture=False, budget=600)
    queued = pool.submit(LONG, picture=False, budget=600)
    time.sleep(0.5)
    pool.abandon(queued)
    pool.abandon(running)
    assert running.result(30).kind == "cancelled"
    assert queued.result(30).kind == "cancelled"
    t0 = time.monotonic()
    assert pool.submit(SMALL, picture=False, budget=30).result(60).kind == "ok"
    # The next plan waits for a fresh worker, not for two long plans.
    assert time.monotonic() - t0 < 30
    assert pool.restarts() == 1  # only the running plan cost a worker
