"""Soak: minutes of mixed valid, invalid and hostile traffic against a real server.

A server process (``python -m service``, 2 workers) on loopback gets ``--concurrency``
clients that each send, one after another, a random request of these kinds:

* valid: small thesis plans as JSON, the same as a picture, an SVG map as multipart;
* invalid: schema errors, a source inside an obstacle, broken JSON, a wrong content
  type, a body over the limit, a bad ``X-Request-ID``, an unknown method;
* hostile: a ``<use>`` bomb, 1e300 coordinates, multipart without a boundary, a plan
  over the worker memory cap, a client that leaves after 0.5 s, an upload that stalls;
* issue 28: ``POST /map`` of valid maps and of the hostile corpus
  (``tests/hostile/corpus.py``: 30 KB lengths and points, a 2 MB path, CSS and
  transform bombs, 50 000 rects, GeoJSON with 40 000 features), the same maps in
  ``POST /plan``, duplicate JSON keys, ``?time_budget=1e-9``, an upload trickling one
  byte a second, and ``HEAD`` on ``/metrics``.

Every ``--kill-every`` seconds a random worker is killed with SIGKILL.  The resident
memory of the server and of every worker is sampled each second.  At the end it
prints requests sent and answered (a client that left on purpose is counted apart),
answers by status, p50 / p99 latency, peak RSS per process, RSS of the server in the
first and the last minute, and worker restarts::

    .venv/bin/python bench/soak.py --minutes 3

A probe process asks ``/healthz`` every 10 ms throughout; its p50 / p99 / max are
printed.  It exits with status 1 if a request the client waited for got no answer,
if the server's RSS ever went more than 300 MiB over its first sample, or if the
``/healthz`` p99 was 100 ms or more.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nipath.scenarios import scenario
from tests.e2e.server import Server
from tests.hostile.corpus import geojson_maps, svg_maps
from tests.hostile.test_server import PROBE

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'
SVG_MAP = (
    f'<svg {NS} width="100" height="60">'
    '<g transform="translate(40,20)"><rect id="shelf" width="20" height="20"/></g></svg>'
)
SVG_ROBOTS = {"robots": [{"id": "a", "source": [10, 30], "destination": [90, 30]}]}
SMALL = [
    scenario(shape, k, 1, f, robots=n).request
    for shape, k, f, n in [("square", 2, 1, 4), ("triangle", 3, 2, 6), ("hexagon", 4, 3, 8)]
]


def use_bomb() -> str:
    parts = ['<g id="g0"><rect width="1" height="1"/></g>']
    for i in range(1, 9):
        parts.append(f'<g id="g{i}">' + f'<use xlink:href="#g{i - 1}"/>' * 10 + "</g>")
    return f"<svg {NS}><defs>{''.join(parts)}</defs><use xlink:href='#g8'/></svg>"


def star(n: int) -> dict[str, object]:
    import math

    corners = [
        [
            500 + (100 if k % 2 == 0 else 60) * math.cos(2 * math.pi * k / n),
            500 + (100 if k % 2 == 0 else 60) * math.sin(2 * math.pi * k / n),
        ]
        for k in range(n)
    ]
    return {
        "map": {"obstacles": [corners]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [1000, 1000]}],
    }


def long_plan() -> dict[str, object]:
    obstacles = [
        [[2 * x, 2 * y], [2 * x + 1, 2 * y], [2 * x + 1, 2 * y + 1], [2 * x, 2 * y + 1]]
        for x in range(28)
        for y in range(28)
    ]
    return {
        "map": {"obstacles": obstacles},
        "robots": [{"id": "a", "source": [-3, 0.5], "destination": [60, 55.5]}],
    }


LONG = long_plan()
STAR = star(30_000)
INSIDE = {
    "map": {"obstacles": [[[0, 0], [4, 0], [4, 4], [0, 4]]]},
    "robots": [{"id": "a", "source": [2, 2], "destination": [9, 9]}],
}


# Encoded once: the client's own JSON encoding of a 2 MB path would slow the soak.
HOSTILE_MAPS = [json.dumps({"map": {"svg": text}}).encode() for text in svg_maps().values()] + [
    json.dumps({"map": m}).encode() for m in geojson_maps().values()
]
HOSTILE_PLANS = [
    json.dumps({"map": {"svg": text}, **SVG_ROBOTS}).encode() for text in svg_maps().values()
]
DUPLICATE = b'{"map": {"obstacles": []}, "robots": [], "robots": []}'


async def trickled_upload(port: int) -> int | None:
    """Send a body one byte a second: the server must answer 408 within seconds."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(
        b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: 1000\r\n\r\n"
    )
    try:
        for _ in range(30):
            writer.write(b" ")
            await writer.drain()
            try:
                line = await asyncio.wait_for(reader.readline(), 1.0)
            except TimeoutError:
                continue
            return int(line.split()[1]) if line else None
        return None
    except OSError:
        return None
    finally:
        writer.close()


def multipart(parts: list[tuple[str, bytes]], boundary: str = "b0") -> bytes:
    body = b"".join(
        f'--{boundary}\r\nContent-Disposition: form-data; name="{n}"\r\n\r\n'.encode() + v + b"\r\n"
        for n, v in parts
    )
    return body + f"--{boundary}--\r\n".encode()


