"""What timing and VDA 5050 orders add to a plan: plan time vs order-building time.

For 40-robot plans of the suite (docs/design.md §6) (the hexagon k = 6 plan is bench/service.py's
"medium"), medians over ``--repeat`` runs of:

* ``plan``: ``nipath.plan_json`` without ``motion``;
* ``timing``: ``nipath.motion.add_timing`` on its response (speed profiles, ``times``,
  waves), which ``plan_json`` does when the request has ``motion``;
* ``orders``: ``nipath.to_vda5050`` on the timed response (NURBS, corridors, headers).

``ratio`` is (timing + orders) / plan; the target is at most 10 %.  Run from the
repository root:

    .venv/bin/python bench/vda5050.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import copy
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import nipath
from nipath.motion import add_timing, parse_motion
from nipath.scenarios import scenario

CASES = [
    ("hexagon", 6, 1, 1),
    ("square", 5, 1, 2),
    ("triangle", 7, 2, 3),
    ("square", 9, 2, 4),
]
MOTION = {"max_speed": 1.5, "max_accel": 0.5, "max_lateral_accel": 0.4, "units_per_meter": 10}


def median_ms(fn, repeat, prepare=lambda: None):
    times = []
    for _ in range(repeat):
        arg = prepare()
        t0 = time.perf_counter()
        fn(arg)
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    motion = parse_motion(MOTION)
    print(f"40 robots, median of {args.repeat} runs (ms)\n")
    header = (
        f"{'case':20} {'planned':>7} {'plan':>8} {'timing':>8} {'orders':>8} {'orders/robot':>12}"
        f" {'ratio':>7}"
    )
    print(header)
    print("-" * len(header))
    for shape, k, pattern, formation in CASES:
        req = scenario(shape, k, pattern, formation, robots=40).request
        body = nipath.plan_json(copy.deepcopy(req))  # also the warm-up
        plan_ms = median_ms(nipath.plan_json, args.repeat, lambda r=req: copy.deepcopy(r))
        timing_ms = median_ms(
            lambda b: add_timing(b, motion), args.repeat, lambda b=body: copy.deepcopy(b)
        )
        timed = copy.deepcopy(body)
        add_timing(timed, motion)
        full = {**req, "motion": MOTION}
        orders_ms = median_ms(
            lambda b, f=full: nipath.to_vda5050(f, b), args.repeat, lambda t=timed: t
        )
        planned = body["summary"]["planned"]
        name = f"{shape} k={k} p{pattern} f{formation}"
        print(
            f"{name:20} {planned:>7} {plan_ms:>8.1f} {timing_ms:>8.1f} {orders_ms:>8.1f}"
            f" {orders_ms / max(planned, 1):>12.2f} {(timing_ms + orders_ms) / plan_ms:>7.1%}"
        )


if __name__ == "__main__":
    main()
