"""Time coordination: the waits that order robots in time (``properties.waits``).

A wait ``{"at": a, "robot_id": B, "distance": d}`` on robot A: A holds at arc length
at most ``a`` of its own path until robot B's arc length is at least ``d``.  Any
execution that honours the waits, whatever the speeds, pauses and delays, keeps the
robots apart; :mod:`nipath.coordination` certifies that for every plan, without
trusting this module.

Waves (``waves: true``) are ordered here by waits instead of by "wave k-1 has
arrived": robots of one wave never meet, and at each meeting of two waves (a stretch
where their paths come near) one robot goes first and the other holds short of it,
then follows it along the stretch (:func:`schedule_meetings`, the timeline that also
orders ``timed`` plans).  The earlier wave may always go first: the waves' planner has
kept its path clear of the later waves' sources and destinations.  The later one may
go first where the earlier one's source is not in the meeting.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
import shapely

from nipath._types import FloatArray
from nipath.motion import Motion, pieces_from_segments, profile_stations
from nipath.problem import Problem

__all__ = [
    "Meetings",
    "TimedWait",
    "add_waits",
    "drop_waits_on",
    "find_meetings",
    "schedule_meetings",
]


@dataclass(frozen=True, slots=True)
class TimedWait:
    """Hold at arc length ``at`` or before until robot ``robot`` is at ``distance``."""

    at: float
    robot: int
    distance: float


def add_waits(problem: Problem, body: dict[str, Any], motion: Motion | None = None) -> None:
    """Give every feature of a response body its ``properties.waits``, in place.

    Robots of the first wave (and every robot of a plan without waves) get ``[]``.

    Parameters
    ----------
    problem : Problem
    body : dict
        A body of :func:`nipath.plan_to_geojson`; modified.
    motion : Motion, optional
        With it, the timeline drives each robot on its time-optimal profile.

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
    timed = _by_timeline(features, planned, wave, lines, qi, ti, reach, motion)
    for k in planned:
        features[k]["properties"]["waits"] = timed[k]


def _by_timeline(
    features: list[dict[str, Any]],
    planned: list[int],
    wave: dict[int, int],
    lines: Any,
    qi: Any,
    ti: Any,
    reach: float,
    motion: Motion | None = None,
) -> dict[int, list[dict[str, Any]]]:
    """Return the waves' waits from one simulated timeline.

    (See :func:`schedule_meetings`.)

    Robots of one wave never meet.  At a meeting of two waves the earlier may always go
    first (the later one's path was planned round its destination, and its source
    round the earlier's path); the later may go first where the earlier one's source is
    not in the meeting.  The timeline decides, the earlier wave first in a tie.  Should
    it leave a robot home, the earlier wave goes first at every meeting instead.
    """
    at = {k: n for n, k in enumerate(planned)}
    length = {k: float(features[k]["properties"]["length"]) for k in planned}
    drawn = {k: lines[at[k]] for k in planned}
    pairs: dict[tuple[int, int], tuple[bool, bool]] = {}
    for a, b in zip(qi.tolist(), ti.tolist(), strict=True):
        ka, kb = planned[a], planned[b]
        if ka < kb and wave[ka] != wave[kb]:
            pairs[(ka, kb)] = (True, True)
    sequence = sorted(planned, key=lambda k: (wave[k], -length[k], k))
    pace = None
    if motion is not None:
        pace = {
            k: profile_stations(pieces_from_segments(features[k]["properties"]["segments"]), motion)
            for k in planned
        }
    # A robot the timeline would leave home keeps to the wave order at every meeting
    # (as do the robots concerned), and the timeline runs again.
    strict: set[int] = set()
    meet = Meetings(reach)
    for _ in range(_STRICT_ROUNDS):
        waits, dropped = schedule_meetings(
            sequence, pairs, drawn, length, reach, meet=meet,
            trusted=lambda back, lead: wave[back] > wave[lead],
            barred=partial(_out_of_wave_order, strict=frozenset(strict), wave=wave),
            pace=pace,
        )  # fmt: skip
        if not dropped:
            break
        strict |= set(dropped) | {k for ks in dropped.values() for k in ks}
    if dropped:
        # The earlier wave first at every meeting: every wait points to an earlier
        # wave, so none can close a cycle.
        waits = {k: [] for k in planned}
        for ka, kb in sorted(pairs):
            lead, back = (ka, kb) if wave[ka] < wave[kb] else (kb, ka)
            for b0, b1, l0, l1 in meet(back, lead, drawn, length):
                waits[back] += _follow(
                    drawn[back], drawn[lead], _hold(b0, reach=reach), (b0, b1), (l0, l1),
                    _past(l1, length[lead], reach=reach), reach, length[back], length[lead],
                    lead,
                )  # fmt: skip
    return {
        k: [
            {"at": w.at, "robot_id": features[w.robot]["id"], "distance": w.distance}
            for w in sorted(waits.get(k, []), key=lambda w: (w.robot, w.at))
        ]
        for k in planned
    }


