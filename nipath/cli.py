"""The ``nipath`` command line: ``plan``, ``demo``, ``serve`` and ``bench``.

A thin shell over :func:`nipath.plan_json`: it reads files, prints, and maps
:class:`~nipath.errors.InputError` to a one-line message on stderr and exit status 2.
At a terminal ``plan`` and ``demo`` print a table of the robots and a summary line;
piped, or with ``--json``, they print the response JSON.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import sys
from importlib import metadata, resources
from pathlib import Path
from typing import Any

import orjson

from nipath.api import plan_json
from nipath.errors import InputError
from nipath.render import blocked_text, reason_text, render_svg
from nipath.vda5050 import to_vda5050

__all__ = ["main"]

EXIT_INPUT = 2
#: The reader of stdout closed it early (128 + SIGPIPE, as a shell reports it).
EXIT_PIPE = 141
_DESCRIPTION = (
    "Plan non-intersecting, curvature-bounded paths for many robots among polygonal "
    "obstacles: plan a request, plan the bundled demo, serve the REST API and its viewer "
    "page, or run the thesis benchmark."
)
_PATTERNS = {1: "linear", 2: "zigzag"}
_FORMATIONS = {
    1: "left to right",
    2: "top to bottom",
    3: "left to right, reversed",
    4: "top to bottom, reversed",
}


def _read_json(path: str) -> Any:
    try:
        raw = sys.stdin.buffer.read() if path == "-" else Path(path).read_bytes()
    except OSError as err:
        raise InputError("", f"cannot read {path}: {err.strerror}") from err
    try:
        return orjson.loads(raw)
    except orjson.JSONDecodeError as err:
        raise InputError("", f"{path} is not valid JSON: {err}") from err


def _version() -> str:
    try:
        return metadata.version("nipath")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


def _stdout_is_terminal() -> bool:
    return sys.stdout.isatty()


def summary_line(body: dict[str, Any]) -> str:
    """Say a response's summary in one line.

    Parameters
    ----------
    body : dict
        A response of :func:`nipath.plan_json`.

    Returns
    -------
    str

    Examples
    --------
    >>> summary_line({"summary": {"robots": 3, "planned": 2, "discarded": 1,
    ...               "verified": True, "waves": 1, "strategy": "lanes"}})
    '2 of 3 robots planned, 1 discarded; verified by the checker; strategy lanes; 1 wave'
    """
    s = body["summary"]
    parts = [
        f"{s['planned']} of {s['robots']} robots planned, {s['discarded']} discarded",
        "verified by the checker" if s.get("verified") else "NOT verified: see violations",
    ]
    if s.get("strategy"):
        parts.append(f"strategy {s['strategy']}")
    if s.get("waves") is not None:
        parts.append(f"{s['waves']} wave{'s' if s['waves'] != 1 else ''}")
    if isinstance(s.get("makespan_s"), int | float):
        parts.append(f"makespan {s['makespan_s']:.1f} s")
    total = (s.get("timings_ms") or {}).get("total")
    if total is not None:
        parts.append(f"{total:.0f} ms")
    return "; ".join(parts)


def _seconds(value: Any) -> str:
    return f"{value:.1f}" if isinstance(value, int | float) else "-"


def robot_table(body: dict[str, Any]) -> str:
    """Format a response as a table: robot, status, length, wave, times, reason in words.

    Parameters
    ----------
    body : dict
        A response of :func:`nipath.plan_json`.

    Returns
    -------
    str
        One line per robot under a header, without a final newline.  A timed response
        (one with ``motion``) has ``start_s`` (when the robot sets off) and
        ``arrive_s`` (when it stands at its destination) columns, in seconds from the
        first start; the latest arrival is the plan's makespan.

    Examples
    --------
    >>> body = {"summary": {"makespan_s": 12.5}, "features": [{"id": "a", "properties": {
    ...     "status": "planned", "length": 9.0, "wave": 1, "start_s": 2.0,
    ...     "duration_s": 10.5}}]}
    >>> print(robot_table(body))
    robot  status   length  wave  start_s  arrive_s  reason
    a      planned    9.00     1      2.0      12.5  -
    """
    timed = isinstance((body.get("summary") or {}).get("makespan_s"), int | float)
    head = ["robot", "status", "length", "wave"]
    rows = [[*head, *(["start_s", "arrive_s"] if timed else []), "reason"]]
    for f in body["features"]:
        p = f.get("properties") or {}
        length = p.get("length")
        wave = p.get("wave")
        row = [
            str(f.get("id", p.get("robot_id", ""))),
            str(p.get("status", "")),
            "-" if length is None else f"{length:.2f}",
            "-" if wave is None else str(wave),
        ]
        if timed:
            start, duration = p.get("start_s"), p.get("duration_s")
            arrive = (
                start + duration
                if isinstance(start, int | float) and isinstance(duration, int | float)
                else None
            )
            row += [_seconds(start), _seconds(arrive)]
        reason = "; ".join(
            t for t in (reason_text(p.get("reason")), blocked_text(p.get("blocked_by"))) if t
        )
        rows.append([*row, reason or "-"])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    lines = []
    for r in rows:
        cells = [f"{r[0]:<{widths[0]}}", f"{r[1]:<{widths[1]}}"]
        cells += [f"{c:>{w}}" for c, w in zip(r[2:-1], widths[2:], strict=True)]
        lines.append("  ".join([*cells, r[-1]]).rstrip())
    return "\n".join(lines)


class _OutputError(Exception):
    """A file the command was asked to write could not be written."""


def _write(path: str, data: bytes) -> None:
    try:
        Path(path).write_bytes(data)
    except OSError as err:
        raise _OutputError(f"cannot write {path}: {err.strerror or err}") from err


def _emit(body: dict[str, Any], out: str | None, *, as_json: bool) -> None:
    data = orjson.dumps(body, option=orjson.OPT_INDENT_2)
    if out is not None:
        _write(out, data + b"\n")
    if as_json or (out is None and not _stdout_is_terminal()):
        # Piped (or asked for): the response itself, for jq and friends.
        if out is None:
            sys.stdout.buffer.write(data + b"\n")
        return
    if _stdout_is_terminal():
        print(robot_table(body))
    where = f"{out}: " if out is not None else ""
    print(f"{where}{summary_line(body)}")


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


def _planning_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--strategy",
        choices=["lanes", "thesis", "timed"],
        help=(
            "override the request's strategy: lanes (default), the thesis's Stage I, or "
            "timed (shared aisles, ordered in time by waits)"
        ),
    )
    parser.add_argument(
        "--order",
        choices=["fewest_crossings", "shortest_first"],
        help="override the request's order (default: shortest_first)",
    )
    parser.add_argument(
        "--waves",
        action="store_true",
        default=None,
        help="plan the robots left over in further waves",
    )
    parser.add_argument(
        "--turning-radius",
        type=_non_negative,
        metavar="R",
        help="override the request's turning_radius (map units; 0 gives polylines)",
    )
    parser.add_argument(
        "--robot-radius",
        type=_non_negative,
        metavar="R",
        help="override the request's robot_radius (map units)",
    )
    parser.add_argument(
        "--clearance",
        type=_non_negative,
        metavar="C",
        help="override the request's clearance between two robots (map units)",
    )
    parser.add_argument(
        "--smoothing",
        choices=["curvature", "thesis"],
        help="override the request's smoothing",
    )
    parser.add_argument(
        "--max-attempts",
        type=int,
        metavar="N",
        help="override the request's max_attempts",
    )
    parser.add_argument(
        "--motion",
        type=_motion,
        metavar="K=V,...",
        help=(
            "time the plan: motion fields over the request's, e.g. "
            "max_speed=1.5,max_accel=0.5 (also max_decel, max_lateral_accel, "
            "units_per_meter)"
        ),
    )


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


_MOTION_KEYS = ("max_speed", "max_accel", "max_decel", "max_lateral_accel", "units_per_meter")


def _motion(text: str) -> dict[str, float]:
    """Read ``max_speed=1.5,max_accel=0.5`` (the request's ``motion`` checks the values)."""
    out: dict[str, float] = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in _MOTION_KEYS:
            raise argparse.ArgumentTypeError(
                f"{item!r}: give KEY=VALUE pairs, KEY one of {', '.join(_MOTION_KEYS)}"
            )
        try:
            out[key] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{item!r}: {value!r} is not a number") from None
    if not out:
        raise argparse.ArgumentTypeError("give at least one KEY=VALUE, e.g. max_speed=1.5")
    return out


# Options that replace the request's field of the same name when given.
_OVERRIDES = (
    "strategy",
    "order",
    "waves",
    "turning_radius",
    "robot_radius",
    "clearance",
    "smoothing",
    "max_attempts",
)


def _plan(request: Any, args: argparse.Namespace) -> int:
    if not isinstance(request, dict):
        raise InputError("", "the request must be a JSON object")
    if getattr(args, "map", None):
        request = {**request, "map": _read_map(args.map)}
    for key in _OVERRIDES:
        value = getattr(args, key, None)
        if value is not None:
            request = {**request, key: value}
    if getattr(args, "motion", None) is not None:
        base = request.get("motion")
        request = {**request, "motion": {**(base if isinstance(base, dict) else {}), **args.motion}}
    body = plan_json(request)
    # Every file is written before anything goes to stdout, so that a path that cannot
    # be written leaves one error line and no half answer.
    if getattr(args, "svg", None):
        _write(args.svg, render_svg(request, body).encode("utf-8"))
    orders = None
    if getattr(args, "vda5050", None):
        orders = to_vda5050(request, body)
        _write(args.vda5050, orjson.dumps(orders, option=orjson.OPT_INDENT_2) + b"\n")
    _emit(body, args.output, as_json=args.json)
    if orders is not None:
        print(f"{args.vda5050}: {len(orders['orders'])} VDA 5050 orders", file=sys.stderr)
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    return _plan(_read_json(args.request), args)


def _cmd_demo(args: argparse.Namespace) -> int:
    return _plan(demo_request(), args)


def _cmd_bench_thesis(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from nipath import scenarios, thesis

    reading = scenarios.READINGS[args.reading].kwargs()
    if args.robots is not None:
        reading["robots"] = args.robots
    ks = args.ks or (list(thesis.QUICK_KS) if args.quick else None)
    cases = [
        c
        for c in scenarios.suite(**reading)
        if (not args.shapes or c.shape in args.shapes) and (not ks or c.k in ks)
    ]
    modes = args.smoothing or (["thesis"] if args.quick else ["curvature", "thesis"])
    with tqdm(total=len(cases) * len(modes), desc="thesis suite", file=sys.stderr) as bar:
        rows = thesis.run_suite(smoothings=modes, cases=cases, progress=bar.update)
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    with (outdir / "thesis.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in dataclasses.fields(thesis.Row)])
        writer.writeheader()
        writer.writerows(dataclasses.asdict(r) for r in rows)
    fitted = thesis.fits(rows)
    comps = thesis.compare(rows) if "thesis" in modes else []
    (outdir / "thesis.json").write_bytes(
        orjson.dumps(
            {
                "reading": dict(reading, name=args.reading),
                "rows": [dataclasses.asdict(r) for r in rows],
                "fits": [dataclasses.asdict(f) for f in fitted],
                "comparisons": [dataclasses.asdict(c) | {"agree": c.agree} for c in comps],
            },
            option=orjson.OPT_INDENT_2,
        )
    )
    _print_thesis_tables(rows, fitted, modes, reading["robots"])
    print(f"\nreading {args.reading!r}: {thesis.describe_reading(reading)}")
    verdict, judged_ok = thesis.judgement(rows, comps)
    print(f"\n{verdict}")
    if args.plot:
        from nipath import capacity_plots

        written = capacity_plots.draw_thesis(rows, Path(args.plot))
        print(f"\nfigures: {', '.join(str(p) for p in written)}")
    unverified = [r for r in rows if not r.verified]
    print(
        f"\n{len(rows)} plans, {len(unverified)} not verified; written to {outdir}/thesis.csv"
        " and thesis.json"
    )
    return 0 if not unverified and judged_ok else 1


def _cmd_bench_makespan(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from nipath import makespan

    chosen = list(makespan.floors(quick=args.quick, hall=Path(args.hall)))
    with tqdm(
        total=len(chosen) * len(makespan.STRATEGIES), desc="makespan", file=sys.stderr
    ) as bar:
        rows = makespan.measure(chosen, progress=bar.update)
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "makespan.json").write_bytes(
        orjson.dumps([dataclasses.asdict(r) for r in rows], option=orjson.OPT_INDENT_2)
    )
    print(makespan.markdown(rows))
    if args.plot:
        print(f"\nfigure: {makespan.plot(rows, Path(args.plot))}")
    bad = [r for r in rows if not r.verified]
    print(f"\n{len(rows)} plans, {len(bad)} not verified; written to {outdir / 'makespan.json'}")
    return 0 if not bad else 1


def _cmd_bench_capacity(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from nipath import capacity

    chosen = list(capacity.cases(args.suites or capacity.SUITES, quick=args.quick))
    total = len(chosen) * len(capacity.STRATEGIES)
    with tqdm(total=total, desc="capacity", file=sys.stderr) as bar:
        rows = capacity.run_capacity(chosen, progress=bar.update)
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    with (outdir / "capacity.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(
            fh, fieldnames=[f.name for f in dataclasses.fields(capacity.CapacityRow)]
        )
        writer.writeheader()
        writer.writerows(dataclasses.asdict(r) for r in rows)
    table = capacity.summarise(rows)
    (outdir / "capacity.json").write_bytes(
        orjson.dumps(
            {"rows": [dataclasses.asdict(r) for r in rows], "summary": table},
            option=orjson.OPT_INDENT_2 | orjson.OPT_SERIALIZE_NUMPY,
        )
    )
    print(capacity_table(table))
    if args.plot:
        from nipath import capacity_plots

        written = capacity_plots.draw(rows, Path(args.plot))
        print(f"\nfigures: {', '.join(str(p) for p in written)}")
    bad = [r for r in rows if not r.verified]
    print(f"\n{len(rows)} cases x strategy, {len(bad)} not verified; written to {outdir}")
    return 0 if not bad else 1


def capacity_table(table: list[dict[str, Any]]) -> str:
    """Format the capacity summary as a Markdown table, with the thesis's trends.

    Parameters
    ----------
    table : list of dict
        From :func:`nipath.capacity.summarise`.

    Returns
    -------
    str
    """
    from nipath.thesis import THESIS_REFERENCE

    head = (
        "| floors | strategy | cases | robots | planned in wave 1 | crossing-free bound "
        "| with waves | waves | length / independent | ms (wave 1) | ms (waves) | verified "
        "| thesis reports |"
    )
    lines = [head, "|" + "---|" * 13]
    for t in table:
        ref = ""
        if t["group"].startswith("thesis f"):
            f = int(t["group"][-1])
            ref = f"p1: {THESIS_REFERENCE[(1, f)]}; p2: {THESIS_REFERENCE[(2, f)]}"
        lines.append(
            f"| {t['group']} | {t['strategy']} | {t['cases']} | {t['robots']:.1f} "
            f"| {t['wave1']:.1f} | {t['bound']:.1f} | {t['with_waves']:.1f} | {t['waves']:.1f} "
            f"| {t['price']:.3f} "
            f"| {t['wave1_ms']:.0f} | {t['waves_ms']:.0f} | {t['verified']} | {ref} |"
        )
    return "\n".join(lines)


def trend_words(
    pattern: int, formation: int, b: float, points: int, *, all_planned: bool = False
) -> str:
    """Say whether a fitted exponent follows the thesis's trend for its formation.

    Parameters
    ----------
    pattern, formation : int
    b : float
        The fitted exponent of ``planned = a * obstacles ** b`` (NaN when unfitted).
    points : int
        How many cases the fit used.
    all_planned : bool, default False
        Every case planned every robot: the count cannot fall, so no trend shows.

    Returns
    -------
    str

    Examples
    --------
    >>> trend_words(1, 1, -0.2, 8)
    'yes: falls like the thesis'
    >>> trend_words(1, 3, -0.5, 8)
    'no: falls (b = -0.50) where the thesis is flat'
    >>> trend_words(2, 1, 0.49, 8)
    'no: rises (b = 0.49) where the thesis falls'
    >>> trend_words(1, 1, float("nan"), 1)
    'no trend: one grid size only (give two --k or more)'
    """
    if all_planned:
        return "cannot tell: every robot planned in every case (try more --robots)"
    if points < 2 or math.isnan(b):
        if points == 1:
            return "no trend: one grid size only (give two --k or more)"
        return "no trend: no case planned a robot"
    if formation in (1, 2):
        # The thesis's fits for parallel formations: b from -0.41 to -0.08.
        if -0.41 <= b <= -0.08:
            return "yes: falls like the thesis"
        if b < -0.41:
            return f"no: falls faster (b = {b:.2f})"
        if b > 0:
            return f"no: rises (b = {b:.2f}) where the thesis falls"
        return f"no: flatter (b = {b:.2f})"
    # Crossing formations: the thesis's counts stay flat, whatever the grid.  Only the
    # trend is judged; how many robots each case plans is in the tables.
    if abs(b) <= 0.1:
        return "yes: flat like the thesis (the trend; the counts are above)"
    return f"no: {'falls' if b < 0 else 'rises'} (b = {b:.2f}) where the thesis is flat"


def _print_thesis_tables(rows: list[Any], fitted: list[Any], modes: list[str], robots: int) -> None:
    from nipath import thesis

    ks = sorted({r.k for r in rows})
    heads = [f"{k * k} obst" for k in ks]
    width = max(len(h) for h in heads)
    for mode in modes:
        print(
            f"\nRobots planned (of {robots}) per number of obstacles (a k x k grid), "
            f"smoothing {mode}"
        )
        print(
            f"{'shape':9} {'pattern':>7} {'formation':>9}  "
            + "  ".join(f"{h:>{width}}" for h in heads)
        )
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
                    cells = "  ".join(
                        f"{sel[k].planned:>{width}}" if k in sel else f"{'-':>{width}}" for k in ks
                    )
                    print(f"{shape:9} {pattern:>7} {formation:>9}  {cells}")
    print("\npattern: " + ", ".join(f"{k} = {v}" for k, v in _PATTERNS.items()))
    print("formation: " + ", ".join(f"{k} = {v}" for k, v in _FORMATIONS.items()))
    print(
        "\nPower-law fits, planned = a * obstacles^b (cases with 0 planned left out), "
        "next to the thesis's"
    )
    refs = {key: text.split(" (")[0] for key, text in thesis.THESIS_REFERENCE.items()}
    rwidth = max(len(t) for t in refs.values())
    print(
        f"{'shape':9} {'pattern':>7} {'formation':>9} {'smoothing':9} {'a':>8} {'b':>7} "
        f"{'cases':>5}  {'thesis':{rwidth}}  matches the thesis's trend?"
    )
    for f in fitted:
        fitted_ok = f.points >= 2 and not math.isnan(f.b)
        a = f"{f.a:>8.2f}" if fitted_ok else f"{'-':>8}"
        b = f"{f.b:>7.3f}" if fitted_ok else f"{'-':>7}"
        full = all(
            r.planned == r.robots
            for r in rows
            if (r.shape, r.pattern, r.formation, r.smoothing)
            == (f.shape, f.pattern, f.formation, f.smoothing)
        )
        verdict = trend_words(f.pattern, f.formation, f.b, f.points, all_planned=full)
        print(
            f"{f.shape:9} {f.pattern:>7} {f.formation:>9} {f.smoothing:9} {a} {b} "
            f"{f.points:>5}  {refs[(f.pattern, f.formation)]:{rwidth}}  {verdict}"
        )
    print("(thesis, triangles, pattern 1, formation 1: a = 80.98, b = -0.399)")


def _serve(rest: list[str]) -> int:
    # The library never imports the service: hand over to its own entry point.
    os.execv(sys.executable, [sys.executable, "-m", "service", *rest])
    return 0  # pragma: no cover - execv does not return


_OUTPUT_HELP = (
    "write the response JSON to this file (stdout gets the table and summary line at a "
    "terminal, the summary line piped)"
)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="nipath",
        description=_DESCRIPTION,
        epilog="At a terminal, plan and demo print a table and a summary line; piped, or "
        "with --json, the response JSON. 'nipath COMMAND --help' tells more.",
    )
    p.add_argument("--version", action="version", version=f"nipath {_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="command", help="what to do")
    pl = sub.add_parser(
        "plan",
        help="plan a request (JSON file, or - for stdin)",
        description="Plan a request. At a terminal: a table of the robots and a summary "
        "line; piped, or with --json: the response JSON.",
    )
    pl.add_argument("request", help="request JSON file, or - to read stdin")
    pl.add_argument("-o", "--output", help=_OUTPUT_HELP)
    pl.add_argument(
        "--json", action="store_true", help="print the response JSON even at a terminal"
    )
    pl.add_argument("--map", help="take the map from this SVG or JSON / GeoJSON file")
    pl.add_argument("--svg", help="also draw the plan into this SVG file")
    pl.add_argument("--vda5050", help="also write one VDA 5050 order per planned robot here")
    _planning_options(pl)
    pl.set_defaults(func=_cmd_plan)
    de = sub.add_parser(
        "demo",
        help="plan the bundled demo request",
        description="Plan the bundled demo warehouse (six robots). Output as for plan.",
    )
    de.add_argument("-o", "--output", help=_OUTPUT_HELP)
    de.add_argument(
        "--json", action="store_true", help="print the response JSON even at a terminal"
    )
    de.add_argument("--svg", help="also draw the plan into this SVG file")
    de.add_argument("--vda5050", help="also write one VDA 5050 order per planned robot here")
    _planning_options(de)
    de.set_defaults(func=_cmd_demo)
    se = sub.add_parser(
        "serve",
        help="run the REST service and its viewer (options: --host --port --workers)",
        add_help=False,
    )
    se.add_argument("rest", nargs=argparse.REMAINDER)
    be = sub.add_parser("bench", help="benchmarks (nipath bench thesis)")
    bsub = be.add_subparsers(
        dest="bench", required=True, metavar="benchmark", help="which benchmark"
    )
    th = bsub.add_parser(
        "thesis",
        help="the thesis suite: planned counts and power-law fits",
        description="Plan the thesis benchmark suite (3 shapes x k = 2..9 x 2 patterns x 4 "
        "formations) and print the planned counts, power-law fits and whether each follows "
        "the thesis's trend, and each of the thesis's 24 published fits next to ours.  "
        "Exits 1 when a plan is not verified, or when fewer than 20 of the 24 fits agree "
        "with the thesis strategy and thesis smoothing (in proportion on a slice).",
    )
    th.add_argument(
        "--reading",
        choices=["calibrated", "original"],
        default="calibrated",
        help="the experiment's geometry: calibrated (default; robots, obstacle size and "
        "zigzag fitted to the thesis's 24 curves) or original (40 robots, obstacles 0.35 "
        "of the cell, as the capacity and makespan benches); docs/design.md section 6",
    )
    th.add_argument(
        "--robots", type=int, help="robots per case (default: the reading's, 110 or 40)"
    )
    th.add_argument(
        "--quick",
        action="store_true",
        help="k = 2, 5, 9 and the thesis smoothing only (unless --k or --smoothing say)",
    )
    th.add_argument(
        "--plot",
        metavar="DIR",
        help="also draw our counts and the thesis's curves, one PNG per shape and pattern, "
        "into DIR (needs matplotlib: pip install 'nipath[bench]')",
    )
    th.add_argument(
        "--shape",
        dest="shapes",
        action="append",
        choices=["triangle", "square", "hexagon"],
        help="only this obstacle shape (repeat for more; default all three)",
    )
    th.add_argument(
        "--k",
        dest="ks",
        action="append",
        type=int,
        choices=range(2, 10),
        metavar="K",
        help="only the K x K grid, K in 2..9 (repeat for more; default all; a trend needs two)",
    )
    th.add_argument(
        "--smoothing",
        action="append",
        choices=["curvature", "thesis"],
        help="only this smoothing mode (repeat for both; default both)",
    )
    th.add_argument(
        "--out", default="bench/out", help="folder for thesis.csv and thesis.json (bench/out)"
    )
    th.set_defaults(func=_cmd_bench_thesis)
    ca = bsub.add_parser(
        "capacity",
        help="robots planned by each strategy on the thesis, aisles and random suites",
        description="Plan every floor of the chosen suites with both strategies, with and "
        "without waves, and print robots planned in wave 1, waves needed, the price of not "
        "crossing (total length over the independent shortest paths) and time.",
    )
    ca.add_argument(
        "--suite",
        dest="suites",
        action="append",
        choices=["thesis", "aisles", "random"],
        help="only this suite (repeat for more; default all three)",
    )
    ca.add_argument(
        "--quick",
        action="store_true",
        help="a subset: thesis k = 2, 5, 9 only, one seed of the aisles and random floors",
    )
    ca.add_argument(
        "--out", default="bench/out", help="folder for capacity.csv and capacity.json (bench/out)"
    )
    ca.add_argument(
        "--plot",
        metavar="DIR",
        help="also draw PNG figures into DIR (needs matplotlib: pip install 'nipath[bench]')",
    )
    ca.set_defaults(func=_cmd_bench_capacity)
    ms = bsub.add_parser(
        "makespan",
        help="how long a fleet takes under each strategy (waits, waves, timed)",
        description="Plan the aisles, random and thesis floors and the hall with thesis "
        "and lanes (with waves) and timed, all with the same motion limits, and print per "
        "floor and strategy: robots planned of those that plan alone, makespan over its "
        "lower bound (and under the old wave rule), trips over trips alone, holds, time.",
    )
    ms.add_argument("--quick", action="store_true", help="the smaller floors only")
    ms.add_argument(
        "--hall", default="examples", help="folder with hall.svg and hall.json (examples)"
    )
    ms.add_argument("--out", default="bench/out", help="folder for makespan.json (bench/out)")
    ms.add_argument(
        "--plot",
        metavar="PNG",
        help="also draw makespan over its lower bound against floor size (needs matplotlib)",
    )
    ms.set_defaults(func=_cmd_bench_makespan)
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
        0 on success, 2 on invalid input or a file that cannot be read or written,
        141 when the reader of stdout closed it before the output was written.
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
    except _OutputError as err:
        print(f"nipath: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except MemoryError:
        print(
            "nipath: error: the request is too large to plan in this machine's memory",
            file=sys.stderr,
        )
        return EXIT_INPUT
    except BrokenPipeError:
        # The reader went away (``| head``, ``| true``): nothing more to say to it, and
        # no traceback.  Point stdout at devnull so the flush at exit cannot fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_PIPE


if __name__ == "__main__":
    sys.exit(main())
