"""Time coordination: the waits that order robots in time (``properties.waits``).

A wait ``{"at": a, "robot_id": B, "distance": d}`` on robot A: A holds at arc length
at most ``a`` of its own path until robot B's arc length is at least ``d``.  Any
execution that honours the waits, whatever the speeds, pauses and delays, keeps the
robots apart; :mod:`nipath.coordination` certifies that for every plan, without
trusting this module.

Waves (``waves: true``) are ordered here by waits instead of by "wave k-1 has
arrived": a robot of a later wave waits, at its source, only for the robots of
earlier waves whose paths come near its own, and only for the last of them in a chain
(a robot that waited for another's arrival arrives after it).  The waves' planner has
already kept each path clear of the later waves' sources and the earlier waves'
destinations, so holding at the source until the other has arrived is safe.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from nipath.problem import Problem

__all__ = ["add_waits", "drop_waits_on"]


def add_waits(problem: Problem, body: dict[str, Any]) -> None:
    """Give every feature of a response body its ``properties.waits``, in place.

    Robots of the first wave (and every robot of a plan without waves) get ``[]``.

    Parameters
    ----------
    problem : Problem
    body : dict
        A body of :func:`nipath.plan_to_geojson`; modified.

    Examples
    --------
    >>> from nipath.io import load_problem
    >>> req = {"map": {"obstacles": []}, "robots": [
    ...     {"id": "a", "source": [0, 0], "destination": [10, 0]}]}
    >>> body = {"summary": {"chord_error": 1e-3}, "features": [{"id": "a", "geometry":
    ...     {"type": "LineString", "coordinates": [[0, 0], [10, 0]]}, "properties": {
    ...     "status": "planned", "wave": 1, "length": 10.0}}]}
    >>> add_waits(load_problem(req), body)
    >>> body["features"][0]["properties"]["waits"]
    []
    """
    features = body["features"]
    for f in features:
        f["properties"]["waits"] = []
    planned = [k for k, f in enumerate(features) if f["properties"]["status"] == "planned"]
    wave = {k: int(features[k]["properties"].get("wave") or 1) for k in planned}
    if len(set(wave.values())) < 2:
        return
    # Paths as drawn (within the output chord of the curves): a pair nearer than the
    # separation plus that error and a margin may meet, and is ordered.
    chord = float(body["summary"]["chord_error"])
    tol = problem.tolerance
    reach = problem.options.separation + 4.0 * chord + tol.margin
    lines = np.array([shapely.linestrings(features[k]["geometry"]["coordinates"]) for k in planned])
    tree = shapely.STRtree(lines)
    qi, ti = tree.query(lines, predicate="dwithin", distance=reach)
    near: dict[int, set[int]] = {k: set() for k in planned}
    for a, b in zip(qi.tolist(), ti.tolist(), strict=True):
        ka, kb = planned[a], planned[b]
        if wave[kb] < wave[ka]:
            near[ka].add(kb)
    # Earlier waves first, so that every robot's chain is known when a later one asks.
    before: dict[int, set[int]] = {}
    for k in sorted(planned, key=lambda k: (wave[k], k)):
        kept: list[int] = []
        seen: set[int] = set()
        for j in sorted(near[k], key=lambda j: (-wave[j], j)):
            if j in seen:
                continue  # it arrived before a robot this one already waits for
            kept.append(j)
            seen |= {j} | before[j]
        before[k] = seen
        features[k]["properties"]["waits"] = [
            {
                "at": 0.0,
                "robot_id": features[j]["id"],
                "distance": float(features[j]["properties"]["length"]),
            }
            for j in sorted(kept)
        ]


def drop_waits_on(body: dict[str, Any], gone: set[str]) -> None:
    """Remove the waits that name a robot of ``gone`` (no longer planned), in place."""
    for f in body["features"]:
        props = f["properties"]
        if props.get("waits"):
            props["waits"] = [w for w in props["waits"] if w["robot_id"] not in gone]
