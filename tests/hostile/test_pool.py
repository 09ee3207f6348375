"""The worker pool heals itself (issue 10, items 1, 5 and 8), with real worker processes."""

import json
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


def test_abandoned_plans_are_dropped_or_stopped(pool):
    pids = pool.pids()
    running = pool.submit(LONG, picture=False, budget=600)
    queued = pool.submit(LONG, picture=False, budget=600)
    time.sleep(0.5)
    pool.abandon(queued)
    pool.abandon(running)
    assert running.result(30).kind == "cancelled"
    assert queued.result(30).kind == "cancelled"
    t0 = time.monotonic()
    assert pool.submit(SMALL, picture=False, budget=30).result(60).kind == "ok"
    # The next plan waits for neither long plan.
    assert time.monotonic() - t0 < 30
    # The running plan stopped at its next step (issue 28): no worker was replaced.
    assert pool.restarts() == 0 and pool.pids() == pids


def test_a_worker_that_does_not_stop_within_the_grace_is_replaced():
    # A stopped process cannot take the stop signal: as a worker inside compiled code.
    p = PlanPool(1, 2, stop_grace=1.0)
    try:
        assert p.wait_ready(60)
        (pid,) = p.pids()
        future = p.submit(LONG, picture=False, budget=0.5)
        time.sleep(0.2)
        os.kill(pid, signal.SIGSTOP)
        t0 = time.monotonic()
        outcome = future.result(30)
        assert outcome.kind == "timeout" and outcome.replaced
        # Killed once the budget (0.5 s) and the grace (1 s) had passed, not before.
        assert 1.0 < time.monotonic() - t0 + 0.2 < 5
        assert p.restarts() == 1 and p.pids() != [pid]
        assert p.submit(SMALL, picture=False, budget=30).result(60).kind == "ok"
    finally:
        p.close()


def test_plans_past_their_budget_stop_and_keep_their_worker(pool):
    from tests.hostile.test_bounded import heavy_plan

    request = heavy_plan(160, 60)
    reference = pool.submit(request, picture=False, budget=60).result(120)
    assert reference.kind == "ok"
    (pid,) = pool.pids()
    # Stopped at many points of the plan (graph, searches, lanes, checks, verification).
    for budget in (0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6):
        t0 = time.monotonic()
        outcome = pool.submit(request, picture=False, budget=budget).result(30)
        if outcome.kind == "ok":  # the map cache made the plan faster than the budget
            continue
        assert outcome.kind == "timeout" and not outcome.replaced, outcome
        assert time.monotonic() - t0 < budget + 5.0  # stopped within the default grace
    assert pool.pids() == [pid] and pool.restarts() == 0
    # A worker stopped eight times plans exactly what it planned before.
    again = pool.submit(request, picture=False, budget=60).result(120)
    features = [json.loads(o.body)["features"] for o in (reference, again)]
    assert features[0] == features[1]


def test_map_jobs_read_within_the_limits(pool):
    svg = '<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0' + "h1v1" * 600 + 'z"/></svg>'
    limits = {"max_obstacles": 10, "max_vertices": 1000}
    outcome = pool.submit(
        {"map": {"svg": svg}}, picture=False, budget=30, limits=limits, kind="map"
    )
    result = outcome.result(60)
    assert result.kind == "input_error" and "NIPATH_MAX_VERTICES" in result.message
    ok = pool.submit(
        {"map": {"svg": svg.replace("h1v1" * 600, "h1v1")}},
        picture=False,
        budget=30,
        limits=limits,
        kind="map",
    ).result(60)
    assert ok.kind == "ok" and b'"obstacles"' in ok.body


def test_budgets_of_a_microsecond_never_kill_the_worker(pool):
    """A stop that fires before the job starts leaves no armed timer behind.

    (It did: the timer was armed outside the job's try, a first stop escaped it with
    the timer re-armed, and the next one killed the idle worker with SIGALRM.)
    """
    (pid,) = pool.pids()
    for budget in (1e-300, 1e-80, 1e-9, 1e-6, 1e-9, 1e-6):
        for _ in range(3):
            outcome = pool.submit(SMALL, picture=False, budget=budget).result(60)
            assert outcome.kind in ("ok", "timeout"), outcome
    time.sleep(0.5)  # past a re-armed stop (0.1 s) had one been left
    assert pool.submit(SMALL, picture=False, budget=30).result(60).kind == "ok"
    assert pool.pids() == [pid] and pool.restarts() == 0
