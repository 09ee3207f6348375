"""Robots already on the floor: ``committed`` ones driving a plan, ``parked`` ones standing.

A dispatcher plans new robots while others drive the plans they were given.  A request
may name both kinds (``strategy: "timed"`` only):

* ``committed``: ``{"id", "segments", "distance", "waits", "speed"}``, a robot driving
  an earlier response's path (``segments``), ``distance`` along it now (map units),
  with those of its waits still ahead (``waits``, as in that response, naming other
  committed robots only) and its speed now (m/s, default 0: it resumes from rest).
  Committed robots never wait for new ones; new robots may wait for them.
* ``parked``: ``{"id", "position"}``, a robot standing still for the whole plan.

Everything here is counted from where each committed robot is now: its remaining path
starts at ``distance`` along the given one, and the distances of waits on it are
rebased the same way (a response reports ``offset``, the part already driven).  A
wait whose robot is already past its ``distance`` is satisfied and dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nipath._types import XY
from nipath.errors import InputError
from nipath.motion import pieces_from_segments, split_at
from nipath.pieces import Piece

__all__ = ["Committed", "Parked", "parse_fleet"]

_COMMITTED_KEYS = {"id", "segments", "distance", "waits", "speed"}
_PARKED_KEYS = {"id", "position"}
#: A committed path's pieces must join within this fraction of its extent (they come
#: from a certified response, which joins them exactly).
_JOIN_REL = 1e-9


@dataclass(frozen=True, slots=True)
class Committed:
    """A robot driving a committed path, from where it is now.

    Attributes
    ----------
    id : str
    pieces : tuple of Piece
        The rest of its path, from its position now to its destination.
    offset : float
        How far along the given path it is (map units): where ``pieces`` begin.
    speed : float
        Its speed now, m/s (0: at rest).
    waits : tuple of (float, str, float)
        ``(at, robot_id, distance)``: hold at ``at`` along ``pieces`` until committed
        robot ``robot_id`` is ``distance`` along its own rest of path.
    """

    id: str
    pieces: tuple[Piece, ...]
    offset: float
    speed: float
    waits: tuple[tuple[float, str, float], ...]

    @property
    def position(self) -> XY:
        """Where it is now."""
        x, y = self.pieces[0].points[0]
        return (float(x), float(y))

    @property
    def destination(self) -> XY:
        """Where it stops for good."""
        x, y = self.pieces[-1].points[-1]
        return (float(x), float(y))

    @property
    def length(self) -> float:
        """The length of the rest of its path."""
        return float(sum(p.length() for p in self.pieces))


@dataclass(frozen=True, slots=True)
class Parked:
    """A robot standing at ``position`` for the whole plan."""

    id: str
    position: XY


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(where, f"must be a finite number, got {value!r:.60}")
    return float(value)


def _point(value: Any, where: str) -> XY:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise InputError(where, "must be a point [x, y]")
    return (_number(value[0], where), _number(value[1], where))


def _id(value: Any, where: str, seen: dict[str, str]) -> str:
    if not isinstance(value, str) or not value:
        raise InputError(where, "must be a non-empty string")
    if value in seen:
        raise InputError(where, f"{value!r} is also the id of {seen[value]}: ids must be unique")
    seen[value] = where.rsplit(".", 1)[0]
    return value


def _path(raw: Any, where: str) -> tuple[Piece, ...]:
    if not isinstance(raw, list) or not raw:
        raise InputError(where, "must be a non-empty list of segments, as in a response")
    for k, s in enumerate(raw):
        if not isinstance(s, dict) or set(s) != {"type", "points"}:
            raise InputError(f"{where}[{k}]", "must be {'type', 'points'}")
        pts = s["points"]
        if not isinstance(pts, list) or not all(isinstance(p, list) for p in pts):
            raise InputError(f"{where}[{k}].points", "must be a list of points")
        for p in pts:
            _point(p, f"{where}[{k}].points")
    try:
        pieces = pieces_from_segments(raw)
    except ValueError as exc:
        raise InputError(where, str(exc)) from None
    pts = np.concatenate([p.points for p in pieces])
    extent = max(1.0, float(np.ptp(pts, axis=0).max()), float(np.abs(pts).max()))
    for k in range(1, len(pieces)):
        gap = float(np.hypot(*(pieces[k].points[0] - pieces[k - 1].points[-1])))
        if gap > _JOIN_REL * extent:
            raise InputError(f"{where}[{k}]", f"does not start where segment {k - 1} ends")
    return pieces


def parse_fleet(
    request: dict[str, Any], robot_ids: list[str]
) -> tuple[tuple[Committed, ...], tuple[Parked, ...]]:
    """Read a request's ``committed`` and ``parked`` robots.

    Parameters
    ----------
    request : dict
        The request body.
    robot_ids : list of str
        The ids of its ``robots`` (the new ones): no committed or parked id may repeat
        one.

    Returns
    -------
    committed : tuple of Committed
    parked : tuple of Parked

    Raises
    ------
    InputError
        For the first invalid part, with its location.

    Examples
    --------
    >>> c, p = parse_fleet({"committed": [{"id": "c", "distance": 4, "waits": [],
    ...     "segments": [{"type": "line", "points": [[0, 0], [10, 0]]}]}],
    ...     "parked": [{"id": "p", "position": [5, 5]}]}, ["a"])
    >>> c[0].position, c[0].length, p[0].position
    ((4.0, 0.0), 6.0, (5.0, 5.0))
    """
    seen = {rid: f"robots[{i}]" for i, rid in enumerate(robot_ids)}
    raw_c = request.get("committed", [])
    raw_p = request.get("parked", [])
    if raw_c is None:
        raw_c = []
    if raw_p is None:
        raw_p = []
    if not isinstance(raw_c, list):
        raise InputError("committed", "must be a list of {id, segments, distance, waits}")
    if not isinstance(raw_p, list):
        raise InputError("parked", "must be a list of {id, position}")
    entries: list[tuple[str, tuple[Piece, ...], float, float, Any, str]] = []
    for i, c in enumerate(raw_c):
        where = f"committed[{i}]"
        if not isinstance(c, dict):
            raise InputError(where, "must be an object {id, segments, distance, waits}")
        extra = sorted(set(c) - _COMMITTED_KEYS)
        if extra:
            raise InputError(
                f"{where}.{extra[0]}",
                f"unknown field; allowed: {', '.join(sorted(_COMMITTED_KEYS))}",
            )
        for key in ("id", "segments", "distance"):
            if key not in c:
                raise InputError(f"{where}.{key}", "is required")
        cid = _id(c["id"], f"{where}.id", seen)
        pieces = _path(c["segments"], f"{where}.segments")
        length = float(sum(p.length() for p in pieces))
        d = _number(c["distance"], f"{where}.distance")
        slack = _JOIN_REL * max(1.0, length) * 1e3
        if d < 0 or d > length + slack:
            raise InputError(f"{where}.distance", f"{d!r} is outside [0, {length!r}]")
        if d >= length - slack:
            raise InputError(
                f"{where}.distance",
                "is the path's length: the robot has arrived; send it in 'parked'",
            )
        speed = _number(c.get("speed", 0.0), f"{where}.speed")
        if speed < 0:
            raise InputError(f"{where}.speed", f"must be >= 0, got {speed!r}")
        entries.append((cid, pieces, d, speed, c.get("waits"), where))
    offsets = {e[0]: e[2] for e in entries}
    rests: dict[str, tuple[Piece, ...]] = {}
    for cid, pieces, d, _, _, _ in entries:
        cut, begins = split_at(pieces, [d]) if d > 0 else (list(pieces), [0])
        rests[cid] = tuple(cut[begins[0] :])
    lengths = {cid: float(sum(p.length() for p in rest)) for cid, rest in rests.items()}
    committed = []
    for cid, _, d, speed, raw_w, where in entries:
        waits = []
        if raw_w is not None and not isinstance(raw_w, list):
            raise InputError(f"{where}.waits", "must be a list of {at, robot_id, distance}")
        for k, w in enumerate(raw_w or []):
            at_w = f"{where}.waits[{k}]"
            if not isinstance(w, dict) or set(w) != {"at", "robot_id", "distance"}:
                raise InputError(at_w, "must be {'at', 'robot_id', 'distance'}")
            other = w["robot_id"]
            if other == cid:
                raise InputError(f"{at_w}.robot_id", "waits on the robot itself")
            if other not in offsets:
                raise InputError(
                    f"{at_w}.robot_id",
                    f"{other!r:.60} is not a committed robot: committed robots wait only "
                    "for each other",
                )
            at = _number(w["at"], f"{at_w}.at") - d
            dist = _number(w["distance"], f"{at_w}.distance") - offsets[other]
            tiny = _JOIN_REL * max(1.0, lengths[other]) * 1e3
            if dist <= tiny:
                continue  # the other robot is past it already: satisfied
            if dist > lengths[other] + tiny:
                raise InputError(f"{at_w}.distance", f"is beyond the end of {other!r}'s path")
            if at < -tiny:
                raise InputError(
                    at_w,
                    f"the robot is past 'at' while {other!r} is short of 'distance': "
                    "the state is not one the waits allow",
                )
            waits.append((max(at, 0.0), str(other), min(dist, lengths[other])))
        committed.append(Committed(cid, rests[cid], d, speed, tuple(sorted(waits))))
    parked = []
    for i, p in enumerate(raw_p):
        where = f"parked[{i}]"
        if not isinstance(p, dict):
            raise InputError(where, "must be an object {id, position}")
        extra = sorted(set(p) - _PARKED_KEYS)
        if extra:
            raise InputError(f"{where}.{extra[0]}", "unknown field; allowed: id, position")
        for key in ("id", "position"):
            if key not in p:
                raise InputError(f"{where}.{key}", "is required")
        pid = _id(p["id"], f"{where}.id", seen)
        parked.append(Parked(pid, _point(p["position"], f"{where}.position")))
    return tuple(committed), tuple(parked)
