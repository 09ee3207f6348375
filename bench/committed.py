"""Planning new robots among committed and parked ones: warm (map cached) against cold.

    python bench/committed.py                 # 1000 racks, 300 committed, 100 parked, 10 new
    python bench/committed.py --committed 100 --parked 50 --new 5 --repeat 5

The fleet comes from one timed plan of ``committed`` robots from the docks, advanced
``--at`` seconds (robots that arrived by then are parked too), plus ``parked`` robots
standing at docks.  Each row times ``nipath.plan_json`` on the same request: cold (the
map cache cleared first) and warm (the map cached), and prints the split of the warm
plan's time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

import nipath
from nipath import mapcache
from nipath.scenarios import aisles
from nipath.shift import MOTION, _spots


def build(committed: int, parked: int, new: int, racks: int, at: float, seed: int) -> dict:
    """Return the request: ``new`` robots among the fleet on the floor."""
    total = committed + parked + new
    floor = aisles(racks, total, seed=seed, per_row=25)
    base = {k: v for k, v in floor.request.items() if k != "robots"}
    base |= {"strategy": "timed", "motion": MOTION}
    robots = floor.request["robots"]
    first = {**base, "robots": robots[:committed]}
    body = nipath.plan_json(first)
    state = nipath.advance(first, body, at)
    docks = [r["source"] for r in robots[committed:]]
    taken = {tuple(r["destination"]) for r in robots[:committed]}
    rng = np.random.default_rng(seed)
    free = [s for s in _spots(base["map"]["obstacles"]) if s not in taken]
    picks = rng.choice(len(free), size=new, replace=False)
    news = [{"id": f"n{k}", "source": docks[k], "destination": list(free[p])}
            for k, p in enumerate(picks.tolist())]  # fmt: skip
    still = [{"id": f"p{k}", "position": d} for k, d in enumerate(docks[new:])]
    return {**base, "robots": news, "committed": state["committed"],
            "parked": state["parked"] + still}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--committed", type=int, default=300)
    ap.add_argument("--parked", type=int, default=100)
    ap.add_argument("--new", type=int, default=10)
    ap.add_argument("--racks", type=int, default=1000)
    ap.add_argument("--at", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    req = build(args.committed, args.parked, args.new, args.racks, args.at, args.seed)
    sys.stdout.write(f"built the fleet in {time.perf_counter() - t0:.1f} s: "
                     f"{len(req['committed'])} committed, {len(req['parked'])} parked, "
                     f"{len(req['robots'])} new\n")  # fmt: skip
    cold, warm = [], []
    last = {}
    for _ in range(args.repeat):
        mapcache.clear()
        t = time.perf_counter()
        nipath.plan_json(req)
        cold.append(time.perf_counter() - t)
        t = time.perf_counter()
        last = nipath.plan_json(req)
        warm.append(time.perf_counter() - t)
    s = last["summary"]
    sys.stdout.write(
        "\n| plan | median ms | min ms |\n|---|---:|---:|\n"
        f"| cold (map built) | {1000 * statistics.median(cold):.0f} | {1000 * min(cold):.0f} |\n"
        f"| warm (map cached) | {1000 * statistics.median(warm):.0f} | {1000 * min(warm):.0f} |\n"
        f"\nwarm / cold: {statistics.median(warm) / statistics.median(cold):.2f}; "
        f"planned {s['planned']}/{s['robots']}, verified {s['verified']}\n"
        f"warm split (ms): {s['timings_ms']}\n"
    )
    return 0 if s["verified"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
