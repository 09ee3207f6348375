"""What the map cache saves: cold against warm ``plan_json`` on one big floor.

A floor of 1000 racks (``aisles(1000, 410, seed=3, per_row=25)``, rows of 25) with 10
of its robots, planned by ``nipath.plan_json`` in one process: *cold* with the cache
emptied before each plan (every map-only part built), *warm* with the map built by an
earlier plan (the same request, and another 10 robots of the floor each time, so the
robots' own work is not cached).  Each figure is the median of ``--repeats`` plans;
every warm answer is checked to be the cold answer byte for byte (outside
``timings_ms``).  Prints one row per case, with the stages that changed (their
``timings_ms``, cold -> warm).  With ``--http``, the same plans go to a real server
with one worker, ``NIPATH_MAP_CACHE_BYTES=0`` (cold) and the default (warm, after one
plan of the floor), timed at the client.  Run:

    python bench/mapcache.py [--repeats 5] [--racks 1000] [--http]
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import nipath
from nipath import mapcache
from nipath.scenarios import aisles

_MOTION = {"max_speed": 1.0, "max_accel": 0.5}
_CASES = [
    ("timed", {"strategy": "timed"}),
    ("timed + motion", {"strategy": "timed", "motion": _MOTION}),
    ("lanes", {}),
]


def _plan(request: dict[str, Any]) -> tuple[float, dict[str, float], bytes]:
    t0 = time.perf_counter()
    out = nipath.plan_json(copy.deepcopy(request))
    wall = time.perf_counter() - t0
    timings = out["summary"].pop("timings_ms")
    return wall * 1000.0, timings, json.dumps(out, sort_keys=True).encode()


def _median(rows: list[dict[str, float]], key: str) -> float:
    return statistics.median(r.get(key, 0.0) for r in rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--racks", type=int, default=1000)
    ap.add_argument("--robots", type=int, default=10)
    ap.add_argument("--http", action="store_true", help="through a real server")
    args = ap.parse_args()
    floor = aisles(args.racks, 41 * args.racks // 100, seed=3, per_row=25).request
    everyone = floor["robots"]
    n = args.robots
    cases = _CASES
    if args.http:
        return _http(floor, n, args.repeats)
    nipath.warm_up()
    print(f"aisles({args.racks}, seed=3, per_row=25): {n} robots, median of {args.repeats}")
    head = (
        f"{'case':16s} {'cold ms':>9s} {'warm ms':>9s} {'ratio':>6s}   "
        f"{'validation':>15s} {'graph':>15s} {'verification':>15s}"
    )
    print(head)
    print("-" * len(head))
    for name, extra in cases:
        cold: list[dict[str, float]] = []
        warm: list[dict[str, float]] = []
        for k in range(args.repeats):
            # Another n robots of the floor each time.
            robots = [everyone[(n * k + i) % len(everyone)] for i in range(n)]
            request = {**floor, **extra, "robots": robots}
            mapcache.clear()
            wall, t, cold_body = _plan(request)
            cold.append({**t, "wall": wall})
            # Warm: the map built by a plan of other robots on it.
            mapcache.clear()
            _plan({**request, "robots": everyone[-n:]})
            wall, t, warm_body = _plan(request)
            if warm_body != cold_body:
                print(f"{name}: the warm answer differs from the cold one", file=sys.stderr)
                return 1
            warm.append({**t, "wall": wall})
        c, w = _median(cold, "wall"), _median(warm, "wall")

        def pair(key: str, cold: list[dict[str, float]] = cold, warm: Any = warm) -> str:
            return f"{_median(cold, key):6.0f} -> {_median(warm, key):5.0f}"

        print(
            f"{name:16s} {c:9.0f} {w:9.0f} {c / w:5.1f}x   "
            f"{pair('validation'):>15s} {pair('visibility_graph'):>15s} "
            f"{pair('verification'):>15s}"
        )
    stats = mapcache.stats()
    print(f"\nthe floor's entry: {stats['bytes'] / 1e6:.1f} MB (estimated); cache {stats}")
    return 0


def _http(floor: dict[str, Any], n: int, repeats: int) -> int:
    """Cold and warm plans over HTTP: two servers, the cache off and on."""
    import httpx
    import orjson

    from tests.e2e.server import Server

    everyone = floor["robots"]
    print(f"over HTTP, one worker: {n} robots, median of {repeats}")
    head = f"{'case':16s} {'cold ms':>9s} {'warm ms':>9s} {'ratio':>6s}"
    print(head)
    print("-" * len(head))
    times: dict[str, dict[str, list[float]]] = {name: {} for name, _ in _CASES}
    bodies: dict[tuple[str, int], dict[str, bytes]] = {}
    for label, size in (("cold", 0), ("warm", mapcache.DEFAULT_MAX_BYTES)):
        server = Server(workers=1, time_budget=300, map_cache_bytes=size)
        try:
            with httpx.Client(base_url=server.url, timeout=600) as client:
                for name, extra in _CASES:
                    # One plan of the floor first (the warm server builds its map).
                    client.post("/plan", json={**floor, **extra, "robots": everyone[-n:]})
                    for k in range(repeats):
                        robots = [everyone[(n * k + i) % len(everyone)] for i in range(n)]
                        data = orjson.dumps({**floor, **extra, "robots": robots})
                        t0 = time.perf_counter()
                        r = client.post(
                            "/plan", content=data, headers={"Content-Type": "application/json"}
                        )
                        times[name].setdefault(label, []).append(time.perf_counter() - t0)
                        r.raise_for_status()
                        body = r.json()
                        body["summary"].pop("timings_ms")
                        bodies.setdefault((name, k), {})[label] = orjson.dumps(
                            body, option=orjson.OPT_SORT_KEYS
                        )
        finally:
            server.stop()
    if any(len(set(b.values())) != 1 for b in bodies.values()):
        print("a warm answer differs from the cold one", file=sys.stderr)
        return 1
    for name, _ in _CASES:
        c = statistics.median(times[name]["cold"]) * 1000.0
        w = statistics.median(times[name]["warm"]) * 1000.0
        print(f"{name:16s} {c:9.0f} {w:9.0f} {c / w:5.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
