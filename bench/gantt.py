"""A Gantt chart of a timed plan: robots over time, with the holds (PNG).

    python bench/gantt.py                                  # the hall, timed -> docs/gantt.png
    python bench/gantt.py examples/fleet.json --out /tmp/fleet.png

The request is planned with ``strategy: "timed"`` (unless it says otherwise) and the
``motion`` it gives, or 1 m/s and 0.5 m/s^2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import nipath
from nipath.cli import _read_map
from nipath.makespan import gantt

ROOT = Path(__file__).resolve().parent.parent
MOTION = {"max_speed": 1.0, "max_accel": 0.5, "max_decel": 0.5, "max_lateral_accel": 0.5}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("request", nargs="?", type=Path, default=ROOT / "examples" / "hall.json")
    ap.add_argument("--map", type=Path, help="an SVG map for the request (the hall's by default)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "gantt.png")
    args = ap.parse_args(argv)
    req = json.loads(args.request.read_text())
    svg = args.map
    if svg is None and args.request.name == "hall.json":
        svg = args.request.with_suffix(".svg")
    if svg is not None:
        req["map"] = _read_map(str(svg))  # as `nipath plan --map` reads it
    req.setdefault("strategy", "timed")
    req.setdefault("motion", MOTION)
    body = nipath.plan_json(req)
    s = body["summary"]
    gantt(body, args.out, title=args.request.stem)
    sys.stdout.write(
        f"{args.out}: {s['planned']}/{s['robots']} planned, makespan {s['makespan_s']:.1f} s, "
        f"longest trip alone {s['makespan_lower_bound_s']:.1f} s, verified {s['verified']}\n"
    )
    return 0 if s["verified"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