async def stalled_upload(port: int) -> int | None:
    """Send half a body and stall: the server must answer 408 and close."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(
        b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: 2000000\r\n\r\n" + b"[" + b" " * 999_999
    )
    await writer.drain()
    try:
        line = await asyncio.wait_for(reader.readline(), 30)
    finally:
        writer.close()
    return int(line.split()[1]) if line else None


async def one(
    client: httpx.AsyncClient, url: str, port: int, rng: random.Random
) -> tuple[str, object]:
    """Send one random request; return its kind and its status (or what went wrong)."""
    kind = rng.choices(
        [
            "plan",
            "picture",
            "svg-multipart",
            "schema",
            "inside",
            "bad-json",
            "media-type",
            "too-large",
            "bad-request-id",
            "method",
            "use-bomb",
            "huge-number",
            "no-boundary",
            "memory",
            "abandon",
            "stall",
            "map",
            "hostile-map",
            "hostile-plan",
            "duplicate-keys",
            "tiny-budget",
            "trickle",
            "head",
        ],
        weights=[30, 6, 6, 6, 4, 3, 3, 2, 3, 2, 3, 3, 3, 1, 3, 1, 8, 6, 3, 2, 2, 1, 2],
    )[0]
    plan = url + "/plan"
    json_type = {"content-type": "application/json"}
    if kind == "stall":
        return kind, await stalled_upload(port)
    if kind == "trickle":
        return kind, await trickled_upload(port)
    if kind == "map":
        body = rng.choice([{"map": {"svg": SVG_MAP}}, {"map": SMALL[0]["map"]}])
        r = await client.post(url + "/map", json=body)
        return kind, r.status_code
    if kind == "hostile-map":
        r = await client.post(url + "/map", content=rng.choice(HOSTILE_MAPS), headers=json_type)
        return kind, r.status_code
    if kind == "hostile-plan":
        r = await client.post(plan, content=rng.choice(HOSTILE_PLANS), headers=json_type)
        return kind, r.status_code
    if kind == "duplicate-keys":
        r = await client.post(plan, content=DUPLICATE, headers=json_type)
        return kind, r.status_code
    if kind == "tiny-budget":
        r = await client.post(plan + "?time_budget=1e-9", json=rng.choice(SMALL))
        return kind, r.status_code
    if kind == "head":
        r = await client.head(url + "/metrics")
        return kind, r.status_code
    if kind == "abandon":
        try:
            await client.post(plan, json=LONG, timeout=0.5)
        except httpx.TimeoutException:
            return kind, "left"
        return kind, "answered-early"
    if kind == "plan":
        r = await client.post(plan, json=rng.choice(SMALL))
    elif kind == "picture":
        r = await client.post(plan, json=rng.choice(SMALL), headers={"Accept": "image/svg+xml"})
    elif kind == "svg-multipart":
        r = await client.post(
            plan,
            files={
                "map": ("m.svg", SVG_MAP, "image/svg+xml"),
                "request": ("r.json", json.dumps(SVG_ROBOTS), "application/json"),
            },
        )
    elif kind == "schema":
        r = await client.post(
            plan, json={"robots": [{"id": 3, "source": "x"}], "turning_raduis": 1}
        )
    elif kind == "inside":
        r = await client.post(plan, json=INSIDE)
    elif kind == "bad-json":
        r = await client.post(
            plan, content=b'{"robots": [', headers={"content-type": "application/json"}
        )
    elif kind == "media-type":
        r = await client.post(plan, content=b"robots", headers={"content-type": "text/plain"})
    elif kind == "too-large":
        r = await client.post(
            plan, content=b" " * 9_000_000, headers={"content-type": "application/json"}
        )
    elif kind == "bad-request-id":
        r = await client.get(
            url + "/healthz", headers={"X-Request-ID": "caf\u00e9\x01".encode("latin-1")}
        )
    elif kind == "method":
        r = await client.request(f"BREW{rng.randrange(1000)}", plan)
    elif kind == "use-bomb":
        r = await client.post(plan, json={"map": {"svg": use_bomb()}, **SVG_ROBOTS})
    elif kind == "huge-number":
        svg = f'<svg {NS}><circle id="c" r="1e300"/></svg>'
        r = await client.post(plan, json={"map": {"svg": svg}, **SVG_ROBOTS})
    elif kind == "no-boundary":
        r = await client.post(
            plan,
            content=multipart([("request", b"{}")]),
            headers={"content-type": "multipart/form-data"},
        )
    else:  # memory
        r = await client.post(plan, json=STAR)
    return kind, r.status_code


def rss_mib(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


async def soak(args: argparse.Namespace) -> int:
    server = Server(
        workers=2,
        read_timeout=5,
        time_budget=10,
        worker_memory=1024**3,
        max_obstacles=1000,  # the long plans a client leaves, and the memory hogs
        max_vertices=100_000,
        queue_size=64,
    )
    rng = random.Random(args.seed)
    end = time.monotonic() + 60 * args.minutes
    results: list[tuple[str, object, float]] = []
    peaks: dict[int, float] = {}
    server_rss: list[tuple[float, float]] = []
    kills = 0
    initial = set(server.workers())
    seen = set(initial)
    t_start = time.monotonic()
    # Its own process: this one's event loop is busy with the clients.
    probe = subprocess.Popen(
        [sys.executable, "-c", PROBE, server.url + "/healthz", str(60 * args.minutes)],
        stdout=subprocess.PIPE,
    )

    async def client_loop() -> None:
        async with httpx.AsyncClient(timeout=60) as client:
            while time.monotonic() < end:
                t0 = time.perf_counter()
                try:
                    kind, status = await one(client, server.url, server.port, rng)
                except (TimeoutError, httpx.HTTPError, OSError) as err:
                    kind, status = "error", type(err).__name__
                results.append((kind, status, time.perf_counter() - t0))

    async def sampler() -> None:
        nonlocal kills
        next_kill = time.monotonic() + args.kill_every
        while time.monotonic() < end:
            pids = [server.proc.pid, *server.workers()]
            seen.update(pids[1:])
            for pid in pids:
                peaks[pid] = max(peaks.get(pid, 0.0), rss_mib(pid))
            server_rss.append((time.monotonic() - t_start, rss_mib(server.proc.pid)))
            if time.monotonic() >= next_kill and len(pids) > 1:
                os.kill(rng.choice(pids[1:]), signal.SIGKILL)
                kills += 1
                next_kill += args.kill_every
            await asyncio.sleep(1)

    try:
        await asyncio.gather(sampler(), *(client_loop() for _ in range(args.concurrency)))
        out, _ = probe.communicate(timeout=120)
        await asyncio.sleep(2)
        ready = httpx.get(server.url + "/readyz").status_code
    finally:
        server.close()

    health = sorted(float(v) for v in out.split())
    report(args, results, peaks, server_rss, kills, seen, initial, ready, server.proc.pid)
    hq = statistics.quantiles(health, n=100) if len(health) > 1 else [0.0] * 99
    print(
        f"/healthz probe: {len(health)} answers, p50 {1000 * hq[49]:.1f} ms, "
        f"p99 {1000 * hq[98]:.1f} ms, max {1000 * health[-1]:.1f} ms"
    )
    unanswered = [r for r in results if r[0] == "error" or r[1] is None]
    start = server_rss[0][1]
    top = max(v for _, v in server_rss)
    print(f"server RSS: first sample {start:.0f} MiB, peak {top:.0f} MiB (+{top - start:.0f})")
    bounded = top - start <= 300
    return 0 if not unanswered and bounded and hq[98] < 0.1 and ready == 200 else 1


def report(args, results, peaks, server_rss, kills, seen, initial, ready, server_pid) -> None:
    statuses = Counter(str(status) for _, status, _ in results)
    waited = [s for k, st, s in results if k not in ("abandon",)]
    unanswered = sum(1 for k, st, _ in results if k == "error" or st is None)
    left = sum(1 for k, st, _ in results if k == "abandon" and st == "left")
    q = statistics.quantiles(waited, n=100) if len(waited) > 1 else [0.0] * 99
    first = [v for t, v in server_rss if t < 60]
    last = [v for t, v in server_rss if t >= server_rss[-1][0] - 60]
    print(
        f"soak: {args.minutes:g} min, {args.concurrency} clients, a worker killed every "
        f"{args.kill_every:g} s, seed {args.seed}\n"
    )
    print("| requests sent | answered | unanswered | left on purpose | p50 (s) | p99 (s) |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    print(
        f"| {len(results)} | {len(results) - unanswered - left} | {unanswered} | {left} "
        f"| {q[49]:.3f} | {q[98]:.3f} |\n"
    )
    print("| status | count |\n| --- | ---: |")
    for status, n in sorted(statuses.items()):
        print(f"| {status} | {n} |")
    print("\n| process | peak RSS (MiB) |\n| --- | ---: |")
    print(f"| server | {peaks.get(server_pid, 0):.0f} |")
    workers = sorted((p for p in peaks if p != server_pid), key=lambda p: -peaks[p])
    print(
        f"| workers ({len(workers)} processes over the run), highest | "
        f"{peaks[workers[0]] if workers else 0:.0f} |"
    )
    median = statistics.median([peaks[p] for p in workers]) if workers else 0.0
    print(f"| workers, median | {median:.0f} |")
    print(
        f"\nserver RSS: first minute median {statistics.median(first):.0f} MiB, "
        f"last minute median {statistics.median(last):.0f} MiB"
    )
    print(
        f"worker kills: {kills}; workers started after the first: {len(seen - initial)} "
        f"(kills, time budgets, memory caps); /readyz at the end: {ready}"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=3.0)
    ap.add_argument("--concurrency", type=int, default=8)
    ap.add_argument("--kill-every", type=float, default=20.0, help="seconds between worker kills")
    ap.add_argument("--seed", type=int, default=1)
    return asyncio.run(soak(ap.parse_args()))


if __name__ == "__main__":
    sys.exit(main())
