"""``plan_json``: the one stable entry point, JSON request in, GeoJSON response out.

This is the imperative shell around the pure planner: it validates, reads the clock,
plans, writes the response body and verifies exactly what it is about to return.
The CLI and the service are thin shells over it.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from nipath import mapcache
from nipath.errors import InputError, Stopped
from nipath.fleet import Committed, Parked
from nipath.io import load_problem
from nipath.motion import Motion, add_timing, parse_motion, speed_profile
from nipath.pieces import path_length, sample_path
from nipath.planner import Plan, Reason, RobotPlan, plan
from nipath.problem import Problem, Strategy
from nipath.schedule import add_waits, drop_waits_on
from nipath.strategies.timed import plan_alone
from nipath.vda5050 import parse_vda5050
from nipath.verify import Verdict, verify

__all__ = ["OUTPUT_CHORD_REL", "plan_json", "plan_to_geojson"]

#: Chord error of the sampled ``geometry`` LineStrings, relative to the map's scale.
OUTPUT_CHORD_REL = 1e-4
#: Decimals kept in the sampled ``geometry`` (the exact path is in ``segments``).
_GEOMETRY_DECIMALS = 6


def _feature(r: RobotPlan, chord_error: float, ids: list[str]) -> dict[str, Any]:
    geometry = None
    segments = None
    if r.pieces is not None:
        pts = np.round(sample_path(r.pieces, chord_error), _GEOMETRY_DECIMALS)
        geometry = {"type": "LineString", "coordinates": pts.tolist()}
        segments = [{"type": p.kind, "points": p.points.tolist()} for p in r.pieces]
    return {
        "type": "Feature",
        "id": r.robot.id,
        "geometry": geometry,
        "properties": {
            "robot_id": r.robot.id,
            "status": "planned" if r.planned else "discarded",
            "success_class": r.success_class.value,
            "priority": r.priority,
            "attempts": r.attempts,
            "attempt_budget": r.budget,
            "length": r.length,
            "min_turn_radius": r.min_turn_radius,
            "reference_path": None if r.reference is None else r.reference.tolist(),
            "segments": segments,
            "reason": None if r.reason is None else r.reason.value,
            "wave": r.wave,
            "waits": [
                {"at": w.at, "robot_id": ids[w.robot], "distance": w.distance}
                for w in r.waits or ()
            ],
            "blocked_by": [
                {"robot_id": ids[b.robot], "as": b.kind, "at": list(b.at)} for b in r.blocked_by
            ],
        },
    }


def _committed_feature(c: Committed, chord_error: float) -> dict[str, Any]:
    pts = np.round(sample_path(c.pieces, chord_error), _GEOMETRY_DECIMALS)
    return {
        "type": "Feature",
        "id": c.id,
        "geometry": {"type": "LineString", "coordinates": pts.tolist()},
        "properties": {
            "robot_id": c.id,
            "status": "committed",
            "length": path_length(c.pieces),
            "offset": c.offset,
            "speed": c.speed,
            "segments": [{"type": p.kind, "points": p.points.tolist()} for p in c.pieces],
            "waits": [{"at": a, "robot_id": rid, "distance": d} for a, rid, d in c.waits],
        },
    }


def _parked_feature(p: Parked) -> dict[str, Any]:
    return {
        "type": "Feature",
        "id": p.id,
        "geometry": {"type": "Point", "coordinates": list(p.position)},
        "properties": {"robot_id": p.id, "status": "parked"},
    }


def plan_to_geojson(problem: Problem, result: Plan) -> dict[str, Any]:
    """Return the response body for a plan (without verification or timings).

    Parameters
    ----------
    problem : Problem
    result : Plan

    Returns
    -------
    dict
        A GeoJSON FeatureCollection, one feature per robot in request order (then the
        committed robots, then the parked ones), and a ``summary``.
    """
    chord = OUTPUT_CHORD_REL * problem.tolerance.scale
    ids = [r.id for r in problem.robots]
    ids += [c.id for c in problem.committed] + [p.id for p in problem.parked]
    features = [_feature(r, chord, ids) for r in result.robots]
    features += [_committed_feature(c, chord) for c in problem.committed]
    features += [_parked_feature(p) for p in problem.parked]
    planned = sum(r.planned for r in result.robots)
    return {
        "type": "FeatureCollection",
        "features": features,
        "summary": {
            "robots": len(result.robots),
            "planned": planned,
            "discarded": len(result.robots) - planned,
            "committed": len(problem.committed),
            "parked": len(problem.parked),
            "verified": None,
            "chord_error": chord,
            "smoothing": problem.options.smoothing.value,
            "turning_radius": problem.options.turning_radius,
            "strategy": problem.options.strategy.value,
            "order": problem.options.order.value,
            "waves": result.waves,
        },
    }


def _certify(problem: Problem, body: dict[str, Any]) -> Verdict:
    """Verify ``body``; discard every robot the verifier rejects, until it passes.

    A robot whose path the verifier cannot certify is not returned: it becomes
    ``discarded`` with reason ``not_certified``, and the smaller body is verified again,
    so that a 200 answer never carries a path that was not checked.
    """
    verdict = verify(problem, body)
    # Each round takes at least one robot out, so this ends; the last round leaves no
    # path at all if need be, which always verifies.
    for _ in range(len(body["features"]) + 1):
        if verdict.ok:
            break
        ids = {v.robot_id for v in verdict.violations}
        hit = [
            f for f in body["features"] if f["id"] in ids and f["properties"]["status"] == "planned"
        ]
        if not hit:
            break
        for feat in hit:
            feat["geometry"] = None
            props = feat["properties"]
            props.update(
                status="discarded",
                reason=Reason.NOT_CERTIFIED.value,
                length=None,
                min_turn_radius=None,
                segments=None,
                wave=None,
                waits=[],
            )
        # Waits on a robot that no longer drives go; it stands at its source now, which
        # the standing check holds every path to.
        drop_waits_on(body, {f["id"] for f in hit})
        summary = body["summary"]
        summary["planned"] -= len(hit)
        summary["discarded"] += len(hit)
        summary["waves"] = max(
            (f["properties"].get("wave") or 0 for f in body["features"]), default=0
        )
        verdict = verify(problem, body)
    return verdict


def _alone(problem: Problem, motion: Motion, result: Plan) -> list[float | None]:
    """Return each robot's trip alone on the map, s (None where it has no path alone).

    A timed plan has planned every robot alone already (its first pass); the other
    strategies plan them alone here.
    """
    first = result.alone if result.alone is not None else plan_alone(problem)
    return [None if r.pieces is None else speed_profile(r.pieces, motion).duration for r in first]


#: Whether the map cache's size was read from ``NIPATH_MAP_CACHE_BYTES`` yet.
_cache_sized = False


def _size_map_cache() -> None:
    """Size this process's map cache from ``NIPATH_MAP_CACHE_BYTES``, once."""
    global _cache_sized
    if _cache_sized:
        return
    _cache_sized = True
    raw = os.environ.get("NIPATH_MAP_CACHE_BYTES", "").strip()
    if raw:
        try:
            size = int(raw)
        except ValueError:
            raise ValueError(
                f"NIPATH_MAP_CACHE_BYTES must be a number of bytes (0: no cache), got {raw!r}"
            ) from None
        mapcache.configure(size)


