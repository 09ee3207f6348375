"""A dispatch simulation: a shift on a warehouse floor, tasks arriving as robots drive.

Robots start parked at docks on the left wall.  Tasks (a free shelf face: one of four
spots on a rack's long side) arrive as a Poisson stream; each goes to the nearest idle
robot.  At each arrival the fleet is advanced to that time on the nominal schedule
(:func:`nipath.chaining.advance`) and the new robots are planned among the committed
and parked ones (``strategy: "timed"``); a task whose robot cannot be planned waits
for the next arrival.  ``bench/dispatch.py`` prints the table.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from nipath.api import plan_json
from nipath.chaining import advance
from nipath.io import load_problem
from nipath.motion import parse_motion, speed_profile
from nipath.scenarios import aisles
from nipath.strategies.timed import plan_alone

__all__ = ["ShiftResult", "shift"]

MOTION = {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.5, "max_lateral_accel": 0.5}
#: Aisle width of :func:`nipath.scenarios.aisles` (the spots are on its centre line).
_AISLE = 5.0


@dataclass(frozen=True)
class ShiftResult:
    """What one simulated shift did."""

    fleet: int
    racks: int
    minutes: float
    arrival_rate_per_s: float
    tasks: int
    completed: int
    tasks_per_hour: float
    #: Task time (arrival to arrival at the shelf) over the robot's trip alone.
    ratio_mean: float
    ratio_p95: float
    latency_p50_ms: float
    latency_p99_ms: float
    plans: int
    #: Tasks given to a robot that was never planned for them by the shift's end.
    never_planned: int
    all_verified: bool
    wall_s: float


def _spots(obstacles: list[list[list[float]]]) -> list[tuple[float, float]]:
    out = []
    for rack in obstacles:
        xs = [p[0] for p in rack]
        ys = [p[1] for p in rack]
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        for k in range(4):
            x = x0 + (x1 - x0) * (k + 0.5) / 4.0
            out += [(x, y0 - _AISLE / 2.0), (x, y1 + _AISLE / 2.0)]
    return out


def shift(
    fleet: int,
    *,
    racks: int = 1000,
    minutes: float = 30.0,
    load: float = 0.7,
    seed: int = 0,
    per_row: int = 25,
) -> ShiftResult:
    """Simulate one shift and return its figures.

    Parameters
    ----------
    fleet : int
        Robots, parked at docks at the start.
    racks : int, default 1000
    minutes : float, default 30
        Simulated time.
    load : float, default 0.7
        Tasks arrive at ``load * fleet / (mean trip alone)`` per second.
    seed : int, default 0
    per_row : int, default 25
        Racks per row of the floor (:func:`nipath.scenarios.aisles`).

    Returns
    -------
    ShiftResult
    """
    wall0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    floor = aisles(racks, fleet, seed=seed, per_row=per_row)
    base = {k: v for k, v in floor.request.items() if k != "robots"}
    base |= {"strategy": "timed", "motion": MOTION}
    docks = [tuple(r["source"]) for r in floor.request["robots"]]
    spots = _spots(floor.request["map"]["obstacles"])
    motion = parse_motion(MOTION)
    if motion is None:  # pragma: no cover - MOTION is given
        raise ValueError("no motion")
    # The mean trip alone, dock to shelf, from a sample.
    sample = rng.choice(len(spots), size=min(24, len(spots), fleet), replace=False)
    probe = {**base, "robots": [
        {"id": f"s{k}", "source": list(docks[k % len(docks)]), "destination": list(spots[s])}
        for k, s in enumerate(sample.tolist())]}  # fmt: skip
    trips = [speed_profile(r.pieces, motion).duration for r in plan_alone(load_problem(probe))
             if r.pieces is not None]  # fmt: skip
    rate = load * fleet / float(np.mean(trips))
    horizon = 60.0 * minutes
    arrivals = []
    t = 0.0
    while True:
        t += float(rng.exponential(1.0 / rate))
        if t > horizon:
            break
        arrivals.append(t)
    ids = [f"r{k}" for k in range(fleet)]
    state: dict[str, Any] = {
        "committed": [],
        "parked": [{"id": rid, "position": list(d)} for rid, d in zip(ids, docks, strict=True)],
    }
    req: dict[str, Any] | None = None
    body: dict[str, Any] | None = None
    t_plan = 0.0
    pending: list[tuple[float, tuple[float, float]]] = []
    busy: dict[str, tuple[float, float]] = {}  # robot -> (task arrival, its trip alone)
    done_at: dict[str, float] = {}
    ratios: list[float] = []
    latencies: list[float] = []
    verified = True
    completed = 0
    for now in arrivals:
        if req is not None and body is not None:
            state = advance(req, body, now - t_plan)
        idle = {p["id"]: p["position"] for p in state["parked"]}
        for rid in list(busy):
            if rid in idle:
                arrival, alone = busy.pop(rid)
                completed += 1
                finish = done_at.get(rid, now)
                ratios.append((finish - arrival) / alone if alone > 0 else 1.0)
        taken = {tuple(p["position"]) for p in state["parked"]}
        taken |= {tuple(c["segments"][-1]["points"][-1]) for c in state["committed"]}
        taken |= {s for _, s in pending}
        free = [s for s in spots if s not in taken]
        pending.append((now, free[int(rng.integers(len(free)))]))
        robots = []
        for arrival, spot in list(pending):
            ready = [rid for rid in idle if rid not in busy]
            if not ready:
                break
            pos = np.array([idle[r] for r in ready], dtype=float)
            near = ready[int(np.argmin(np.hypot(*(pos - np.array(spot)).T)))]
            robots.append({"id": near, "source": idle.pop(near), "destination": list(spot)})
            busy[near] = (arrival, 0.0)
        if not robots:
            continue
        mine = {r["id"] for r in robots}
        req = {**base, "robots": robots, "committed": state["committed"],
               "parked": [p for p in state["parked"] if p["id"] not in mine]}  # fmt: skip
        t0 = time.perf_counter()
        body = plan_json(req)
        latencies.append(1000.0 * (time.perf_counter() - t0))
        verified &= bool(body["summary"]["verified"])
        t_plan = now
        by_id = {f["properties"]["robot_id"]: f["properties"] for f in body["features"]}
        for r in robots:
            props = by_id[r["id"]]
            arrival = busy[r["id"]][0]
            if props["status"] == "planned":
                alone = float(props.get("alone_s") or 0.0) or float(props["duration_s"])
                busy[r["id"]] = (arrival, alone)
                done_at[r["id"]] = now + props["start_s"] + props["duration_s"]
                pending = [p for p in pending if p[0] != arrival]
            else:
                busy.pop(r["id"])  # back to the queue: retried at the next arrival
    lat = np.array(latencies) if latencies else np.zeros(1)
    rat = np.array(ratios) if ratios else np.ones(1)
    return ShiftResult(
        fleet=fleet,
        racks=racks,
        minutes=minutes,
        arrival_rate_per_s=rate,
        tasks=len(arrivals),
        completed=completed,
        tasks_per_hour=completed / (minutes / 60.0),
        ratio_mean=float(rat.mean()),
        ratio_p95=float(np.percentile(rat, 95)),
        latency_p50_ms=float(np.percentile(lat, 50)),
        latency_p99_ms=float(np.percentile(lat, 99)),
        plans=len(latencies),
        never_planned=len(pending),
        all_verified=verified,
        wall_s=time.perf_counter() - wall0,
    )


def markdown(rows: list[ShiftResult]) -> str:
    """Return the results as a Markdown table."""
    head = (
        "| robots | racks | sim min | tasks | done | tasks/h | task/alone mean | p95 "
        "| plan p50 ms | p99 ms | plans | unplanned | verified | wall s |\n"
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|---:|\n"
    )
    return head + "".join(
        f"| {r.fleet} | {r.racks} | {r.minutes:g} | {r.tasks} | {r.completed} | "
        f"{r.tasks_per_hour:.0f} | {r.ratio_mean:.2f} | {r.ratio_p95:.2f} | "
        f"{r.latency_p50_ms:.0f} | {r.latency_p99_ms:.0f} | {r.plans} | {r.never_planned} | "
        f"{'yes' if r.all_verified else 'NO'} | {r.wall_s:.0f} |\n"
        for r in rows
    )