def drop_waits_on(body: dict[str, Any], gone: set[str]) -> None:
    """Remove the waits that name a robot of ``gone`` (no longer planned), in place."""
    for f in body["features"]:
        props = f["properties"]
        if props.get("waits"):
            props["waits"] = [w for w in props["waits"] if w["robot_id"] not in gone]


class Meetings:
    """Where two drawn paths meet (:func:`find_meetings`), kept while both paths stand.

    Keyed by the ordered pair; an entry holds the two line objects it was found on, so
    a robot planned again (a new line) is met afresh.
    """

    def __init__(self, reach: float) -> None:
        self.reach = reach
        self._found: dict[tuple[int, int], tuple[Any, Any, list[Any]]] = {}

    def __call__(
        self, i: int, j: int, lines: dict[int, Any], lengths: dict[int, float]
    ) -> list[tuple[float, float, float, float]]:
        """Return the meetings of ``i``'s drawn path with ``j``'s (:func:`find_meetings`)."""
        li, lj = lines[i], lines[j]
        hit = self._found.get((i, j))
        if hit is not None and hit[0] is li and hit[1] is lj:
            return hit[2]
        found = find_meetings(li, lj, self.reach, lengths[i], lengths[j])
        self._found[(i, j)] = (li, lj, found)
        return found


def find_meetings(
    line: Any, other: Any, reach: float, length: float, other_length: float
) -> list[tuple[float, float, float, float]]:
    """Return where two paths meet: ``(x0, x1, y0, y1)`` for each stretch.

    ``[x0, x1]`` is a stretch of ``line`` within ``reach`` of ``other`` (arc lengths,
    the drawn line scaled to the exact ``length``), ``[y0, y1]`` the stretch of
    ``other`` within ``reach`` of it; stretches whose partners overlap are one meeting.
    A point at a path's very start or end is exactly 0 or its length.
    """
    near = shapely.intersection(line, shapely.buffer(other, reach))
    parts = [p for p in shapely.get_parts(shapely.line_merge(near)) if not p.is_empty]
    if near.geom_type == "Point":
        parts = [near]
    fx = length / line.length if line.length > 0 else 1.0
    fy = other_length / other.length if other.length > 0 else 1.0
    found = []
    for part in parts:
        pts = shapely.points(shapely.get_coordinates(part))
        xs = shapely.line_locate_point(line, pts)
        mate = shapely.intersection(other, shapely.buffer(part, reach))
        if mate.is_empty:
            continue
        ys = shapely.line_locate_point(other, shapely.points(shapely.get_coordinates(mate)))
        x0, x1 = float(xs.min()) * fx, float(xs.max()) * fx
        y0, y1 = float(ys.min()) * fy, float(ys.max()) * fy
        # The ends exactly: a stretch from a path's start or to its end.
        x0 = 0.0 if x0 <= 1e-12 * length else x0
        y0 = 0.0 if y0 <= 1e-12 * other_length else y0
        x1 = length if x1 >= length * (1 - 1e-12) else x1
        y1 = other_length if y1 >= other_length * (1 - 1e-12) else y1
        found.append([x0, x1, y0, y1])
    found.sort(key=lambda m: m[2])
    merged: list[list[float]] = []
    for m in found:
        if merged and m[2] <= merged[-1][3]:
            last = merged[-1]
            last[:] = [min(last[0], m[0]), max(last[1], m[1]), last[2], max(last[3], m[3])]
        else:
            merged.append(m)
    return [(a, b, c, d) for a, b, c, d in merged]


