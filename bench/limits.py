"""How large a request today's planner finishes within the service's time budget.

Three families, each grown until a plan takes longer than the budget (default 30 s):

* ``obstacles``: a grid of unit squares two apart, with 4 robots across it;
* ``vertices``: one star polygon of that many corners (all convex ones are graph nodes),
  with 4 robots around it;
* ``robots``: robots in two facing columns across 20 squares;
* ``thesis-robots``: the thesis map of 9 x 9 hexagons (``scenario("hexagon", 9, 1, 1)``)
  with that many robots, turning radius 10.

Each size is planned once in a fresh process per family (``nipath.plan_json``, the
work a worker does) and its wall time, peak RSS and planned robots are printed::

    .venv/bin/python bench/limits.py                 # all families, 30 s budget
    .venv/bin/python bench/limits.py --family robots --budget 10

The service's default NIPATH_MAX_* are chosen from this table (see the README).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import resource
import time
from typing import Any

SIZES = {
    "obstacles": [100, 200, 400, 800, 1000, 1200, 1600],
    "vertices": [250, 500, 1000, 1500, 2000, 5000],
    "robots": [25, 50, 100, 200, 400, 800, 1600],
    "thesis-robots": [40, 80, 160, 320, 640, 1000],
}


def squares(n: int) -> dict[str, Any]:
    side = math.ceil(math.sqrt(n))
    obstacles = []
    for k in range(n):
        x, y = 2 * (k % side), 2 * (k // side)
        obstacles.append([[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1]])
    span = 2 * side
    robots = [
        {
            "id": f"r{i}",
            "source": [-3, 0.5 + i * span / 4],
            "destination": [span + 2, 1.5 + i * span / 4],
        }
        for i in range(4)
    ]
    return {"map": {"obstacles": obstacles}, "robots": robots}


def star(n: int) -> dict[str, Any]:
    corners = []
    for k in range(n):
        r = 100 if k % 2 == 0 else 70
        a = 2 * math.pi * k / n
        corners.append([round(r * math.cos(a), 9), round(r * math.sin(a), 9)])
    robots = [
        {"id": f"r{i}", "source": [-150, -60 + 40 * i], "destination": [150, -50 + 40 * i]}
        for i in range(4)
    ]
    return {"map": {"obstacles": [corners]}, "robots": robots}


def columns(n: int) -> dict[str, Any]:
    obstacles = [[[10, 4 * k], [12, 4 * k], [12, 4 * k + 2], [10, 4 * k + 2]] for k in range(20)]
    span = 80
    robots = [
        {
            "id": f"r{i}",
            "source": [0, i * span / n],
            "destination": [22, (i + 0.5) * span / n],
        }
        for i in range(n)
    ]
    return {"map": {"obstacles": obstacles}, "robots": robots}


def thesis(n: int) -> dict[str, Any]:
    from nipath.scenarios import scenario

    return scenario("hexagon", 9, 1, 1, robots=n).request


BUILD = {"obstacles": squares, "vertices": star, "robots": columns, "thesis-robots": thesis}


def _run(family: str, n: int, out: Any) -> None:
    import nipath

    request = BUILD[family](n)
    t0 = time.perf_counter()
    body = nipath.plan_json(request)
    seconds = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out.send((seconds, rss, body["summary"]["planned"], len(request["robots"])))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", choices=sorted(SIZES), action="append")
    ap.add_argument("--budget", type=float, default=30.0)
    args = ap.parse_args()
    ctx = mp.get_context("spawn")
    print(f"| family | size | seconds | peak RSS (MiB) | planned | within {args.budget:g} s |")
    print("| --- | ---: | ---: | ---: | ---: | --- |")
    for family in args.family or list(SIZES):
        for n in SIZES[family]:
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_run, args=(family, n, child))
            proc.start()
            if parent.poll(args.budget + 10):
                seconds, rss, planned, robots = parent.recv()
                print(
                    f"| {family} | {n} | {seconds:.1f} | {rss:.0f} | {planned}/{robots} "
                    f"| {'yes' if seconds <= args.budget else 'no'} |",
                    flush=True,
                )
                proc.join()
                if seconds > args.budget:
                    break
            else:
                proc.kill()
                proc.join()
                print(f"| {family} | {n} | > {args.budget + 10:g} | | | no |", flush=True)
                break


if __name__ == "__main__":
    main()