def plan_json(
    request: dict[str, Any], *, should_stop: Callable[[], bool] | None = None
) -> dict[str, Any]:
    """Plan a request body and return the verified response body (docs/design.md §5).

    Parameters
    ----------
    request : dict
        ``map`` (``obstacles`` and optional ``bounds``), ``robots`` and the options
        ``turning_radius`` (default 0), ``max_attempts`` (default 40) and
        ``smoothing`` (``"curvature"``, the default, or ``"thesis"``).
    should_stop : callable, optional
        A termination condition: asked between robots, attempts, searches and rounds,
        and before the verification; when it returns true, :class:`Stopped` is raised.

    Returns
    -------
    dict
        A GeoJSON FeatureCollection.  ``summary.verified`` is the verifier's verdict on
        exactly this body, ``summary.violations`` lists what it found, and
        ``summary.timings_ms`` says where the time went.  Everything except
        ``timings_ms`` is the same, byte for byte, for the same request.

    Raises
    ------
    InputError
        If the request is invalid; ``location`` names the offending part.
    Stopped
        If ``should_stop`` returned true.

    Examples
    --------
    >>> out = plan_json({
    ...     "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    ...     "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
    ...     "turning_radius": 1})
    >>> out["summary"]["planned"], out["summary"]["verified"]
    (1, True)
    >>> [s["type"] for s in out["features"][0]["properties"]["segments"]]
    ['line', 'quadratic', 'line', 'quadratic', 'line']
    """
    t0 = time.perf_counter()
    _size_map_cache()
    problem = load_problem(request)
    # Timing and order options are checked before planning, not after.
    motion = parse_motion(request.get("motion"))
    for k, c in enumerate(problem.committed):
        # (Without motion nothing is timed and the speed is not used.)
        if motion is not None and c.speed > motion.max_speed * (1 + 1e-9):
            raise InputError(
                f"committed[{k}].speed",
                f"{c.speed:g} m/s is over motion.max_speed {motion.max_speed:g}",
            )
    parse_vda5050(request.get("vda5050"), [r.id for r in problem.robots])
    t1 = time.perf_counter()
    result = plan(problem, clock=time.perf_counter, motion=motion, should_stop=should_stop)
    body = plan_to_geojson(problem, result)
    if problem.options.strategy is not Strategy.TIMED:
        add_waits(problem, body, motion)
    if should_stop is not None and should_stop():
        raise Stopped("planning stopped: should_stop returned true")
    t2 = time.perf_counter()
    verdict = _certify(problem, body)
    if motion is not None:
        add_timing(body, motion)
        alone = _alone(problem, motion, result)
        # Each new robot's trip alone (what waits and detours cost it is measured
        # against this); the longest bounds the makespan from below.
        for feat, trip in zip(body["features"], alone, strict=False):
            feat["properties"]["alone_s"] = trip
        body["summary"]["makespan_lower_bound_s"] = max(
            (a for a in alone if a is not None), default=0.0
        )
    t3 = time.perf_counter()
    summary = body["summary"]
    summary["verified"] = verdict.ok
    summary["violations"] = [
        {"robot_id": v.robot_id, "kind": v.kind, "detail": v.detail} for v in verdict.violations
    ]
    ms = {k: round(v * 1000.0, 3) for k, v in result.timings.items()}
    ms["validation"] = round((t1 - t0) * 1000.0, 3)
    ms["verification"] = round((t3 - t2) * 1000.0, 3)
    ms["total"] = round((t3 - t0) * 1000.0, 3)
    summary["timings_ms"] = ms
    summary["stats"] = result.stats
    return body