def _follow(
    line: Any,
    leader: Any,
    hold_at: float,
    stretch: tuple[float, float],
    leader_stretch: tuple[float, float],
    leader_past: float,
    reach: float,
    length: float,
    leader_length: float,
    leader_id: int,
) -> list[TimedWait]:
    """Return the waits that keep a robot behind ``leader`` along one meeting.

    The robot holds at ``hold_at`` (short of its ``stretch``), then at points a step
    apart along the stretch; past each it needs the leader clear of everything it may
    reach before the next one: the leader's last point within ``reach`` of the robot's
    path up to there, plus ``reach``.  The last step needs the leader past the whole
    meeting (``leader_past``).  Head-on, every step needs the same and only the first
    is kept; following, the robot keeps a few steps behind.  Both paths are sampled a
    quarter of ``reach`` apart, and a sample counts as near within ``reach`` plus that.
    """
    start, end = stretch
    step = max(2.0 * reach, (end - start) / 32.0)
    points = [hold_at, *np.arange(start + step, end, step).tolist()]
    out: list[TimedWait] = []
    if len(points) > 1:
        # A quarter of the reach apart, but no more than about 256 samples a stretch
        # (point robots have a reach of a few tolerances: near counts within reach
        # plus the spacing, so a coarser spacing only asks for a little more room).
        longest = max(end - start, leader_stretch[1] - leader_stretch[0]) + 4.0 * reach
        gap = max(reach / 4.0, longest / 256.0)
        fw = line.length / length if length > 0 else 1.0
        fl = leader.length / leader_length if leader_length > 0 else 1.0
        # Only the robot's own stretch can come near the leader's (the meeting holds
        # every part of it near that stretch).
        ws = np.arange(max(0.0, start - reach), min(end + 2.0 * reach, length) + gap, gap)
        lo, hi = max(0.0, leader_stretch[0] - reach), min(leader_length, leader_stretch[1] + reach)
        ys = np.arange(lo, hi + gap, gap)
        pw = shapely.get_coordinates(shapely.line_interpolate_point(line, ws * fw))
        pl = shapely.get_coordinates(shapely.line_interpolate_point(leader, ys * fl))
        d = np.hypot(pl[:, None, 0] - pw[None, :, 0], pl[:, None, 1] - pw[None, :, 1])
        near = d <= reach + gap
        # Where the robot first comes near each leader sample, and the furthest leader
        # sample it has come near by each point of its own way.
        first = np.where(near.any(axis=1), ws[np.argmax(near, axis=1)], np.inf)
        order = np.argsort(first, kind="stable")
        reached = np.maximum.accumulate(ys[order])
        firsts = first[order]
    last = 0.0
    for k, p in enumerate(points):
        if k + 1 < len(points):
            n = int(np.searchsorted(firsts, points[k + 1] + reach, side="right"))
            if n == 0:
                continue  # nothing of the leader near the robot's way up to there
            need = float(reached[n - 1]) + gap + reach
            need = leader_length if need >= leader_length - reach else need
        else:
            need = leader_past
        if need > last:
            out.append(TimedWait(p, leader_id, need))
            last = need
    return out


def _completes(
    waits: dict[int, list[TimedWait]],
    lengths: dict[int, float],
    who: int,
    extra: list[TimedWait],
) -> bool:
    """Whether every robot still gets home with ``extra`` added to ``who``'s waits.

    The waits so far let every robot home (they are only added here when they do), so
    a deadlock needs one of the new waits: ``who`` holding at ``a`` until a robot is at
    ``d``, while getting that robot to ``d`` needs (through the waits it meets on the
    way, and theirs, and so on) ``who`` past ``a``.  Only the waits on that way are
    followed.
    """
    # (Every robot's waits are kept sorted by ``at``.)
    mine = sorted([*waits.get(who, []), *extra], key=lambda w: w.at)

    def of(r: int) -> list[TimedWait]:
        return mine if r == who else waits.get(r, [])

    for e in extra:
        need: dict[int, float] = {e.robot: e.distance}
        done: dict[int, int] = {}
        todo = [e.robot]
        while todo:
            r = todo.pop()
            ws = of(r)
            k = done.get(r, 0)
            while k < len(ws) and ws[k].at < need[r]:
                w = ws[k]
                k += 1
                if w.distance > need.get(w.robot, 0.0):
                    need[w.robot] = w.distance
                    if w.robot == who and w.distance > e.at:
                        return False  # who must pass where it holds: a cycle
                    todo.append(w.robot)
            done[r] = k
    return True


#: Runs of the waves' timeline, each with more robots kept to the wave order.
_STRICT_ROUNDS = 6
#: Simulation step of :func:`schedule_meetings`, in reaches (a robot moves at unit speed).
_STEP = 0.5
#: Most simulation steps, in steps of the longest path (a stall is a bug, never a plan).
_STEPS_REL = 64


