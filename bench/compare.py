"""nipath against extremitypathfinder and pyvisgraph on the same map, in the same run.

Map: the thesis suite's hexagons, k = 9 (81 obstacles, 486 vertices), pattern 1,
N = 40, R = 10, 40 attempts, formations 1 and 3; nipath plans with both strategies
(lanes, the default, and thesis).  Times are medians over --repeat runs (pyvisgraph's
pure-Python build runs once).  Run:

    python bench/compare.py [--repeat 5] [--skip-pyvisgraph]

Needs the bench extra: pip install -e '.[bench]'.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings

import numpy as np

import nipath
from nipath.problem import make_problem
from nipath.scenarios import scenario
from nipath.visibility import build_visibility_graph


def timed(fn, repeat):
    times = []
    result = None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def nipath_graph(p):
    # The validated problem is built outside the timing: only the graph is timed, as
    # only epf's prepare() is (its store() is timed with it, being its graph setup).
    s = np.array([r.source for r in p.robots])
    d = np.array([r.destination for r in p.robots])
    return build_visibility_graph(p.merged, s, d, bounds=p.bounds, tolerance=p.tolerance)


def epf_prepare(request):
    from extremitypathfinder import PolygonEnvironment

    env = PolygonEnvironment()
    # extremitypathfinder wants the boundary counter-clockwise and holes clockwise
    # (y up); our hexagons are counter-clockwise in y-down, i.e. clockwise in y-up.
    holes = [np.array(o, dtype=float)[::-1] for o in request["map"]["obstacles"]]
    env.store([(0, 0), (1000, 0), (1000, 1000), (0, 1000)], holes, validate=False)
    env.prepare()
    return env


def epf_queries(env, request):
    lengths = []
    for r in request["robots"]:
        _, length = env.find_shortest_path(tuple(r["source"]), tuple(r["destination"]))
        lengths.append(length)
    return lengths


def pvg_build(request):
    import pyvisgraph as vg

    polys = [[vg.Point(x, y) for x, y in o] for o in request["map"]["obstacles"]]
    g = vg.VisGraph()
    g.build(polys, status=False)
    return g


def pvg_queries(g, request):
    import pyvisgraph as vg

    for r in request["robots"]:
        g.shortest_path(vg.Point(*r["source"]), vg.Point(*r["destination"]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-pyvisgraph", action="store_true")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    rows = []
    for formation in (1, 3):
        req = scenario(
            "hexagon", 9, 1, formation, robots=40, turning_radius=10, max_attempts=40
        ).request
        prob = make_problem(req)
        t_graph, graph = timed(lambda prob=prob: nipath_graph(prob), args.repeat)
        t_plan, out = timed(lambda req=req: nipath.plan_json(req), args.repeat)
        thesis_req = dict(req, strategy="thesis")
        t_thesis, out_thesis = timed(lambda r=thesis_req: nipath.plan_json(r), args.repeat)
        t_prep, env = timed(lambda req=req: epf_prepare(req), args.repeat)
        t_query, _ = timed(lambda env=env, req=req: epf_queries(env, req), args.repeat)
        row = {
            "formation": formation,
            "graph": t_graph,
            "plan": t_plan,
            "epf_prepare": t_prep,
            "epf_queries": t_query,
            "summary": out["summary"],
            "thesis": t_thesis,
            "thesis_summary": out_thesis["summary"],
            "edges": len(graph.edges),
        }
        if not args.skip_pyvisgraph:
            t_build, g = timed(lambda req=req: pvg_build(req), 1)
            t_pq, _ = timed(lambda g=g, req=req: pvg_queries(g, req), 1)
            row.update(pvg_build=t_build, pvg_queries=t_pq)
        rows.append(row)

    print(
        f"hexagons k=9 (81 obstacles, 486 vertices), pattern 1, N=40, R=10, 40 attempts; "
        f"median of {args.repeat}"
    )
    print()
    hdr = (
        "formation",
        "nipath graph",
        "epf prepare",
        "prep/graph",
        "lanes plan",
        "thesis plan",
        "epf prep+40q",
        "lanes/epf",
        "lanes/thesis",
        "planned lanes",
        "planned thesis",
        "verified",
    )
    print("| " + " | ".join(hdr) + " |")
    print("|" + "---|" * len(hdr))
    for r in rows:
        epf_total = r["epf_prepare"] + r["epf_queries"]
        verified = r["summary"]["verified"] and r["thesis_summary"]["verified"]
        print(
            f"| {r['formation']} | {r['graph'] * 1e3:.0f} ms | {r['epf_prepare'] * 1e3:.0f} ms "
            f"| {r['epf_prepare'] / r['graph']:.1f}x | {r['plan'] * 1e3:.0f} ms "
            f"| {r['thesis'] * 1e3:.0f} ms | {epf_total * 1e3:.0f} ms "
            f"| {r['plan'] / epf_total:.2f}x | {r['plan'] / r['thesis']:.2f}x "
            f"| {r['summary']['planned']}/40 | {r['thesis_summary']['planned']}/40 | {verified} |"
        )
    if not args.skip_pyvisgraph:
        print()
        print("| formation | pyvisgraph build | pyvisgraph 40 queries | build/nipath graph |")
        print("|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['formation']} | {r['pvg_build'] * 1e3:.0f} ms "
                f"| {r['pvg_queries'] * 1e3:.0f} ms | {r['pvg_build'] / r['graph']:.0f}x |"
            )
    print()
    print("nipath plan split (ms, last run):")
    keys = (
        "validation",
        "visibility_graph",
        "search",
        "smoothing",
        "collision",
        "lanes",
        "verification",
        "total",
    )
    print("| formation | " + " | ".join(keys) + " |")
    print("|" + "---|" * (len(keys) + 1))
    for r in rows:
        t = r["summary"]["timings_ms"]
        print(f"| {r['formation']} | " + " | ".join(f"{t[k]:.0f}" for k in keys) + " |")
    ok = all(r["epf_prepare"] / r["graph"] >= 10 for r in rows)
    ok &= all(r["plan"] <= r["epf_prepare"] + r["epf_queries"] for r in rows)
    ok &= all(r["plan"] <= 3.0 * r["thesis"] for r in rows)
    print()
    print(
        "targets (graph >= 10x faster than epf prepare; lanes plan <= 1x epf prepare + "
        f"40 queries and <= 3x the thesis strategy): {'met' if ok else 'NOT met'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
