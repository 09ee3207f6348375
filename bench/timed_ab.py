"""A/B of the ``timed`` strategy: this tree against another git revision, same run.

    .venv/bin/python bench/timed_ab.py --against HEAD          # --quick: smaller floors
    .venv/bin/python bench/timed_ab.py --against 2d9234a --full

The other revision is checked out in a temporary git worktree and run in its own
process (with this venv), floor by floor, alternating with this tree, so both see
the same machine load.  Prints, per floor: robots planned of those that plan alone,
makespan over its lower bound, the sum of trips over the sum of alone trips, and the
time to plan, for each side.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_ONE = r"""
import json, sys, time
from pathlib import Path
from nipath.makespan import MOTION, floors
from nipath import plan_json
quick = sys.argv[1] == "quick"
name = sys.argv[2]
hall = Path(sys.argv[3])
for fname, kind, request in floors(quick=quick, hall=hall):
    if fname != name:
        continue
    req = {**request, "strategy": "timed", "waves": False, "motion": MOTION}
    t0 = time.perf_counter()
    body = plan_json(req)
    secs = time.perf_counter() - t0
    s = body["summary"]
    planned = [f for f in body["features"] if f["properties"]["status"] == "planned"]
    trips = sum(f["properties"]["duration_s"] for f in planned)
    alone = sum(f["properties"].get("alone_s") or 0.0 for f in planned)
    print(json.dumps({
        "planned": len(planned), "robots": len(body["features"]),
        "ratio": s["makespan_s"] / s["makespan_lower_bound_s"],
        "trips": trips / alone if alone else 0.0, "seconds": secs,
        "verified": s["verified"],
    }))
"""


def _names(quick: bool) -> list[str]:
    sys.path.insert(0, str(ROOT))
    from nipath.makespan import floors

    return [name for name, _, _ in floors(quick=quick, hall=ROOT / "examples")]


def _run(tree: Path, quick: bool, name: str) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, "-c", _ONE, "quick" if quick else "full", name, str(ROOT / "examples")],
        cwd=tree,
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    """Run the A/B and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--against", default="HEAD", help="git revision to compare with (HEAD)")
    ap.add_argument("--against-dir", type=Path, default=None,
                    help="a source tree to compare with instead of a revision")  # fmt: skip
    ap.add_argument("--full", action="store_true", help="all floors (default: the quick ones)")
    ap.add_argument("--only", nargs="*", default=None, help="floor names to run")
    args = ap.parse_args()
    quick = not args.full
    names = [n for n in _names(quick) if args.only is None or n in args.only]
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "other"
        if args.against_dir is not None:
            other = args.against_dir.resolve()
            args.against = other.name
        else:
            subprocess.run(
                ["git", "worktree", "add", "--detach", str(other), args.against],
                cwd=ROOT, check=True, capture_output=True,
            )  # fmt: skip
        try:
            them = args.against
            print(
                f"| floor | planned {them} | planned here | makespan/LB {them} | here "
                f"| trips/alone {them} | here | plan s {them} | here |"
            )
            print("|---|---|---|---|---|---|---|---|---|")
            for name in names:
                a = _run(other, quick, name)
                b = _run(ROOT, quick, name)
                flag = "" if a["verified"] and b["verified"] else " (NOT VERIFIED)"
                print(
                    f"| {name}{flag} | {a['planned']}/{a['robots']} | {b['planned']}/{b['robots']} "
                    f"| {a['ratio']:.2f} | {b['ratio']:.2f} | {a['trips']:.2f} | {b['trips']:.2f} "
                    f"| {a['seconds']:.2f} | {b['seconds']:.2f} |",
                    flush=True,
                )
        finally:
            if args.against_dir is None:
                subprocess.run(
                    ["git", "worktree", "remove", "--force", str(other)], cwd=ROOT, check=False
                )


if __name__ == "__main__":
    main()