def schedule_meetings(
    sequence: list[int],
    pairs: dict[tuple[int, int], tuple[bool, bool]],
    lines: dict[int, Any],
    lengths: dict[int, float],
    reach: float,
    given: dict[int, list[TimedWait]] | None = None,
    *,
    meet: Meetings,
    fixed: set[int] | frozenset[int] = frozenset(),
    trusted: Callable[[int, int], bool] | None = None,
    barred: Callable[[int, int], bool] | None = None,
    pace: dict[int, tuple[FloatArray, FloatArray]] | None = None,
    checkpoint: Callable[[], None] | None = None,
    finish: list[float] | None = None,
) -> tuple[dict[int, list[TimedWait]], dict[int, list[int]]]:
    """Choose who goes first at each meeting along one simulated timeline, and the waits.

    A meeting where only one robot may go first (the other's source or its own
    destination lies in it) is decided before anyone moves.  Then every robot drives
    at unit speed from time 0, holding where its waits hold it, and each other meeting
    is decided when the first of its two robots is about to pass its hold point: that
    robot goes first unless the other is already inside, or unless the other comes
    earlier in ``sequence`` and would be delayed; the other gets the waits that keep
    it behind (:func:`_follow`).  Every free decision follows one timeline, so those
    waits form no cycle; a decision that would close one with the forced ones
    (:func:`_completes`) is taken the other way, or, when neither way is open, the
    robot stays home: it is returned in ``dropped`` with the robot concerned, and the
    timeline is run again without it.

    Parameters
    ----------
    sequence : list of int
        The robots, in priority order (ties and delays go to the earlier).
    pairs : dict
        The pairs ``(i, j)``, ``i < j``, whose paths come within ``reach``; their
        values are not read.
    lines : dict
        Each robot's drawn path (a shapely LineString).
    lengths : dict
        Each robot's exact path length (the drawn line is scaled to it).
    reach : float
        The distance within which two paths meet.
    given : dict, optional
        The waits of committed robots (``fixed``): they keep them, get no more, and go
        first at every meeting with a new robot.
    meet : Meetings
        Where the paths meet, kept between calls.
    fixed : set of int, optional
    trusted : callable, optional
        ``trusted(back, lead)`` is true when the planner already keeps ``back``'s source
        and ``lead``'s destination at the separation from the other's path (waves do),
        so that ``back`` may hold at its source and ``lead`` may park in a meeting with
        ``back`` going first.
    barred : callable, optional
        ``barred(first, other)`` is true when ``first`` may not go first at any meeting
        with ``other``.
    pace : dict, optional
        Robot to ``(stations, times)``: when it would be at each arc length driving
        alone (:func:`nipath.motion.profile_stations`).  A robot drives on its own
        clock, which stands still while it holds; robots not in it drive at unit speed.
    checkpoint : callable, optional
        Called at every step of the timeline (it may raise, to stop the planner).
    finish : list, optional
        Gets one entry appended: when the last robot arrives on the timeline (seconds
        with ``pace``, else arc length at unit speed), to within one step.

    Returns
    -------
    waits : dict
        Robot to its waits, sorted by ``at``.
    dropped : dict
        Robots that stay home, each with the robots concerned.
    """
    given = given or {}
    out: dict[int, list[int]] = {}
    clock = [0.0]
    while True:
        live = [i for i in sequence if i not in out]
        waits, drop = _timeline(
            live, pairs, lines, lengths, reach, given, meet, fixed, trusted or _never,
            barred or _never, pace, checkpoint, clock,
        )  # fmt: skip
        if drop is None:
            break
        out[drop[0]] = [drop[1]]
    if finish is not None:
        finish.append(clock[0])
    return waits, out


def _never(back: int, lead: int) -> bool:
    return False


def _out_of_wave_order(
    first: int, other: int, *, strict: frozenset[int], wave: dict[int, int]
) -> bool:
    """Whether ``first`` going first against ``other`` breaks the wave order for ``strict``."""
    return (first in strict or other in strict) and wave[first] > wave[other]


