"""Is the service responsive while both workers plan big floors?

Starts a real server with 2 workers and the size limits raised, sends two plans of a
random floor (default 1600 obstacles, 800 robots) at once, and probes ``/healthz``
every 50 ms while they run.  Prints the probes' latencies.  Run:

    python bench/responsive.py [--obstacles 1600]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import threading
import time
from pathlib import Path

import httpx
import orjson

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nipath.scenarios import random_pairs
from tests.e2e.server import Server


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--obstacles", type=int, default=1600)
    args = ap.parse_args()
    body = random_pairs(args.obstacles, args.obstacles // 2, seed=0, robot_radius=0.0).request
    data = orjson.dumps(body)
    server = Server(
        workers=2,
        time_budget=120,
        max_obstacles=100_000,
        max_vertices=1_000_000,
        max_robots=10_000,
    )
    try:
        statuses: list[int] = []

        def plan() -> None:
            r = httpx.post(
                server.url + "/plan",
                content=data,
                headers={"Content-Type": "application/json"},
                timeout=300,
            )
            statuses.append(r.status_code)

        threads = [threading.Thread(target=plan) for _ in range(2)]
        for t in threads:
            t.start()
        time.sleep(1.0)  # both plans reach their workers
        probes = []
        with httpx.Client(timeout=10) as client:
            while any(t.is_alive() for t in threads):
                t0 = time.perf_counter()
                client.get(server.url + "/healthz").raise_for_status()
                probes.append((time.perf_counter() - t0) * 1e3)
                time.sleep(0.05)
        for t in threads:
            t.join()
    finally:
        server.stop()
    probes.sort()
    print(f"two plans of {args.obstacles} obstacles at once: statuses {statuses}")
    print("| probes | median ms | p99 ms | max ms |")
    print("|---|---|---|---|")
    p99 = probes[min(len(probes) - 1, int(0.99 * len(probes)))]
    print(f"| {len(probes)} | {statistics.median(probes):.1f} | {p99:.1f} | {probes[-1]:.1f} |")
    return 0 if probes and p99 < 50 else 1


if __name__ == "__main__":
    sys.exit(main())
