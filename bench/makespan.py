"""Makespan: `timed`, and wave plans ordered by waits against the "wave k-1 has arrived" rule.

    .venv/bin/python bench/makespan.py [--quick]

For each floor (aisles and random convex obstacles, with footprints) and strategy
(`thesis` and `lanes` with waves, and `timed`), it prints the robots planned (of those
that plan alone), the waves, the holds, the makespan divided by the lower bound (the
longest trip of a robot alone on the map, each planned alone with the same options)
for the nominal schedule of the waits (what `plan_json` answers) and, for the wave
strategies, under the wave rule on the same paths; the sum of trip times (holds
included) over the sum of the trips alone; and the time to plan.
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path

import nipath
from nipath.cli import _read_map
from nipath.motion import parse_motion, timing
from nipath.scenarios import aisles, random_pairs

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

MOTION = {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.8, "max_lateral_accel": 0.3}


def floors(quick: bool):
    sizes = ((20, 24), (40, 50)) if quick else ((20, 24), (40, 50), (80, 100))
    for racks, robots in sizes:
        yield f"aisles-{racks}", aisles(racks, robots, seed=0).request
    for obstacles, robots in ((25, 25),) if quick else ((25, 25), (50, 50)):
        yield f"random-{obstacles}", random_pairs(obstacles, robots, seed=0).request
    # The hand-drawn hall (examples/hall.svg): single-lane aisles, docks, chargers.
    hall = json.loads((EXAMPLES / "hall.json").read_text())
    hall.pop("strategy", None)
    hall.pop("motion", None)
    yield "hall", {**hall, "map": _read_map(str(EXAMPLES / "hall.svg"))}


def alone(request, robot):
    req = {**request, "robots": [robot], "waves": False}
    body = nipath.plan_json(req)
    d = body["features"][0]["properties"].get("duration_s")
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the two smaller floors of each kind")
    args = ap.parse_args()
    motion = parse_motion(MOTION)
    assert motion is not None
    head = (
        f"{'floor':12} {'strategy':8} {'planned':>9} {'waves':>5} {'holds':>5} "
        f"{'waits/LB':>9} {'waves/LB':>9} {'sum/alone':>9} {'plan s':>7}"
    )
    print(head)
    print("-" * len(head))
    for name, request in floors(args.quick):
        solo = {r["id"]: alone({**request, "motion": MOTION}, r) for r in request["robots"]}
        can = [k for k, d in solo.items() if d is not None]
        bound = max((solo[k] for k in can), default=0.0)
        for strategy in ("thesis", "lanes", "timed"):
            req = {**request, "strategy": strategy, "waves": strategy != "timed"}
            req["motion"] = MOTION
            t0 = time.perf_counter()
            body = nipath.plan_json(req)
            dt = time.perf_counter() - t0
            s = body["summary"]
            assert s["verified"], s["violations"]
            planned = [f for f in body["features"] if f["properties"]["status"] == "planned"]
            trips = sum(f["properties"]["duration_s"] for f in planned)
            alone_trips = sum(solo[f["id"]] or 0.0 for f in planned)
            if strategy == "timed":
                rule = "-"
            else:
                old = copy.deepcopy(body)
                for f in old["features"]:
                    f["properties"].pop("waits", None)
                rule = f"{timing(old, motion).makespan_s / bound:.2f}"
            holds = sum(len(f["properties"]["waits"]) for f in planned)
            ok = sum(f["id"] in can for f in planned)
            print(
                f"{name:12} {strategy:8} {ok:>4}/{len(can):<4} {s['waves']:>5} "
                f"{holds:>5} {s['makespan_s'] / bound:>9.2f} {rule:>9} "
                f"{trips / alone_trips:>9.2f} {dt:>7.2f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