def _goes_first(
    r_through: float,
    r_left: float,
    o_there: float,
    o_through: float,
    o_left: float,
    r_ranks_first: bool,
) -> bool:
    """Whether robot r, at its hold point, goes first rather than robot o (not in yet).

    Times from now on each robot's own clock: r is through the meeting after
    ``r_through`` and home after ``r_left``; o reaches its hold point after ``o_there``,
    is through after ``o_through`` and home after ``o_left``.  Going first delays the
    other by what it makes it wait.  The choice is the one whose later arrival of the
    two is earlier (the makespan is the latest arrival), then the one that delays
    less, then the sequence.
    """
    o_delay = max(0.0, r_through - o_there)
    r_delay = o_through
    if_r = (max(r_left, o_left + o_delay), o_delay)
    if_o = (max(r_left + r_delay, o_left), r_delay)
    if if_r != if_o:
        return if_r < if_o
    return r_ranks_first


def _hold(start: float, *, reach: float) -> float:
    """Return where a robot holds short of a stretch from ``start``: by the reach, or at 0."""
    return start - reach if start - reach >= reach else 0.0


def _past(end: float, length: float, *, reach: float) -> float:
    """Return where a robot is past a stretch ending at ``end``: by the reach, or home."""
    return length if end + reach >= length - reach else end + reach


