"""How nipath scales: random convex maps and aisles floors from 50 to 1600 obstacles.

Robots = half the obstacles.  Each size runs in a fresh process, so that its peak RSS
is its own: the visibility graphs alone (the thesis's, with every visible pair, and the
lanes', with no edge through a third node), then a whole plan with each strategy, and
extremitypathfinder's prepare + N queries on the same map (best of 7 runs up to 100
obstacles and of 3 up to 200, for both, one run above; the peer is stopped after
--epf-cap seconds; it knows no robot radius, so on aisles floors it plans round the
bare racks).  The growth
exponent of each stage is the least-squares slope of log(time) over log(obstacles)
from 100 obstacles up.  Run:

    python bench/scale.py [--sizes 50 100 200 400 800 1600] [--floors random aisles]

``aisles`` floors have 8 racks per row, so they grow deeper only; ``--floors
square-aisles`` grows them about as wide as deep (``sqrt(2.5 n)`` racks per row).

``--graph-only`` times the visibility graphs alone (best of ``--repeat`` builds, a fresh
process per size) and prints its growth exponent, in a few minutes.

Needs the bench extra: pip install -e '.[bench]'.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
import warnings

import numpy as np

STAGES = ("visibility_graph", "search", "smoothing", "collision", "lanes", "verification")


def floor(kind: str, n: int) -> dict:
    from nipath.scenarios import aisles, random_pairs

    if kind == "random":
        return random_pairs(n, n // 2, seed=0, robot_radius=0.0).request
    if kind == "square-aisles":
        # About as many racks per row as rows of them (a rack is 5 times as long as
        # it is deep, and rows are further apart): the block is about square.
        return aisles(n, n // 2, seed=0, per_row=max(8, round(math.sqrt(2.5 * n)))).request
    if kind != "aisles":
        raise SystemExit(f"unknown floor {kind!r}: random, aisles or square-aisles")
    return aisles(n, n // 2, seed=0).request


def _graphs(p, repeat: int = 1) -> dict:
    """Time both graphs: the thesis's (every visible pair) and the lanes' (none through
    a third node), best of ``repeat``."""
    from nipath.visibility import build_visibility_graph

    s = np.array([r.source for r in p.robots])
    d = np.array([r.destination for r in p.robots])
    out: dict = {}
    for key, through in (("", True), ("lanes_", False)):
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            g = build_visibility_graph(
                p.merged,
                s,
                d,
                bounds=p.inner_bounds,
                tolerance=p.tolerance,
                through_nodes=through,
            )
            times.append(time.perf_counter() - t)
        out |= {f"{key}nodes": len(g.coords), f"{key}edges": len(g.edges)}
        out[f"{key}graph_s"] = min(times)
    return out


def one(kind: str, n: int, strategies: list[str]) -> dict:
    """Measure one size (in this process)."""
    import nipath
    from nipath.io import load_problem

    nipath.warm_up()
    request = floor(kind, n)
    p = load_problem(request)
    out = {"kind": kind, "obstacles": n, "robots": len(p.robots), **_graphs(p)}
    for strategy in strategies:
        best = math.inf
        for _ in range(_repeats(n)):
            t = time.perf_counter()
            body = nipath.plan_json(dict(request, strategy=strategy))
            best = min(best, time.perf_counter() - t)
        out[strategy] = {
            "total_s": best,
            "planned": body["summary"]["planned"],
            "verified": body["summary"]["verified"],
            "ms": body["summary"]["timings_ms"],
        }
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def graph_one(kind: str, n: int, repeat: int) -> dict:
    """Time the visibility graphs alone, best of ``repeat`` builds (in this process)."""
    import nipath
    from nipath.io import load_problem

    nipath.warm_up()
    p = load_problem(floor(kind, n))
    out = {"kind": kind, "obstacles": n, **_graphs(p, repeat)}
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def graph_only(args: argparse.Namespace) -> int:
    for kind in args.floors:
        rows = []
        for n in args.sizes:
            row = run_child(["--graph-one", kind, str(n), "--repeat", str(args.repeat)], None)
            assert row is not None
            rows.append(row)
            print(f"  {kind} {n}: {row['graph_s']:.3f} s", file=sys.stderr)
        print(f"\n{kind} floors, visibility graphs alone (best of {args.repeat}), same run:\n")
        print("| obstacles | nodes | edges | graph | lanes edges | lanes graph | peak RSS |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['obstacles']} | {r['nodes']} | {r['edges']} | {r['graph_s']:.3f} s "
                f"| {r['lanes_edges']} | {r['lanes_graph_s']:.3f} s "
                f"| {r['peak_rss_mb']:.0f} MB |"
            )
        xs = [r["obstacles"] for r in rows]
        print("\ngrowth exponent (slope of log over log obstacles, 100 and up):\n")
        print("| graph | time | edges |")
        print("|---|---|---|")
        for label, key in (("thesis (every visible pair)", ""), ("lanes", "lanes_")):
            print(
                f"| {label} | {slope(xs, [r[key + 'graph_s'] for r in rows]):.2f} "
                f"| {slope(xs, [r[key + 'edges'] for r in rows]):.2f} |"
            )
    return 0


def epf(kind: str, n: int) -> dict:
    """extremitypathfinder's prepare + N queries on the same map (in this process)."""
    from extremitypathfinder import PolygonEnvironment

    warnings.simplefilter("ignore")
    request = floor(kind, n)
    x0, y0, x1, y1 = request["map"]["bounds"]
    # The peer wants the boundary counter-clockwise and holes clockwise.
    holes = []
    for o in request["map"]["obstacles"]:
        a = np.array(o, dtype=float)
        area = 0.5 * np.sum(a[:, 0] * np.roll(a[:, 1], -1) - np.roll(a[:, 0], -1) * a[:, 1])
        holes.append(a[::-1] if area > 0 else a)
    best = math.inf
    for _ in range(_repeats(n)):
        t = time.perf_counter()
        env = PolygonEnvironment()
        env.store([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], holes, validate=False)
        env.prepare()
        for r in request["robots"]:
            env.find_shortest_path(tuple(r["source"]), tuple(r["destination"]))
        best = min(best, time.perf_counter() - t)
    return {"epf_s": best}


