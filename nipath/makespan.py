"""``nipath bench makespan``: how long a fleet takes, strategy by strategy.

Every floor (warehouse aisles, random convex obstacles, the thesis suite's hexagons and
the hand-drawn hall of ``examples/hall.svg``) is planned under ``thesis`` and ``lanes``
with waves, and under ``timed``, all with the same ``motion``.  Per floor and strategy
a row says how many of the robots that plan alone were planned, the makespan over its
lower bound (``summary.makespan_lower_bound_s``: the longest trip of a robot alone on
the map), the same under the old rule "wave k starts when wave k - 1 has arrived" (on
the same paths; wave strategies only), the sum of the trips (holds included) over the
sum of the trips alone, the holds, and the time to plan.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nipath.api import plan_json
from nipath.io import load_problem
from nipath.motion import parse_motion, speed_profile, timing
from nipath.scenarios import aisles, random_pairs, scenario
from nipath.strategies.timed import plan_alone

__all__ = ["MOTION", "STRATEGIES", "MakespanRow", "floors", "markdown", "measure", "plot"]

#: The robots' limits on every floor.
MOTION = {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.8, "max_lateral_accel": 0.3}
#: The strategies compared (the first two with waves).
STRATEGIES = ("thesis", "lanes", "timed")


@dataclass(frozen=True, slots=True)
class MakespanRow:
    """One floor under one strategy."""

    floor: str
    kind: str
    robots: int
    strategy: str
    alone: int
    planned: int
    waves: int
    holds: int
    ratio: float
    rule_ratio: float | None
    trips_ratio: float
    seconds: float
    verified: bool


def floors(
    quick: bool = False, hall: Path | None = None
) -> Iterator[tuple[str, str, dict[str, Any]]]:
    """Yield ``(name, kind, request)`` for the floors of the benchmark.

    Parameters
    ----------
    quick : bool, default False
        The smaller floors only.
    hall : Path, optional
        The folder holding ``hall.svg`` and ``hall.json`` (skipped when absent).
    """
    sizes = ((20, 24), (40, 50)) if quick else ((20, 24), (40, 50), (80, 100))
    for racks, robots in sizes:
        yield f"aisles-{racks}", "aisles", aisles(racks, robots, seed=0).request
    for obstacles, robots in ((25, 25),) if quick else ((25, 25), (50, 50)):
        yield f"random-{obstacles}", "random", random_pairs(obstacles, robots, seed=0).request
    for k in (3,) if quick else (3, 6, 9):
        yield f"hexagons-{k * k}", "thesis", scenario("hexagon", k, 1, 1, robots=40).request
    if hall is not None and (hall / "hall.json").exists() and (hall / "hall.svg").exists():
        req = json.loads((hall / "hall.json").read_text())
        for key in ("strategy", "motion", "waves"):
            req.pop(key, None)
        req["map"] = {"svg": (hall / "hall.svg").read_text()}
        yield "hall", "hall", req


def measure(
    chosen: list[tuple[str, str, dict[str, Any]]],
    progress: Callable[[int], object] = lambda n: None,
) -> list[MakespanRow]:
    """Plan every floor under every strategy; see the module docstring.

    Parameters
    ----------
    chosen : list
        From :func:`floors`.
    progress : callable, optional
        Called with 1 after each plan.
    """
    motion = parse_motion(MOTION)
    if motion is None:  # pragma: no cover - MOTION is a constant
        raise ValueError("MOTION must be given")
    rows = []
    for name, kind, request in chosen:
        problem = load_problem({**request, "motion": MOTION})
        solo = {}
        for r in plan_alone(problem):
            if r.pieces is not None:
                solo[r.robot.id] = speed_profile(r.pieces, motion).duration
        for strategy in STRATEGIES:
            req = {**request, "strategy": strategy, "waves": strategy != "timed"}
            req["motion"] = MOTION
            t0 = time.perf_counter()
            body = plan_json(req)
            seconds = time.perf_counter() - t0
            s = body["summary"]
            bound = s.get("makespan_lower_bound_s") or 0.0
            planned = [f for f in body["features"] if f["properties"]["status"] == "planned"]
            trips = sum(f["properties"]["duration_s"] for f in planned)
            alone_trips = sum(solo.get(f["id"], 0.0) for f in planned)
            rule = None
            if strategy != "timed" and bound > 0:
                old = copy.deepcopy(body)
                for f in old["features"]:
                    f["properties"].pop("waits", None)
                rule = timing(old, motion).makespan_s / bound
            rows.append(
                MakespanRow(
                    floor=name,
                    kind=kind,
                    robots=len(request["robots"]),
                    strategy=strategy,
                    alone=len(solo),
                    planned=sum(f["id"] in solo for f in planned),
                    waves=int(s.get("waves") or 0),
                    holds=sum(len(f["properties"]["waits"]) for f in planned),
                    ratio=s["makespan_s"] / bound if bound > 0 else 0.0,
                    rule_ratio=rule,
                    trips_ratio=trips / alone_trips if alone_trips > 0 else 0.0,
                    seconds=seconds,
                    verified=bool(s["verified"]),
                )
            )
            progress(1)
    return rows


def markdown(rows: list[MakespanRow]) -> str:
    """Format the rows as a Markdown table."""
    out = [
        "| floor | strategy | planned (of those alone) | waves | holds | makespan / LB | "
        "wave rule / LB | trips / alone | plan s | verified |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rule = "-" if r.rule_ratio is None else f"{r.rule_ratio:.2f}"
        out.append(
            f"| {r.floor} | {r.strategy} | {r.planned}/{r.alone} | {r.waves} | {r.holds} | "
            f"{r.ratio:.2f} | {rule} | {r.trips_ratio:.2f} | {r.seconds:.2f} | "
            f"{'yes' if r.verified else 'NO'} |"
        )
    return "\n".join(out)


def plot(rows: list[MakespanRow], path: Path) -> Path:
    """Draw makespan over its lower bound against the floor's robots, per strategy (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for strategy, mark in zip(STRATEGIES, "os^", strict=True):
        mine = sorted((r.robots, r.ratio) for r in rows if r.strategy == strategy and r.ratio)
        if mine:
            ax.plot(*zip(*mine, strict=True), mark, label=strategy)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xlabel("robots on the floor")
    ax.set_ylabel("makespan / lower bound")
    ax.set_title("nipath bench makespan")
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def gantt(body: dict[str, Any], path: Path, *, title: str = "schedule") -> Path:
    """Draw a timed response's schedule: one bar per robot over time, holds hatched (PNG).

    Parameters
    ----------
    body : dict
        A response body planned with ``motion`` (features with ``start_s``,
        ``duration_s`` and ``holds``).
    path : Path
        Where the PNG goes.
    title : str, default "schedule"

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [
        f["properties"]
        for f in body["features"]
        if f["properties"].get("status") in ("planned", "committed")
        and f["properties"].get("start_s") is not None
    ]
    rows.sort(key=lambda p: (p["start_s"] + p["duration_s"], str(p["robot_id"])))
    fig, ax = plt.subplots(figsize=(8, 0.6 + 0.22 * max(len(rows), 1)))
    for y, p in enumerate(rows):
        # Waiting at the source, driving, and standing part way (hatched).
        if p["start_s"] > 0:
            ax.barh(y, p["start_s"], left=0, color="#dddddd", height=0.7)
        ax.barh(y, p["duration_s"], left=p["start_s"], color="#4477aa", height=0.7)
        for h in p.get("holds") or []:
            ax.barh(y, h["until_s"] - h["from_s"], left=h["from_s"], color="#ee8866",
                    height=0.7, hatch="//", edgecolor="#993311", linewidth=0)  # fmt: skip
    ax.set_yticks(range(len(rows)), [str(p["robot_id"]) for p in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("time, s")
    bound = body["summary"].get("makespan_lower_bound_s")
    if bound:
        ax.axvline(bound, color="black", lw=0.8, ls="--", label="longest trip alone")
        ax.legend(loc="upper right", fontsize=7)
    ax.set_title(
        f"{title}: makespan {body['summary'].get('makespan_s', 0.0):.1f} s "
        "(grey: waiting at the source, orange: holding part way)",
        fontsize=9,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
