"""A randomised execution simulator: drive a plan's robots with random speeds, pauses
and start delays that honour its waits, and measure how close any two robots come.

It shares nothing with the verifier: positions come from the pieces sampled densely,
waits are honoured against the other robot's position at the previous step (a valid,
slightly late, reading of "until B is at d"), and every robot that is not planned
stands at its source throughout.  Committed robots (robots already driving, from a
request's ``committed``) drive like planned ones; parked ones stand still.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Run:
    closest: float  # least distance between any two robots' centres over the run
    pair: tuple[str, str] | None
    finished: bool  # every planned robot arrived
    steps: int


def _polyline(segments, per_piece=64):
    pts = []
    for seg in segments:
        p = np.asarray(seg["points"], dtype=float)
        t = np.linspace(0.0, 1.0, per_piece + 1)[:, None]
        if len(p) == 2:
            q = (1 - t) * p[0] + t * p[1]
        else:
            q = (1 - t) ** 2 * p[0] + 2 * t * (1 - t) * p[1] + t**2 * p[2]
        pts.append(q if not pts else q[1:])
    xy = np.concatenate(pts)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    return xy, s


def simulate(request, body, rng, *, step=None, max_steps=200_000) -> Run:
    """One random execution of ``body``'s plan; see the module docstring."""
    feats = body["features"]
    source = {r["id"]: r["source"] for r in request["robots"]}
    for f in feats:
        if f["properties"]["status"] == "parked":
            source[f["properties"].get("robot_id", f.get("id"))] = f["geometry"]["coordinates"]
    sep = 2 * float(request.get("robot_radius", 0.0)) + float(request.get("clearance", 0.0))
    ids = [f["properties"].get("robot_id", f.get("id")) for f in feats]
    moving = ("planned", "committed")
    planned = [k for k, f in enumerate(feats) if f["properties"]["status"] in moving]
    lines = {}
    length = {}
    for k in planned:
        xy, s = _polyline(feats[k]["properties"]["segments"])
        # Arc lengths of the waits are the true ones: stretch the dense polyline's own
        # lengths onto the reported length (they agree to about 1e-6).
        true = float(feats[k]["properties"]["length"])
        s = s * (true / s[-1]) if s[-1] > 0 else s
        lines[k] = (xy, s)
        length[k] = true
    index = {rid: k for k, rid in enumerate(ids)}
    waits = {
        k: [(w["at"], index[w["robot_id"]], w["distance"]) for w in feats[k]["properties"]["waits"]]
        for k in planned
    }
    vmax = 1.0
    if step is None:
        step = max(sep, 0.05 * max(length.values(), default=1.0)) / 8.0
    dt = step / vmax
    delay = {k: rng.uniform(0, 5) * dt * rng.integers(0, 2) for k in planned}
    pos = dict.fromkeys(planned, 0.0)
    standing = np.array([source[ids[k]] for k in range(len(feats)) if k not in pos])
    closest, pair = math.inf, None
    t = 0.0
    steps = 0

    def where(k):
        xy, s = lines[k]
        return np.array([np.interp(pos[k], s, xy[:, 0]), np.interp(pos[k], s, xy[:, 1])])

    while steps < max_steps:
        steps += 1
        # Measure.
        if planned:
            p = np.array([where(k) for k in planned])
            allp = np.concatenate([p, standing]) if len(standing) else p
            d = np.hypot(*(allp[:, None, :] - allp[None, :, :]).transpose(2, 0, 1))
            np.fill_diagonal(d, math.inf)
            if len(standing):
                d[len(planned) :, len(planned) :] = math.inf
            m = float(d.min())
            if m < closest:
                closest = m
                a, b = np.unravel_index(int(d.argmin()), d.shape)
                names = [ids[k] for k in planned] + [
                    ids[k] for k in range(len(feats)) if k not in pos
                ]
                pair = (names[a], names[b])
        if all(pos[k] >= length[k] for k in planned):
            return Run(closest, pair, True, steps)
        before = dict(pos)
        moved = False
        for k in planned:
            if t < delay[k] or pos[k] >= length[k]:
                continue
            cap = length[k]
            for at, other, dist in waits[k]:
                if before[other] < dist - 1e-9 * max(1.0, dist):
                    cap = min(cap, at)
            if rng.random() < 0.1:
                v = 0.0  # a pause
            else:
                v = rng.uniform(0.2, 1.0) * vmax
            new = min(pos[k] + v * dt, cap)
            if new > pos[k]:
                pos[k] = new
                moved = True
            elif pos[k] < cap:
                moved = True  # paused, not stuck
        if not moved and t >= max(delay.values(), default=0.0):
            return Run(closest, pair, False, steps)  # nobody can move: deadlock
        t += dt
    return Run(closest, pair, False, steps)