def _repeats(n: int) -> int:
    """Runs per measurement: the best of 7 up to 100 obstacles and of 3 up to 200 (a
    plan of 0.1 s on a shared machine is mostly noise once, and its best of 3 still
    moved by a fifth from run to run), one run above; the same for nipath and the
    peer."""
    return 7 if n <= 100 else 3 if n <= 200 else 1


def run_child(args: list[str], timeout: float | None) -> dict | None:
    try:
        done = subprocess.run(
            [sys.executable, __file__, *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=True,
        )
    except subprocess.TimeoutExpired:
        return None
    return json.loads(done.stdout.strip().splitlines()[-1])


def slope(xs: list[float], ys: list[float]) -> float:
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys, strict=True) if x >= 100 and y > 0]
    if len(pts) < 2:
        return float("nan")
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[50, 100, 200, 400, 800, 1600])
    ap.add_argument("--floors", nargs="+", default=["random", "aisles"])
    ap.add_argument("--strategies", nargs="+", default=["thesis", "lanes"])
    ap.add_argument("--epf-cap", type=float, default=120.0, help="seconds for the peer")
    ap.add_argument("--graph-only", action="store_true", help="time the graph alone")
    ap.add_argument("--repeat", type=int, default=3, help="graph builds per size (best)")
    ap.add_argument("--one", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    ap.add_argument("--epf-one", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    ap.add_argument("--graph-one", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.graph_one:
        print(json.dumps(graph_one(args.graph_one[0], int(args.graph_one[1]), args.repeat)))
        return 0
    if args.graph_only:
        return graph_only(args)
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), args.strategies)))
        return 0
    if args.epf_one:
        print(json.dumps(epf(args.epf_one[0], int(args.epf_one[1]))))
        return 0
    for kind in args.floors:
        rows = []
        for n in args.sizes:
            row = run_child(["--one", kind, str(n), "--strategies", *args.strategies], None)
            assert row is not None
            peer = run_child(["--epf-one", kind, str(n)], args.epf_cap)
            row["epf_s"] = None if peer is None else peer.get("epf_s")
            rows.append(row)
            print(f"  {kind} {n}: done", file=sys.stderr)
        print(f"\n{kind} floors (robots = obstacles / 2), this machine, same run:\n")
        head = ["obstacles", "nodes", "edges", "graph", "lanes edges", "lanes graph"]
        for st in args.strategies:
            head += [f"{st} plan", f"{st} planned"]
        head += ["epf prep+N", "lanes / epf", "peak RSS"]
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            cells = [str(r["obstacles"]), str(r["nodes"]), str(r["edges"]), f"{r['graph_s']:.2f} s"]
            cells += [str(r["lanes_edges"]), f"{r['lanes_graph_s']:.2f} s"]
            for st in args.strategies:
                ok = "" if r[st]["verified"] else " (NOT verified)"
                cells += [f"{r[st]['total_s']:.2f} s", f"{r[st]['planned']}/{r['robots']}{ok}"]
            if r["epf_s"] is None:
                cells += [f"> {args.epf_cap:.0f} s", "-"]
            else:
                lanes = r.get("lanes", r[args.strategies[-1]])["total_s"]
                cells += [f"{r['epf_s']:.2f} s", f"{lanes / r['epf_s']:.2f}x"]
            cells.append(f"{r['peak_rss_mb']:.0f} MB")
            print("| " + " | ".join(cells) + " |")
        xs = [r["obstacles"] for r in rows]
        print("\ngrowth exponent (slope of log time over log obstacles, 100 and up):\n")
        print("| stage | " + " | ".join(args.strategies) + " |")
        print("|---|" + "---|" * len(args.strategies))
        # Each strategy builds its own graph: the thesis's keeps every visible pair.
        alone = {"thesis": "graph_s", "lanes": "lanes_graph_s"}
        print(
            "| graph alone | "
            + " | ".join(f"{slope(xs, [r[alone[st]] for r in rows]):.2f}" for st in args.strategies)
            + " |"
        )
        for stage in STAGES:
            vals = [
                f"{slope(xs, [r[st]['ms'].get(stage, 0.0) / 1e3 for r in rows]):.2f}"
                for st in args.strategies
            ]
            print(f"| {stage} | " + " | ".join(vals) + " |")
        tot = [f"{slope(xs, [r[st]['total_s'] for r in rows]):.2f}" for st in args.strategies]
        print("| whole plan | " + " | ".join(tot) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
