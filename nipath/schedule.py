"""Time coordination: the waits that order robots in time (``properties.waits``).

A wait ``{"at": a, "robot_id": B, "distance": d}`` on robot A: A holds at arc length
at most ``a`` of its own path until robot B's arc length is at least ``d``.  Any
execution that honours the waits, whatever the speeds, pauses and delays, keeps the
robots apart; :mod:`nipath.coordination` certifies that for every plan, without
trusting this module.

Waves (``waves: true``) are ordered here by waits instead of by "wave k-1 has
arrived": a robot of a later wave waits only for the robots of earlier waves whose
paths come near its own; it drives up to just before the first point where it comes
near one (or holds at its source if that is near), and holds there until that robot
is past the last point where it comes near this path (its arrival, if that is near
the end).  Up to the hold, this path keeps clear of the other's whole path; past its
point, the rest of the other's way keeps clear of this whole path.  The waves'
planner has already kept each path clear of the later waves' sources and the earlier
waves' destinations, so the two never need the same place at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from nipath.problem import Problem

__all__ = ["add_waits", "clear_after", "clear_before", "drop_waits_on"]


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
    waits: dict[int, list[dict[str, Any]]] = {k: [] for k in planned}
    for a, b in sorted(zip(qi.tolist(), ti.tolist(), strict=True)):
        ka, kb = planned[a], planned[b]
        if wave[kb] < wave[ka]:
            d = clear_after(lines[b], lines[a], reach, features[kb]["properties"]["length"])
            at = clear_before(lines[a], lines[b], reach, features[ka]["properties"]["length"])
            waits[ka].append({"at": at, "robot_id": features[kb]["id"], "distance": d})
    for k in planned:
        features[k]["properties"]["waits"] = waits[k]


def clear_before(path: Any, other: Any, reach: float, length: float) -> float:
    """Return the arc length of ``path`` before which it stays ``reach`` clear of ``other``.

    The first point of ``path`` within ``reach`` of ``other``, projected on ``path``,
    less ``reach`` again, and 0 when that is less than ``reach`` from the start (the
    drawn line scaled to the exact ``length``, as in :func:`clear_after`).
    """
    near = shapely.intersection(path, shapely.buffer(other, reach))
    if near.is_empty:
        return 0.0
    ends = shapely.get_coordinates(near)
    drawn = float(path.length)
    first = float(np.min(shapely.line_locate_point(path, shapely.points(ends))))
    before = (first - reach) * (float(length) / drawn if drawn > 0 else 1.0)
    return before if before >= reach else 0.0


def clear_after(path: Any, other: Any, reach: float, length: float) -> float:
    """Return the arc length of ``path`` past which it stays ``reach`` clear of ``other``.

    The last point of ``path`` within ``reach`` of ``other``, projected on ``path``, plus
    ``reach`` again (in case the drawn line cuts inside the curve); the whole length
    when that is within ``reach`` of the end.  The drawn line is scaled to the exact
    ``length`` (the two differ by the output chord at most).
    """
    near = shapely.intersection(path, shapely.buffer(other, reach))
    if near.is_empty:
        return float(length)
    ends = shapely.get_coordinates(near)
    drawn = float(path.length)
    last = float(np.max(shapely.line_locate_point(path, shapely.points(ends))))
    past = (last + reach) * (float(length) / drawn if drawn > 0 else 1.0)
    return float(length) if past >= float(length) - reach else past


def drop_waits_on(body: dict[str, Any], gone: set[str]) -> None:
    """Remove the waits that name a robot of ``gone`` (no longer planned), in place."""
    for f in body["features"]:
        props = f["properties"]
        if props.get("waits"):
            props["waits"] = [w for w in props["waits"] if w["robot_id"] not in gone]
