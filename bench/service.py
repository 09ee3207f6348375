"""HTTP service throughput and latency, next to the same plans called in-process.

Plans: small (4 square obstacles, 4 robots) and medium (the hexagons of docs/design.md §6, k = 6, 40
robots).  For each, requests per second and p50 / p99 latency at concurrency 1, 4 and 16
against a local server with 1 and with 2 worker processes.  Run from the repository root:

    .venv/bin/python bench/service.py [--small 200] [--medium 48]
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import time
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import nipath
from nipath.scenarios import scenario
from tests.e2e.server import Server

PLANS = {
    "small": scenario("square", 2, 1, 1, robots=4).request,
    "medium": scenario("hexagon", 6, 1, 1, robots=40).request,
}


WARMUP = 5


def pct(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, round(q * (len(values) - 1)))]


def load_sequential(url, body, total):
    """Concurrency 1: one client, one connection, one request after another."""
    latencies = []
    with httpx.Client(timeout=300) as client:
        for _ in range(WARMUP):  # steady state: warm connection, worker and caches
            client.post(url, json=body)
        t0 = time.perf_counter()
        for _ in range(total):
            t = time.perf_counter()
            r = client.post(url, json=body)
            latencies.append(time.perf_counter() - t)
            assert r.status_code == 200, r.text
        wall = time.perf_counter() - t0
    return total / wall, pct(latencies, 0.5), pct(latencies, 0.99)


async def load(url, body, total, concurrency):
    latencies = []
    codes = []
    sem = asyncio.Semaphore(concurrency)
    async with httpx.AsyncClient(
        timeout=300,
        limits=httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency),
    ) as client:
        for _ in range(WARMUP):  # steady state: warm connections, workers and caches
            await asyncio.gather(*(client.post(url, json=body) for _ in range(concurrency)))

        async def one():
            async with sem:
                t = time.perf_counter()
                r = await client.post(url, json=body)
                latencies.append(time.perf_counter() - t)
                codes.append(r.status_code)

        t0 = time.perf_counter()
        await asyncio.gather(*(one() for _ in range(total)))
        wall = time.perf_counter() - t0
    assert set(codes) == {200}, codes
    return total / wall, pct(latencies, 0.5), pct(latencies, 0.99)


def in_process(body, n):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        nipath.plan_json(body)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", type=int, default=200, help="requests per small-plan run")
    ap.add_argument("--medium", type=int, default=48, help="requests per medium-plan run")
    args = ap.parse_args()
    base = {name: in_process(body, 30 if name == "small" else 5) for name, body in PLANS.items()}
    rows = []
    for workers in (1, 2):
        server = Server(workers=workers, queue_size=256)
        try:
            for name, body in PLANS.items():
                total = args.small if name == "small" else args.medium
                for c in (1, 4, 16):
                    url = server.url + "/plan"
                    rps, p50, p99 = (
                        load_sequential(url, body, total)
                        if c == 1
                        else asyncio.run(load(url, body, total, c))
                    )
                    rows.append((workers, name, c, rps, p50, p99))
        finally:
            server.close()
    print(
        "in-process plan_json, median: "
        + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in base.items())
    )
    print()
    print("| workers | plan | concurrency | req/s | p50 ms | p99 ms |")
    print("|---|---|---|---|---|---|")
    for w, name, c, rps, p50, p99 in rows:
        print(f"| {w} | {name} | {c} | {rps:.1f} | {p50 * 1e3:.1f} | {p99 * 1e3:.1f} |")
    small_p50 = next(r[4] for r in rows if r[0] == 1 and r[1] == "small" and r[2] == 1)
    overhead = (small_p50 - base["small"]) * 1e3
    rps = {
        w: next(r[3] for r in rows if r[0] == w and r[1] == "medium" and r[2] == 16) for w in (1, 2)
    }
    print()
    print(f"HTTP overhead, small plan, p50 over in-process: {overhead:.2f} ms (target < 5 ms)")
    print(
        f"medium plan throughput at concurrency 16, 2 workers / 1 worker: "
        f"{rps[2] / rps[1]:.2f}x (target >= 1.7x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
