"""Search the readings of the thesis's experiment for the one that reproduces its fits.

The thesis (chapter 3) does not state its robot count, its obstacles' size or the
geometry of its zigzag pattern (Fig. 3.1b); its 24 published fits pin them down.  This
script plans the suite with the thesis strategy and thesis smoothing over a small grid
of readings and prints, per reading, the metric of issue 31 (the mean
``|log max(n, 1) - log max(y, 1)|`` of our planned counts ``n`` against the thesis's
curves ``y``, over the obstacle counts and the 24 curves) and how many fits agree.

Pattern 1 does not depend on the zigzag, so it is planned once per robot count and
obstacle size, and pattern 2 once per full reading.  Every plan's count is cached in
``bench/out/thesis-calibration.jsonl``, so a stopped run goes on where it stopped.

    nice -n 15 .venv/bin/python bench/thesis_calibration.py --quick     # k = 2, 5, 9
    nice -n 15 .venv/bin/python bench/thesis_calibration.py             # all 8 grids
    nice -n 15 .venv/bin/python bench/thesis_calibration.py --robots 100 --radius 20
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from pathlib import Path

from nipath.api import plan_json
from nipath.scenarios import FORMATIONS, KS, SHAPES, scenario
from nipath.thesis import Row, compare, log_gap

CACHE = Path("bench/out/thesis-calibration.jsonl")


def _key(
    shape: str, k: int, pattern: int, formation: int, robots: int, radius: float | None,
    zigzag: float, phase: str,
) -> str:  # fmt: skip
    # Pattern 1 ignores the zigzag: one key for every zigzag.
    zz = f"{zigzag:g}/{phase}" if pattern == 2 else "-"
    return f"{shape}/{k}/{pattern}/{formation}/{robots}/{radius}/{zz}"


def _load() -> dict[str, int]:
    out: dict[str, int] = {}
    if CACHE.exists():
        for line in CACHE.read_text().splitlines():
            rec = json.loads(line)
            out[rec["key"]] = rec["planned"]
    return out


def evaluate(
    robots: int, radius: float | None, zigzag: float, phase: str, ks: tuple[int, ...],
    cache: dict[str, int],
) -> list[Row]:  # fmt: skip
    """Plan (or read from the cache) every case of one reading; return its rows."""
    rows = []
    for shape, k, pattern, formation in itertools.product(SHAPES, ks, (1, 2), FORMATIONS):
        key = _key(shape, k, pattern, formation, robots, radius, zigzag, phase)
        if key not in cache:
            case = scenario(
                shape, k, pattern, formation, robots=robots, obstacle_radius=radius,
                zigzag=zigzag, phase=phase,
            )  # fmt: skip
            out = plan_json(dict(case.request, strategy="thesis", smoothing="thesis"))
            cache[key] = out["summary"]["planned"]
            CACHE.parent.mkdir(parents=True, exist_ok=True)
            with CACHE.open("a") as fh:
                fh.write(json.dumps({"key": key, "planned": cache[key]}) + "\n")
        rows.append(
            Row(shape, k, pattern, formation, "thesis", k * k, robots, cache[key], True, 0.0)
        )
    return rows


def main() -> int:
    """Run the search and print its table, best reading first."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="grids k = 2, 5, 9 only")
    p.add_argument("--robots", type=int, action="append", help="robot counts (default 60..150)")
    p.add_argument("--radius", action="append", help="obstacle circumradii, or 'cell' for 0.35 c")
    p.add_argument("--zigzag", type=float, action="append", help="zigzag amplitudes")
    p.add_argument("--phase", action="append", choices=["in", "counter"])
    args = p.parse_args()
    ks = (2, 5, 9) if args.quick else KS
    robot_counts = args.robots or [60, 80, 100, 120, 150]
    given = args.radius or ["cell", "10", "15", "20", "25", "30"]
    radii = [None if r == "cell" else float(r) for r in given]
    zigzags = args.zigzag or [30.0, 60.0]
    phases = args.phase or ["in", "counter"]
    cache = _load()
    results = []
    grid = list(itertools.product(robot_counts, radii, zigzags, phases))
    t0 = time.perf_counter()
    for i, (robots, radius, zigzag, phase) in enumerate(grid, start=1):
        rows = evaluate(robots, radius, zigzag, phase, ks, cache)
        comps = compare(rows)
        p1 = [c for c in comps if c.published.pattern == 1]
        p2 = [c for c in comps if c.published.pattern == 2]
        results.append(
            (
                log_gap(rows),
                robots,
                radius,
                zigzag,
                phase,
                sum(c.agree for c in comps),
                sum(c.agree for c in p1),
                sum(c.agree for c in p2),
                sum(c.falls for c in comps if c.published.power),
                log_gap([r for r in rows if r.pattern == 1]),
                log_gap([r for r in rows if r.pattern == 2]),
            )
        )
        print(
            f"[{i}/{len(grid)} {time.perf_counter() - t0:.0f} s] robots {robots} radius "
            f"{radius} zigzag {zigzag:g} {phase}: metric {results[-1][0]:.3f}, "
            f"{results[-1][5]}/24 agree",
            file=sys.stderr,
            flush=True,
        )
    print(f"\nReadings over k = {', '.join(map(str, ks))}, thesis strategy, thesis smoothing")
    print(
        "| metric | robots | obstacle radius | zigzag | phase | agree (of 24) | p1 | p2 "
        "| f1-2 falling (of 12) | metric p1 | metric p2 |"
    )
    print("|" + "---|" * 11)
    for res in sorted(results, key=lambda r: r[0]):
        m, robots, radius, zigzag, phase, ag, a1, a2, falling, m1, m2 = res
        rad = "0.35 c" if radius is None else f"{radius:g}"
        print(
            f"| {m:.3f} | {robots} | {rad} | {zigzag:g} | {phase} | {ag} | {a1} | {a2} "
            f"| {falling} | {m1:.3f} | {m2:.3f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
