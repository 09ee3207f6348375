"""The ``nipath`` command line: ``plan``, ``demo`` and ``bench thesis``.

A thin shell over :func:`nipath.plan_json`: it reads files, prints, and maps
:class:`~nipath.errors.InputError` to a one-line message on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import sys
from importlib import resources
from pathlib import Path
from typing import Any

import orjson

from nipath.api import plan_json
from nipath.errors import InputError
from nipath.render import render_svg
from nipath.vda5050 import to_vda5050

__all__ = ["main"]

EXIT_INPUT = 2


def _read_json(path: str) -> Any:
    try:
        raw = sys.stdin.buffer.read() if path == "-" else Path(path).read_bytes()
    except OSError as err:
        raise InputError("", f"cannot read {path}: {err.strerror}") from err
    try:
        return orjson.loads(raw)
    except orjson.JSONDecodeError as err:
        raise InputError("", f"{path} is not valid JSON: {err}") from err


def _emit(body: dict[str, Any], out: str | None) -> None:
    data = orjson.dumps(body, option=orjson.OPT_INDENT_2)
    if out is None:
        sys.stdout.buffer.write(data + b"\n")
        return
    Path(out).write_bytes(data + b"\n")
    s = body["summary"]
    print(f"{out}: {s['planned']} of {s['robots']} robots planned, verified={s['verified']}")


def demo_request() -> dict[str, Any]:
    """Return the bundled demo request (a small warehouse floor with six robots)."""
    text = resources.files("nipath").joinpath("data/demo.json").read_text()
    return json.loads(text)  # type: ignore[no-any-return]


def _read_map(path: str) -> Any:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError("", f"cannot read map {path}: {err}") from err
    if text.lstrip().startswith("{"):
        try:
            return orjson.loads(text)
        except orjson.JSONDecodeError as err:
            raise InputError("", f"{path} is not valid JSON: {err}") from err
    return {"svg": text}


def _plan(request: Any, args: argparse.Namespace) -> int:
    if getattr(args, "map", None):
        if not isinstance(request, dict):
            raise InputError("", "the request must be a JSON object")
        request = {**request, "map": _read_map(args.map)}
    body = plan_json(request)
    _emit(body, args.output)
    if getattr(args, "svg", None):
        Path(args.svg).write_text(render_svg(request, body), encoding="utf-8")
    if getattr(args, "vda5050", None):
        orders = to_vda5050(request, body)
        Path(args.vda5050).write_bytes(orjson.dumps(orders, option=orjson.OPT_INDENT_2) + b"\n")
        print(f"{args.vda5050}: {len(orders['orders'])} VDA 5050 orders", file=sys.stderr)
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    return _plan(_read_json(args.request), args)


def _cmd_demo(args: argparse.Namespace) -> int:
    return _plan(demo_request(), args)


def _cmd_bench_thesis(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from nipath import scenarios, thesis

    cases = [
        c
        for c in scenarios.suite(robots=args.robots)
        if (not args.shapes or c.shape in args.shapes) and (not args.ks or c.k in args.ks)
    ]
    modes = args.smoothing or ["curvature", "thesis"]
    with tqdm(total=len(cases) * len(modes), desc="thesis suite", file=sys.stderr) as bar:
        rows = thesis.run_suite(smoothings=modes, cases=cases, progress=bar.update)
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    with (outdir / "thesis.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in dataclasses.fields(thesis.Row)])
        writer.writeheader()
        writer.writerows(dataclasses.asdict(r) for r in rows)
    fitted = thesis.fits(rows)
    (outdir / "thesis.json").write_bytes(
        orjson.dumps(
            {
                "rows": [dataclasses.asdict(r) for r in rows],
                "fits": [dataclasses.asdict(f) for f in fitted],
            },
            option=orjson.OPT_INDENT_2,
        )
    )
    ks = sorted({r.k for r in rows})
    for mode in modes:
        print(f"\nplanned robots (of {args.robots}), smoothing={mode}")
        print(f"{'shape':9} {'pat':>3} {'form':>4} " + " ".join(f"{k * k:>4}" for k in ks))
        for shape in sorted({r.shape for r in rows}):
            for pattern in (1, 2):
                for formation in (1, 2, 3, 4):
                    sel = {
                        r.k: r
                        for r in rows
                        if (r.shape, r.pattern, r.formation, r.smoothing)
                        == (shape, pattern, formation, mode)
                    }
                    if not sel:
                        continue
                    cells = " ".join(f"{sel[k].planned:>4}" if k in sel else "   -" for k in ks)
                    print(f"{shape:9} {pattern:>3} {formation:>4} {cells}")
    print("\npower-law fits planned = a * obstacles^b (cases with 0 planned left out)")
    print(f"{'shape':9} {'pat':>3} {'form':>4} {'mode':9} {'a':>8} {'b':>7}  thesis")
    for f in fitted:
        ref = thesis.THESIS_REFERENCE[(f.pattern, f.formation)]
        print(
            f"{f.shape:9} {f.pattern:>3} {f.formation:>4} {f.smoothing:9} {f.a:>8.2f} "
            f"{f.b:>7.3f}  {ref}"
        )
    unverified = [r for r in rows if not r.verified]
    print(
        f"\n{len(rows)} plans, {len(unverified)} not verified; written to {outdir}/thesis.csv"
        " and thesis.json"
    )
    return 0 if not unverified else 1


def _serve(rest: list[str]) -> int:
    # The library never imports the service: hand over to its own entry point.
    os.execv(sys.executable, [sys.executable, "-m", "service", *rest])
    return 0  # pragma: no cover - execv does not return


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="nipath", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    pl = sub.add_parser("plan", help="plan a request (JSON file, or - for stdin)")
    pl.add_argument("request", help="request JSON file, or - to read stdin")
    pl.add_argument("-o", "--output", help="write the response here instead of stdout")
    pl.add_argument("--map", help="take the map from this SVG or JSON / GeoJSON file")
    pl.add_argument("--svg", help="also draw the plan into this SVG file")
    pl.add_argument("--vda5050", help="also write one VDA 5050 order per planned robot here")
    pl.set_defaults(func=_cmd_plan)
    de = sub.add_parser("demo", help="plan the bundled demo request")
    de.add_argument("-o", "--output", help="write the response here instead of stdout")
    de.add_argument("--svg", help="also draw the plan into this SVG file")
    de.add_argument("--vda5050", help="also write one VDA 5050 order per planned robot here")
    de.set_defaults(func=_cmd_demo)
    se = sub.add_parser(
        "serve", help="run the REST service (options: --host --port --workers)", add_help=False
    )
    se.add_argument("rest", nargs=argparse.REMAINDER)
    be = sub.add_parser("bench", help="benchmarks")
    bsub = be.add_subparsers(dest="bench", required=True)
    th = bsub.add_parser("thesis", help="the thesis suite: planned counts and power-law fits")
    th.add_argument("--robots", type=int, default=40)
    th.add_argument(
        "--shape", dest="shapes", action="append", choices=["triangle", "square", "hexagon"]
    )
    th.add_argument("--k", dest="ks", action="append", type=int, choices=range(2, 10))
    th.add_argument("--smoothing", action="append", choices=["curvature", "thesis"])
    th.add_argument("--out", default="bench/out", help="folder for thesis.csv / thesis.json")
    th.set_defaults(func=_cmd_bench_thesis)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 on invalid input.
    """
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["serve"]:
        # Everything after "serve" belongs to the service's own parser.
        return _serve(argv[1:])
    args = _parser().parse_args(argv)
    try:
        return int(args.func(args))
    except InputError as err:
        print(f"nipath: error: {err}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
