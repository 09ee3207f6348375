"""Golden plans: one digest per floor and strategy, to show that a change keeps every byte.

    .venv/bin/python bench/digest.py --save bench/golden-digest.json   # before a refactor
    .venv/bin/python bench/digest.py --check bench/golden-digest.json  # after: same bytes?

Each case is a request of the makespan floors (quick set: aisles, random, hexagons and
the hall), the thesis suite and the examples, planned under ``thesis``, ``lanes`` and
``timed``, with and without waves, with ``motion``.  The digest is the SHA-256 of the
response body without ``timings_ms``.  ``--check`` prints the cases whose bytes differ
and exits 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import orjson

import nipath
from nipath.makespan import MOTION, floors
from nipath.scenarios import scenario

ROOT = Path(__file__).resolve().parent.parent


def _strip(body: Any) -> Any:
    if isinstance(body, dict):
        return {k: _strip(v) for k, v in body.items() if k != "timings_ms"}
    if isinstance(body, list):
        return [_strip(v) for v in body]
    return body


def cases() -> Iterator[tuple[str, dict[str, Any]]]:
    """Yield ``(name, request)``: every floor under every strategy."""
    bases: list[tuple[str, dict[str, Any]]] = [
        (name, req) for name, _, req in floors(quick=True, hall=ROOT / "examples")
    ]
    bases.append(("triangle-4-p1f1", scenario("triangle", 2, 1, 1, robots=20).request))
    bases.append(("square-9-p2f3", scenario("square", 3, 2, 3, robots=20).request))
    thesis = scenario("hexagon", 3, 1, 2, robots=20, smoothing="thesis").request
    bases.append(("hexagon-9-p1f2-thesis-smoothing", thesis))
    for name in ("demo.json", "warehouse-request.json", "fleet.json"):
        path = ROOT / "examples" / name
        if path.exists():
            req = json.loads(path.read_text())
            if isinstance(req.get("map"), str) and req["map"].endswith(".svg"):
                req["map"] = {"svg": (ROOT / "examples" / req["map"]).read_text()}
            bases.append((name, req))
    for name, req in bases:
        for strategy in ("thesis", "lanes", "timed"):
            for waves in (False, True) if strategy != "timed" else (False,):
                for motion in (None, MOTION):
                    body = {**req, "strategy": strategy, "waves": waves}
                    body.pop("motion", None)
                    if motion is not None:
                        body["motion"] = motion
                    tag = f"{name}/{strategy}{'+waves' if waves else ''}"
                    yield tag + ("/motion" if motion else ""), body
    yield "hall/committed", _chained()


def _chained() -> dict[str, Any]:
    """The hall's first ten robots planned and driven 8 s, then the other ten among them."""
    req = next(r for name, _, r in floors(quick=True, hall=ROOT / "examples") if name == "hall")
    first = {**req, "strategy": "timed", "motion": MOTION, "robots": req["robots"][:10]}
    now = nipath.advance(first, nipath.plan_json(first), 8.0)
    return {**first, "robots": req["robots"][10:], **now}


def digest(request: dict[str, Any]) -> str:
    """Return the SHA-256 of the response to ``request``, outside timing fields."""
    try:
        body = nipath.plan_json(request)
    except nipath.InputError as exc:
        body = {"error": exc.message}
    data = orjson.dumps(_strip(body), option=orjson.OPT_SORT_KEYS)
    return hashlib.sha256(data).hexdigest()


def main(argv: list[str] | None = None) -> int:
    """Save or check the digests; print one line per case."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", type=Path, help="write the digests to this JSON file")
    group.add_argument("--check", type=Path, help="compare with the digests in this file")
    ap.add_argument("--only", default="", help="only cases whose name contains this")
    args = ap.parse_args(argv)
    old = json.loads(args.check.read_text()) if args.check else {}
    out: dict[str, str] = {}
    bad = 0
    for name, req in cases():
        if args.only not in name:
            continue
        out[name] = digest(req)
        if args.check:
            same = old.get(name) == out[name]
            bad += not same
            print(f"{'same' if same else 'DIFFERS':8} {name}", flush=True)
        else:
            print(f"{out[name][:16]} {name}", flush=True)
    if args.save:
        if args.only and args.save.exists():
            out = {**json.loads(args.save.read_text()), **out}  # the others kept
        args.save.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    if args.check:
        print(f"{bad} of {len(out)} cases differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