def _timeline(
    sequence: list[int],
    pairs: dict[tuple[int, int], tuple[bool, bool]],
    lines: dict[int, Any],
    lengths: dict[int, float],
    reach: float,
    given: dict[int, list[TimedWait]],
    meet: Meetings,
    fixed: set[int] | frozenset[int],
    trusted: Callable[[int, int], bool],
    barred: Callable[[int, int], bool],
    pace: dict[int, tuple[FloatArray, FloatArray]] | None = None,
    checkpoint: Callable[[], None] | None = None,
    clock: list[float] | None = None,
) -> tuple[dict[int, list[TimedWait]], tuple[int, int] | None]:
    """One run of :func:`schedule_meetings`: the waits, or the first robot that must stay home.

    ``clock[0]`` is set to when the last robot arrives (the run's step count times its
    tick).
    """
    place = {i: k for k, i in enumerate(sequence)}
    waits: dict[int, list[TimedWait]] = {
        i: sorted(given.get(i, []), key=lambda w: w.at) for i in sequence
    }
    needs: dict[int, set[int]] = {i: {w.robot for w in waits[i]} for i in sequence}

    hold = partial(_hold, reach=reach)
    past = partial(_past, reach=reach)

    def depends(a: int, b: int) -> bool:
        """Whether ``a`` waits, directly or through others, for ``b``."""
        seen, todo = {a}, [a]
        while todo:
            for nxt in needs[todo.pop()]:
                if nxt == b:
                    return True
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return False

    # Each meeting: the two robots and their stretches, (r, s, r0, r1, s0, s1).
    meetings: list[tuple[int, int, float, float, float, float]] = []
    for i, j in sorted(pairs):
        if i in place and j in place and not (i in fixed and j in fixed):
            for x0, x1, y0, y1 in meet(i, j, lines, lengths):
                meetings.append((i, j, x0, x1, y0, y1))

    def may(m: int, first: int) -> bool:
        """Whether ``first`` may go first at meeting ``m`` (the other holds short)."""
        i, j, x0, x1, y0, y1 = meetings[m]
        if first == i:
            ok = trusted(j, i) or (y0 > 0.0 and x1 < lengths[i])
            return ok and j not in fixed and not barred(i, j)
        ok = trusted(i, j) or (x0 > 0.0 and y1 < lengths[j])
        return ok and i not in fixed and not barred(j, i)

    def decide(m: int, first: int) -> bool:
        """Put the other robot of ``m`` behind ``first``, unless that closes a cycle."""
        i, j, x0, x1, y0, y1 = meetings[m]
        if first == i:
            lead, back, lead_st, back_st = i, j, (x0, x1), (y0, y1)
        else:
            lead, back, lead_st, back_st = j, i, (y0, y1), (x0, x1)
        new = _follow(
            lines[back], lines[lead], hold(back_st[0]), back_st, lead_st,
            past(lead_st[1], lengths[lead]), reach, lengths[back], lengths[lead], lead,
        )  # fmt: skip
        if depends(lead, back) and not _completes(waits, lengths, back, new):
            return False
        waits[back] = sorted([*waits[back], *new], key=lambda w: w.at)
        needs[back].add(lead)
        return True

    # Forced meetings first, in the order of the sequence.
    open_at: dict[int, list[tuple[float, int]]] = {i: [] for i in sequence}
    for m, (i, j, x0, _x1, y0, _y1) in sorted(
        enumerate(meetings), key=lambda e: (min(place[e[1][0]], place[e[1][1]]), e[0])
    ):
        i_may, j_may = may(m, i), may(m, j)
        later = i if place[i] > place[j] else j
        other = j if later == i else i
        if i_may and j_may:
            open_at[i].append((hold(x0), m))
            open_at[j].append((hold(y0), m))
        elif not (i_may or j_may) or not decide(m, i if i_may else j):
            if later in fixed:
                later, other = other, later
            return waits, (later, other)
    for i in sequence:
        open_at[i].sort()

    # The timeline.
    pos = dict.fromkeys(sequence, 0.0)
    nxt = dict.fromkeys(sequence, 0)  # first open meeting not yet decided, per robot
    seen = dict.fromkeys(sequence, 0)  # first wait not yet passed, per robot
    decided: set[int] = set()
    step = _STEP * reach
    longest = max(lengths[i] for i in sequence) if sequence else 0.0
    eps = 1e-9 * max(longest, 1.0)
    # Each robot's pace: its own driving time at each arc length (unit speed without),
    # and its own clock, which stands still while it holds.
    paced = pace or {}
    own = dict.fromkeys(sequence, 0.0)

    def when(r: int, s: float) -> float:
        if r not in paced:
            return s
        st, tt = paced[r]
        return float(np.interp(s, st, tt))

    def where(r: int, t: float) -> float:
        if r not in paced:
            return t
        st, tt = paced[r]
        return float(np.interp(t, tt, st))

    top = max(
        [1.0 if r not in paced else float(np.max(np.diff(paced[r][0]) / np.diff(paced[r][1])))
         for r in sequence] or [1.0]
    )  # fmt: skip
    tick = step / top
    slowest = max([when(r, lengths[r]) for r in sequence] or [0.0])
    budget = _STEPS_REL * (int(slowest / tick) + 2) + 4 * len(sequence)

    def allowed(r: int) -> float:
        ws = waits[r]
        k = seen[r]
        while k < len(ws) and ws[k].at < pos[r] - eps:
            k += 1
        seen[r] = k
        for w in ws[k:]:
            if pos[w.robot] < w.distance - eps:
                return w.at
        return lengths[r]

    moving = [i for i in sequence if lengths[i] > 0.0]
    for steps in range(budget):
        if not moving:
            if clock is not None:
                clock[0] = steps * tick
            return waits, None
        if checkpoint is not None:
            checkpoint()
        moved = False
        for r in moving:
            while True:
                to = min(where(r, own[r] + tick), allowed(r))
                opens = open_at[r]
                k = nxt[r]
                while k < len(opens) and opens[k][1] in decided:
                    k += 1
                nxt[r] = k
                if k == len(opens) or opens[k][0] >= to - eps:
                    break  # no meeting to decide before r gets to ``to``
                m = opens[k][1]
                i, j, x0, x1, y0, y1 = meetings[m]
                o = j if r == i else i
                o_hold = hold(y0) if r == i else hold(x0)
                r_exit = past(x1, lengths[i]) if r == i else past(y1, lengths[j])
                decided.add(m)
                # r goes first when the other is not in yet and either r is through
                # before the other can reach its hold point (no one is delayed) or r
                # comes first in the sequence (the longer trip).
                o_exit = past(y1, lengths[j]) if r == i else past(x1, lengths[i])
                if (
                    pos[o] <= o_hold + eps
                    and _goes_first(
                        when(r, r_exit) - own[r], when(r, lengths[r]) - own[r],
                        when(o, o_hold) - own[o], when(o, o_exit) - own[o],
                        when(o, lengths[o]) - own[o], place[r] < place[o],
                    )
                    and decide(m, r)
                ):  # fmt: skip
                    continue
                if not decide(m, o) and not (pos[o] <= o_hold + eps and decide(m, r)):
                    later, other = (r, o) if r not in fixed else (o, r)
                    return waits, (later, other)
            if to > pos[r]:
                pos[r] = to
                own[r] = when(r, to)
                moved = True
        moving = [i for i in moving if pos[i] < lengths[i] - eps]
        if not moved and moving:
            # Every robot left is held: the waits close a cycle after all.
            r = max(moving, key=lambda k: place[k])
            return waits, (r, next(iter(needs[r]), r))
    r = max(moving, key=lambda k: place[k])
    return waits, (r, next(iter(needs[r]), r))
