"""``advance``: where every robot of a timed plan is at a time, ready for the next plan.

A dispatcher chains plans: it plans a batch, lets the fleet drive, and when new tasks
arrive it asks where everyone is and plans the new robots among them.  ``advance``
answers the middle step from the nominal schedule (the response's ``motion`` timing):
robots still driving become ``committed`` (their path, how far along it they are,
their speed and the waits still ahead of them), robots that have arrived become
``parked`` at their destinations, and robots that were not planned become ``parked``
at their sources.  The result goes straight into the next request.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from nipath.errors import InputError
from nipath.motion import parse_motion, pieces_from_segments, timing
from nipath.pieces import path_length

__all__ = ["advance"]

#: Closer than this to its destination (relative to the path's length, as
#: :func:`nipath.fleet.parse_fleet` takes it) a robot counts as arrived.
_ARRIVED_REL = 1e-6
#: Where a robot is: its clock on a grid of this many cells, narrowed this many times
#: (to 1024**-5, about 1e-15, of its path's length).
_GRID = 1024
_ZOOMS = 5


def _progress(clock: Any, length: float, t: float) -> tuple[float, float, bool]:
    """Return arc length and speed (map units/s) at time ``t``, and whether it arrived.

    The latest arc length the robot's clock (:func:`nipath.motion.timing`) reaches by
    ``t``, by narrowing a grid: a robot standing at a hold is there to the last digits
    (the clock jumps past its release just after the hold point).
    """
    if float(clock(np.array([length]))[0]) <= t:
        return length, 0.0, True
    if float(clock(np.array([0.0]))[0]) > t:
        return 0.0, 0.0, False
    # The bracket narrowed by a grid of the clock at once, a few times over.
    lo, hi = 0.0, length
    for _ in range(_ZOOMS):
        grid = np.linspace(lo, hi, _GRID + 1)
        k = int(np.searchsorted(clock(grid), t, side="right")) - 1
        k = min(max(k, 0), _GRID - 1)
        lo, hi = float(grid[k]), float(grid[k + 1])
    if length - lo <= _ARRIVED_REL * max(1.0, length):
        return length, 0.0, True  # as near as a request could say: arrived
    # The speed over the next little way (0 where it holds).
    step = 1e-6 * max(1.0, length)
    ahead = min(length, lo + step)
    t0, t1 = clock(np.array([lo, ahead])).tolist()
    speed = (ahead - lo) / (t1 - t0) if t1 - t0 > 1e-9 else 0.0
    return lo, float(speed), False


def advance(request: dict[str, Any], response: dict[str, Any], t: float) -> dict[str, Any]:
    """Return where the robots of a timed plan are at time ``t`` of its nominal schedule.

    Parameters
    ----------
    request : dict
        The request that was planned; it needs ``motion`` (the response carries the
        times).
    response : dict
        Its response body, as :func:`nipath.plan_json` gave it.
    t : float
        Seconds after the plan's start, ``>= 0``.

    Returns
    -------
    dict
        ``{"committed": [...], "parked": [...]}`` in the form a request takes them:
        each robot still driving with its path, ``distance`` along it, ``speed`` (m/s)
        and the waits not yet satisfied; each robot at rest for good with its
        ``position``.

    Raises
    ------
    InputError
        If the request is not ``strategy: "timed"`` or has no ``motion``, the response
        has no times (it was planned without ``motion``), or ``t`` is not a finite
        number ``>= 0``.

    Notes
    -----
    A robot that was already committed in ``request`` comes back with the path the
    request gave it (its vehicle's order) and distances along that path, however many
    plans it has been committed through; a robot new in ``request`` with the path of
    ``response``.  The state returned is one the waits allow: a robot the nominal
    schedule shows past a hold point while the robot it waits for is short of the
    wait's ``distance`` (possible in the last digits) is put back at the hold.

    Examples
    --------
    >>> from nipath.api import plan_json
    >>> req = {"map": {"obstacles": []}, "strategy": "timed",
    ...        "motion": {"max_speed": 1, "max_accel": 1, "max_decel": 1,
    ...                   "max_lateral_accel": 1},
    ...        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}]}
    >>> state = advance(req, plan_json(req), 3.0)
    >>> state["committed"][0]["distance"], state["parked"]
    (2.5, [])
    >>> advance(req, plan_json(req), 60.0)["parked"]
    [{'id': 'a', 'position': [10.0, 0.0]}]
    """
    if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t) or t < 0:
        raise InputError("t", f"must be a finite number of seconds >= 0, got {t!r:.40}")
    if not isinstance(request, dict):
        raise InputError("request", "must be the request body that was planned")
    if request.get("strategy") != "timed":
        raise InputError(
            "request.strategy", "must be 'timed': only a timed plan's robots drive at once"
        )
    motion = parse_motion(request.get("motion"))
    if motion is None:
        raise InputError("request.motion", "is required: the times of the plan come from it")
    features = response.get("features") if isinstance(response, dict) else None
    if not isinstance(features, list) or not all(
        isinstance(f, dict) and isinstance(f.get("properties"), dict) for f in features
    ):
        raise InputError("response", "must be a response body (a FeatureCollection)")
    for k, f in enumerate(features):
        props = f["properties"]
        if props.get("status") in ("planned", "committed") and props.get("times") is None:
            raise InputError(
                f"response.features[{k}]", "has no times: plan the request with its 'motion'"
            )
    clocks: dict[str, Any] = {}
    try:
        timing(response, motion, clocks=clocks)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(
            "response", f"is not a response body as the planner gave it ({exc})"[:200]
        ) from None
    sources = {
        r.get("id"): r.get("source") for r in request.get("robots") or [] if isinstance(r, dict)
    }
    # A committed robot goes on along the path the request gave it (its vehicle's
    # order), not the rest of it in this response: every distance on it is shifted by
    # what it had driven before (``offset``), so chained plans keep one frame per robot.
    given = {c.get("id"): c for c in request.get("committed") or [] if isinstance(c, dict)}
    base: dict[str, float] = {}
    for f in features:
        props = f["properties"]
        if props.get("status") == "committed" and props.get("robot_id") in given:
            base[props["robot_id"]] = float(props.get("offset") or 0.0)
    upm = motion.units_per_meter
    moving: dict[str, dict[str, Any]] = {}
    parked: list[dict[str, Any]] = []
    where: dict[str, float] = {}  # in this response's frames
    for f in features:
        props = f["properties"]
        rid = props.get("robot_id")
        status = props.get("status")
        if status in ("planned", "committed"):
            if rid not in clocks:
                raise InputError(
                    "response", f"robot {rid!r} has no waits: plan with strategy 'timed'"
                )
            pieces = pieces_from_segments(props["segments"])
            d, speed, arrived = _progress(clocks[rid], path_length(pieces), float(t))
            if d <= 0.0:
                # Not started: as fast as it was (a committed robot) or at rest.
                speed = float(given.get(rid, {}).get("speed") or 0.0) * upm
            where[rid] = d
            segments = given[rid]["segments"] if rid in base else props["segments"]
            if not arrived and rid in base:
                # As the next request will measure it: along the path it was given.
                total = path_length(pieces_from_segments(segments))
                arrived = total - (base[rid] + d) <= _ARRIVED_REL * max(1.0, total)
            if arrived:
                where[rid] = math.inf  # every wait on it is satisfied
                end = pieces[-1].points[-1]
                parked.append({"id": rid, "position": [float(end[0]), float(end[1])]})
                continue
            moving[rid] = {
                "id": rid,
                "segments": segments,
                "distance": d,
                "waits": list(props.get("waits") or []),
                "speed": speed / upm,
            }
        elif status == "parked":
            x, y = f["geometry"]["coordinates"]
            parked.append({"id": rid, "position": [float(x), float(y)]})
        else:
            src = sources.get(rid)
            if src is None:
                raise InputError("response", f"robot {rid!r} is not in the request's robots")
            parked.append({"id": rid, "position": [float(src[0]), float(src[1])]})
    # Put back at its hold any robot shown past it while the robot it waits for is
    # short of the distance (each pass only moves robots back to hold points, so this
    # ends).
    changed = True
    while changed:
        changed = False
        for rid, c in moving.items():
            for w in c["waits"]:
                other = where.get(w["robot_id"], math.inf)
                if other < w["distance"] and c["distance"] > w["at"]:
                    c["distance"] = where[rid] = float(w["at"])
                    c["speed"] = 0.0
                    changed = True
    committed = []
    for rid, c in moving.items():
        waits = [w for w in c["waits"] if where.get(w["robot_id"], math.inf) < w["distance"]]
        # Into each robot's own frame (its given path, for a committed one).
        mine = base.get(rid, 0.0)
        c["distance"] += mine
        c["waits"] = [
            {"at": w["at"] + mine, "robot_id": w["robot_id"],
             "distance": w["distance"] + base.get(w["robot_id"], 0.0)}
            for w in waits
        ]  # fmt: skip
        committed.append(c)
    return {"committed": committed, "parked": parked}
