"""What the map cache saves: cold against warm ``plan_json`` on one big floor.

A floor of 1000 racks (``aisles(1000, 410, seed=3, per_row=25)``, rows of 25) with 10
of its robots, planned by ``nipath.plan_json`` in one process: *cold* with the cache
emptied before each plan (every map-only part built), *warm* with the map built by an
earlier plan (the same request, and another 10 robots of the floor each time, so the
robots' own work is not cached).  Each figure is the median of ``--repeats`` plans;
every warm answer is checked to be the cold answer byte for byte (outside
``timings_ms``).  Prints one row per case, with the stages that changed (their
``timings_ms``, cold -> warm).  Run:

    python bench/mapcache.py [--repeats 5] [--racks 1000]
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
    args = ap.parse_args()
    floor = aisles(args.racks, 41 * args.racks // 100, seed=3, per_row=25).request
    everyone = floor["robots"]
    n = args.robots
    motion = {"max_speed": 1.0, "max_accel": 0.5}
    cases = [
        ("timed", {"strategy": "timed"}),
        ("timed + motion", {"strategy": "timed", "motion": motion}),
        ("lanes", {}),
    ]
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


if __name__ == "__main__":
    raise SystemExit(main())
