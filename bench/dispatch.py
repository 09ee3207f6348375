"""A dispatch shift on a warehouse floor: tasks per hour, task times, planning latency.

    python bench/dispatch.py                      # 50, 100, 200, 400 robots, 1000 racks, 30 min
    python bench/dispatch.py --fleet 50 --minutes 5 --racks 200
    python bench/dispatch.py --plot docs/dispatch.png --out bench/out/dispatch.md

Each row is one simulated shift (nipath.shift): Poisson task arrivals at 0.7 x fleet /
mean trip alone, each to the nearest idle robot, planned among the committed and parked
robots at its arrival; every plan is certified by the verifier ("verified").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nipath.shift import markdown, shift


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fleet", type=int, nargs="+", default=[50, 100, 200, 400])
    ap.add_argument("--racks", type=int, default=1000)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--load", type=float, default=0.7)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", type=Path, help="throughput against fleet size, PNG")
    ap.add_argument("--out", type=Path, help="also write the table to this Markdown file")
    args = ap.parse_args(argv)
    rows = []
    for n in args.fleet:
        rows.append(shift(n, racks=args.racks, minutes=args.minutes, load=args.load,
                          seed=args.seed))  # fmt: skip
        sys.stdout.write(markdown(rows[-1:]).splitlines()[-1] + "\n")
        sys.stdout.flush()
    table = markdown(rows)
    sys.stdout.write("\n" + table)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(table)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3.2))
        ax.plot([r.fleet for r in rows], [r.tasks_per_hour for r in rows], "o-")
        ax.set_xlabel("robots")
        ax.set_ylabel("tasks completed per hour")
        ax.set_title(f"dispatch shift, {args.racks} racks, {args.minutes:g} min")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
    return 0 if all(r.all_verified for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
