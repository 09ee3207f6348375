"""The time certifier: a plan's waits keep every execution apart and free of deadlock.

A wait ``{"at": a, "robot_id": B, "distance": d}`` on robot A says that A holds at arc
length at most ``a`` of its own path until B's arc length is at least ``d``.  An
*execution* is any set of monotone progress functions ``s_i(t)`` from 0 to each path's
length that honours every wait: speeds, pauses and delays are free.  This module
certifies, without trusting the planner, that

* every wait is well formed (a known, planned, other robot; finite; ``0 <= a < L_A``
  and ``0 < d <= L_B``);
* the waits admit a complete execution (no cycle: *deadlock-free*); since the states
  the waits allow are closed under the component-wise maximum, a complete execution
  from the start means one from every state the waits allow;
* for every pair of robots related by the waits (directly or through others), the
  region of their coordination space (``s_A`` against ``s_B``) where the footprints come
  within the separation is out of reach of every execution.  Pairs the waits do not
  relate at all are left to the verifier's spatial check (their whole paths must keep
  apart), and robots that stand still to its standing check.

What an execution can reach is bounded by the *implications* of the waits: a wait
``(A, a, B, d)`` means ``s_A > a  =>  s_B >= d``, and they chain: if A past ``a`` needs
C at ``c`` and C past ``c' < c`` needs B at ``d``, A past ``a`` needs B at ``d``.  The
lower bound on every other robot's progress when A is past ``x`` is their closure
(:meth:`Closure.lower`).  A cell ``[x0, x1] x [y0, y1]`` of the coordination space is
unreachable when A at ``x0`` or beyond already needs B beyond ``y1``, or B at ``y0``
needs A beyond ``x1``.  Cells come from chords of the paths, each with its exact arc
length range and a bound on its distance to the curve; a pair of chords closer than
the separation plus those bounds is a cell that may collide, and one that is neither
unreachable nor certainly apart is split until it is one or the other, or the split
budget runs out: then the pair is rejected.  "Unresolved" never means "clear".
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from nipath._types import BoolArray, FloatArray, IntArray

__all__ = ["Closure", "Wait", "check_pairs", "incomplete", "parse_waits", "path_lengths"]

#: How often a cell may be halved (one of its two chords each time: from a chord of
#: twice the separation down to an eighth of the tolerance, 1e-9 of the map, takes
#: about 70 halvings of both), and how many may be pending at once, before the pair
#: is rejected unexamined.
_MAX_SPLITS = 160
_MAX_PENDING = 200_000
#: Gauss-Legendre nodes for the lengths of sub-arcs.
_GAUSS_NODES = 24


@dataclass(frozen=True, slots=True)
class Wait:
    """One wait of a robot: hold at ``at`` or before until ``robot`` is at ``distance``."""

    at: float
    robot: int
    distance: float


def parse_waits(
    raw: Any,
    own: int,
    ids: dict[str, int],
    planned: set[int],
    lengths: dict[int, float],
    slack: float = 0.0,
) -> tuple[list[Wait], list[str]]:
    """Read one feature's ``properties.waits``; return the waits and what is wrong.

    Parameters
    ----------
    raw : object
        The feature's ``waits`` (absent or None: no waits).
    own : int
        The robot's index.
    ids : dict
        Robot id to index.
    planned : set of int
        Indices of the planned robots (a wait on another robot must name one of them).
    lengths : dict
        Path length of every planned robot, as the verifier measured it.
    slack : float, default 0
        How far a ``distance`` may exceed the measured length (the planner's length
        and the verifier's differ in the last digits); it then counts as arrived.

    Returns
    -------
    waits : list of Wait
        The well-formed waits.
    problems : list of str
        One sentence per malformed wait.
    """
    if raw is None:
        return [], []
    if not isinstance(raw, list):
        return [], ["waits must be a list"]
    out: list[Wait] = []
    bad: list[str] = []
    for k, w in enumerate(raw):
        if not isinstance(w, dict) or set(w) != {"at", "robot_id", "distance"}:
            bad.append(f"waits[{k}] must be {{'at', 'robot_id', 'distance'}}")
            continue
        at, rid, dist = w["at"], w["robot_id"], w["distance"]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (at, dist)):
            bad.append(f"waits[{k}]: 'at' and 'distance' must be numbers")
            continue
        at, dist = float(at), float(dist)
        if not (math.isfinite(at) and math.isfinite(dist)):
            bad.append(f"waits[{k}]: 'at' and 'distance' must be finite")
            continue
        other = ids.get(rid) if isinstance(rid, str) else None
        if other is None:
            bad.append(f"waits[{k}] names an unknown robot {rid!r}")
            continue
        if other == own:
            bad.append(f"waits[{k}] waits on the robot itself")
            continue
        if other not in planned:
            bad.append(f"waits[{k}] waits on {rid!r}, which is not planned")
            continue
        if not 0.0 <= at < lengths[own]:
            bad.append(f"waits[{k}]: 'at' {at!r} is outside [0, {lengths[own]!r})")
            continue
        if not 0.0 < dist <= lengths[other] + slack:
            bad.append(f"waits[{k}]: 'distance' {dist!r} is outside (0, {lengths[other]!r}]")
            continue
        out.append(Wait(at, other, min(dist, lengths[other])))
    return out, bad


class Closure:
    """The implications of a set of waits, closed transitively (cached per threshold).

    Parameters
    ----------
    waits : dict
        Robot index to its waits.

    Examples
    --------
    A waits at its start for B to arrive (10); B waits at 2 for C at 5:

    >>> c = Closure({0: [Wait(0.0, 1, 10.0)], 1: [Wait(2.0, 2, 5.0)]})
    >>> c.lower(0, 1.0)
    {1: 10.0, 2: 5.0}
    >>> c.lower(0, 0.0)
    {}
    """

    def __init__(self, waits: dict[int, list[Wait]]) -> None:
        # Each robot's waits sorted by ``at``: which ones apply past x is a prefix.
        self._waits = {i: sorted(ws, key=lambda w: w.at) for i, ws in waits.items() if ws}
        self._ats = {i: [w.at for w in ws] for i, ws in self._waits.items()}
        self._cache: dict[tuple[int, int], dict[int, float]] = {}
        # Per robot, the prefix lengths whose closure is made, and its state then.
        self._known: dict[int, list[int]] = {}
        self._state: dict[tuple[int, int], tuple[dict[int, float], dict[int, int]]] = {}

    def _applying(self, robot: int, x: float) -> int:
        """Return how many of ``robot``'s waits apply once it is at ``x`` (``at < x``)."""
        ats = self._ats.get(robot)
        return 0 if ats is None else bisect.bisect_left(ats, x)

    def lower(self, robot: int, x: float) -> dict[int, float]:
        """Return the least progress of every other robot while ``robot`` is at ``x`` or past.

        Robots with no bound are left out.  ``robot`` at ``x`` or beyond is past the
        ``at`` of every wait with ``at < x``; each such wait's robot is then at its
        ``distance`` at least, and past the ``at`` of its own waits below that, and so on.
        """
        k = self._applying(robot, x)
        key = (robot, k)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        # The closure for fewer of the robot's waits is a start (bounds only grow):
        # from the nearest one already made, follow only the waits added since.
        known = self._known.setdefault(robot, [])
        at = bisect.bisect_left(known, k)
        low: dict[int, float] = {}
        followed: dict[int, int] = {robot: 0}
        if at > 0:
            before, done = self._state[(robot, known[at - 1])]
            low, followed = dict(before), dict(done)
        todo = [(robot, k)]
        # How many waits of each robot have been followed: bounds only grow, so a
        # robot's applying prefix only grows and each wait is followed once.
        while todo:
            r, n = todo.pop()
            ws = self._waits.get(r, [])
            for w in ws[followed.get(r, 0) : n]:
                if w.robot == robot:
                    continue  # a bound on itself: a cycle, which incomplete() reports
                if w.distance > low.get(w.robot, -math.inf):
                    low[w.robot] = w.distance
                    m = self._applying(w.robot, w.distance)
                    if m > followed.get(w.robot, 0):
                        todo.append((w.robot, m))
            followed[r] = max(followed.get(r, 0), n)
        self._cache[key] = low
        self._state[key] = (low, followed)
        known.insert(at, k)
        return low

    def related(self, n: int) -> BoolArray:
        """Return an ``(n, n)`` boolean matrix: ``[a, b]`` when a past some point needs b."""
        out = np.zeros((n, n), dtype=bool)
        for r in self._waits:
            for other in self.lower(r, math.inf):
                out[r, other] = True
        return out


def incomplete(waits: dict[int, list[Wait]], lengths: dict[int, float]) -> dict[int, float]:
    """Return the robots that no execution brings home, with where they stay stuck.

    Every robot drives as far as its unmet waits let it, again and again, until nothing
    moves: the furthest state the waits allow, reached by some execution.  A robot
    short of its length there is stuck in every execution (a cycle of waits).

    Examples
    --------
    >>> incomplete({0: [Wait(1.0, 1, 2.0)], 1: [Wait(1.0, 0, 2.0)]}, {0: 3.0, 1: 3.0})
    {0: 1.0, 1: 1.0}
    >>> incomplete({0: [Wait(1.0, 1, 2.0)]}, {0: 3.0, 1: 3.0})
    {}
    """
    pos = dict.fromkeys(lengths, 0.0)
    # Each round that moves brings a robot to a new ``at`` or home: this many at most.
    for _ in range(sum(len(w) for w in waits.values()) + len(lengths) + 1):
        moved = False
        for i, length in lengths.items():
            reach = min(
                (w.at for w in waits.get(i, []) if pos.get(w.robot, 0.0) < w.distance),
                default=length,
            )
            if reach > pos[i]:
                pos[i] = reach
                moved = True
        if not moved:
            break
    return {i: p for i, p in pos.items() if p < lengths[i]}


# -- the coordination space -------------------------------------------------------


def _gauss(n: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(n)  # type: ignore[no-untyped-call]
    return (x + 1.0) / 2.0, w / 2.0


_NODES, _WEIGHTS = _gauss(_GAUSS_NODES)


def _point(ctrl: FloatArray, t: FloatArray) -> FloatArray:
    """Points of quadratic arcs ``ctrl`` (``(k, 3, 2)``) at parameters ``t`` (``(k,)``)."""
    u = t[:, None]
    out: FloatArray = (1 - u) ** 2 * ctrl[:, 0] + 2 * u * (1 - u) * ctrl[:, 1] + u**2 * ctrl[:, 2]
    return out


def _arc_length(ctrl: FloatArray, t0: FloatArray, t1: FloatArray) -> FloatArray:
    """Lengths of the arcs ``ctrl[k]`` between parameters ``t0[k]`` and ``t1[k]``.

    The speed ``|B'(t)|`` is smooth on each side of its minimum, where it may have a
    kink (at zero, for an arc that turns back): each side is integrated on its own,
    or one rule across it would be off by a thousandth.  Near the minimum of a tight
    arc the speed bends sharply, so each side is cut again at 1/64 and 1/8 of its span
    from the minimum (graded towards it).
    """
    d0, d1 = 2 * (ctrl[:, 1] - ctrl[:, 0]), 2 * (ctrl[:, 2] - ctrl[:, 1])
    dd = d1 - d0
    den = np.einsum("ij,ij->i", dd, dd)
    raw = -np.einsum("ij,ij->i", d0, dd) / np.where(den > 0, den, 1.0)
    cut = np.clip(np.where(den > 0, raw, t0), t0, t1)
    out: FloatArray = np.zeros(len(ctrl))
    spans = []
    for near, far in ((cut, t0), (cut, t1)):
        marks = [near + f * (far - near) for f in (0.0, 1 / 64, 1 / 8, 1.0)]
        spans += [(np.minimum(a, b), np.maximum(a, b)) for a, b in itertools.pairwise(marks)]
    for lo, hi in spans:
        tt = lo[:, None] + (hi - lo)[:, None] * _NODES[None, :]
        vx = (1 - tt) * d0[:, None, 0] + tt * d1[:, None, 0]
        vy = (1 - tt) * d0[:, None, 1] + tt * d1[:, None, 1]
        # A row sum, not a matrix product: the same digits for an arc alone or in a batch.
        out += (hi - lo) * (np.hypot(vx, vy) * _WEIGHTS).sum(axis=1)
    return out


@dataclass
class _Chords:
    """Chords of pieces, as arrays: one row a chord.

    Each row has its robot, its piece's control points (a line ``p0 p1`` stored as
    ``p0 p0 p1``), its parameter range on the piece and its arc-length range on the
    path.
    """

    robot: IntArray
    ctrl: FloatArray
    arc: BoolArray
    t0: FloatArray
    t1: FloatArray
    s0: FloatArray
    s1: FloatArray

    def ends(self) -> tuple[FloatArray, FloatArray]:
        a = np.where(self.arc[:, None], _point(self.ctrl, self.t0), self._line_at(self.t0))
        b = np.where(self.arc[:, None], _point(self.ctrl, self.t1), self._line_at(self.t1))
        return a, b

    def _line_at(self, t: FloatArray) -> FloatArray:
        out: FloatArray = self.ctrl[:, 0] + t[:, None] * (self.ctrl[:, 2] - self.ctrl[:, 0])
        return out

    def err(self) -> FloatArray:
        """Distance bound chord to curve: ``|p0 - 2 p1 + p2| / 4`` of the sub-arc."""
        bend = 2 * (self.ctrl[:, 0] - 2 * self.ctrl[:, 1] + self.ctrl[:, 2])
        dt = self.t1 - self.t0
        # The sub-arc on [t0, t1] has second difference (dt^2) times the arc's.
        out: FloatArray = np.where(self.arc, np.hypot(bend[:, 0], bend[:, 1]) * dt * dt / 8.0, 0.0)
        return out

    def take(self, idx: IntArray) -> _Chords:
        return _Chords(
            self.robot[idx], self.ctrl[idx], self.arc[idx], self.t0[idx], self.t1[idx],
            self.s0[idx], self.s1[idx],
        )  # fmt: skip

    def halves(self) -> tuple[_Chords, _Chords]:
        """Each chord cut in two at its middle parameter (arc lengths measured again)."""
        tm = (self.t0 + self.t1) / 2.0
        sm = np.where(
            self.arc,
            self.s0 + _arc_length(self.ctrl, self.t0, tm),
            (self.s0 + self.s1) / 2.0,
        )
        sm = np.clip(sm, self.s0, self.s1)
        first = _Chords(self.robot, self.ctrl, self.arc, self.t0, tm, self.s0, sm)
        second = _Chords(self.robot, self.ctrl, self.arc, tm, self.t1, sm, self.s1)
        return first, second


def _pieces(paths: dict[int, list[FloatArray]]) -> tuple[list[int], FloatArray, BoolArray]:
    """Every piece of every path, in order: its robot, ``(k, 3, 2)`` controls, arc or not.

    A line ``p0 p1`` is stored as ``p0 p0 p1``.
    """
    owner: list[int] = []
    ctrl: list[FloatArray] = []
    arc: list[bool] = []
    for i, pieces in paths.items():
        for c in pieces:
            owner.append(i)
            arc.append(len(c) == 3)
            ctrl.append(np.asarray(c, dtype=float) if len(c) == 3 else np.array([c[0], c[0], c[1]]))
    return owner, np.array(ctrl, dtype=float).reshape(-1, 3, 2), np.array(arc, dtype=bool)


def _totals(ctrl: FloatArray, arc: BoolArray) -> list[float]:
    """Each piece's length: arcs by :func:`_arc_length` (in one batch), lines exactly."""
    out = [math.dist(c[0], c[2]) for c in ctrl]
    if arc.any():
        k = np.flatnonzero(arc)
        got = _arc_length(ctrl[k], np.zeros(len(k)), np.ones(len(k))).tolist()
        for j, v in zip(k.tolist(), got, strict=True):
            out[j] = v
    return out


def _make(paths: dict[int, list[FloatArray]], step: float) -> tuple[_Chords, dict[int, float]]:
    """Cut every path into chords of arc length about ``step`` at most; return the lengths.

    Every arc's length, and every chord's arc length from its piece's start, are
    integrated in one batch each (the same per-row arithmetic as one piece at a time).
    """
    owner, ctrl, arc = _pieces(paths)
    totals = _totals(ctrl, arc)
    counts = [max(1, math.ceil(t / step)) if step > 0 else 1 for t in totals]
    grids = [np.linspace(0.0, 1.0, n + 1) for n in counts]
    # Arc lengths from each arc's start to each of its chords' ends, all arcs at once.
    rows = [k for k in np.flatnonzero(arc).tolist() for _ in range(counts[k])]
    ends = [t for k in np.flatnonzero(arc).tolist() for t in grids[k][1:].tolist()]
    cum = _arc_length(ctrl[rows], np.zeros(len(rows)), np.array(ends)).tolist() if rows else []
    robot: list[int] = []
    t0: list[FloatArray] = []
    t1: list[FloatArray] = []
    s0: list[FloatArray] = []
    s1: list[FloatArray] = []
    lengths: dict[int, float] = {}
    at = 0.0
    used = 0
    for k, (i, total, n, ts) in enumerate(zip(owner, totals, counts, grids, strict=True)):
        if k == 0 or owner[k - 1] != i:
            at = 0.0
        if arc[k]:
            ss = at + np.concatenate([[0.0], cum[used : used + n]])
            used += n
        else:
            ss = at + ts * total
        ss[-1] = at + total
        robot += [i] * n
        t0.append(ts[:-1])
        t1.append(ts[1:])
        s0.append(ss[:-1])
        s1.append(ss[1:])
        at += total
        lengths[i] = at
    for i in paths:
        lengths.setdefault(i, 0.0)
    per = np.array(counts, dtype=np.int64)
    chords = _Chords(
        np.array(robot, dtype=np.int64), np.repeat(ctrl, per, axis=0),
        np.repeat(arc, per), np.concatenate(t0) if t0 else np.zeros(0),
        np.concatenate(t1) if t1 else np.zeros(0), np.concatenate(s0) if s0 else np.zeros(0),
        np.concatenate(s1) if s1 else np.zeros(0),
    )  # fmt: skip
    return chords, lengths


def path_lengths(paths: dict[int, list[FloatArray]]) -> dict[int, float]:
    """Return the arc length of every path (lines exactly, arcs by Gauss-Legendre)."""
    owner, ctrl, arc = _pieces(paths)
    out = dict.fromkeys(paths, 0.0)
    for i, total in zip(owner, _totals(ctrl, arc), strict=True):
        out[i] += total
    return out


def _segment_distance(a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray) -> FloatArray:
    """Distances between segments ``a0 a1`` and ``b0 b1``, row by row (0 where they cross)."""

    def point_segment(p: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
        d = s1 - s0
        ll = np.einsum("ij,ij->i", d, d)
        t = np.einsum("ij,ij->i", p - s0, d) / np.where(ll > 0, ll, 1.0)
        t = np.clip(np.where(ll > 0, t, 0.0), 0.0, 1.0)
        q = s0 + t[:, None] * d
        out: FloatArray = np.hypot(p[:, 0] - q[:, 0], p[:, 1] - q[:, 1])
        return out

    def orient(p: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
        out: FloatArray = (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (
            r[:, 0] - p[:, 0]
        )
        return out

    d = np.minimum(
        np.minimum(point_segment(a0, b0, b1), point_segment(a1, b0, b1)),
        np.minimum(point_segment(b0, a0, a1), point_segment(b1, a0, a1)),
    )
    o1, o2 = orient(a0, a1, b0), orient(a0, a1, b1)
    o3, o4 = orient(b0, b1, a0), orient(b0, b1, a1)
    cross = (o1 * o2 < 0) & (o3 * o4 < 0)
    out: FloatArray = np.where(cross, 0.0, d)
    return out


def check_pairs(
    paths: dict[int, list[FloatArray]],
    waits: dict[int, list[Wait]],
    related: BoolArray,
    gap: float,
    step: float,
    resolution: float,
) -> set[tuple[int, int]]:
    """Return the pairs of related robots that some execution brings within ``gap``.

    Parameters
    ----------
    paths : dict
        Robot index to its pieces (``(2, 2)`` lines, ``(3, 2)`` quadratic arcs).
    waits : dict
        Robot index to its (well-formed) waits.
    related : (n, n) ndarray
        The pairs to check (:meth:`Closure.related`, either direction).
    gap : float
        Least distance of two robots' reference points at any time.
    step : float
        Initial chord length.
    resolution : float
        Arc length below which a cell that is neither apart nor unreachable is not cut
        again: the pair is rejected.

    Returns
    -------
    set of (int, int)
        Rejected pairs ``(i, j)``, ``i < j``.
    """
    if not paths or not related.any():
        return set()
    closure = Closure(waits)
    chords, _ = _make(paths, step)
    a, b = chords.ends()
    err = chords.err()
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    tree = shapely.STRtree(lines)
    emax = float(err.max()) if len(err) else 0.0
    grow = (gap + 2 * emax) * (1.0 + 1e-6) + 1e-9 * (1.0 + float(np.abs(a).max()))
    x0, y0, x1, y1 = shapely.bounds(lines).T
    qi, ti = tree.query(shapely.box(x0 - grow, y0 - grow, x1 + grow, y1 + grow))
    ri, rj = chords.robot[qi], chords.robot[ti]
    keep = (qi < ti) & (ri != rj)
    qi, ti = qi[keep], ti[keep]
    ri, rj = chords.robot[qi], chords.robot[ti]
    rel = related[ri, rj] | related[rj, ri]
    qi, ti = qi[rel], ti[rel]
    failed: set[tuple[int, int]] = set()
    ca, cb = chords.take(qi), chords.take(ti)
    for _round in range(_MAX_SPLITS + 1):
        if len(ca.robot) == 0:
            break
        a0, a1 = ca.ends()
        b0, b1 = cb.ends()
        d = _segment_distance(a0, a1, b0, b1)
        near = ~(d > gap + ca.err() + cb.err())
        if not near.all():
            idx = np.flatnonzero(near)
            ca, cb = ca.take(idx), cb.take(idx)
        if len(ca.robot) == 0:
            break
        # Drop the cells the waits put out of reach; reject at once a pair with a corner
        # of a cell that the waits allow and where the robots (exactly there: the
        # chords' ends lie on the curves) are nearer than the gap.
        a0, a1 = ca.ends()
        b0, b1 = cb.ends()
        corners = [
            (ca.s0, cb.s0, np.hypot(*(a0 - b0).T)),
            (ca.s0, cb.s1, np.hypot(*(a0 - b1).T)),
            (ca.s1, cb.s0, np.hypot(*(a1 - b0).T)),
            (ca.s1, cb.s1, np.hypot(*(a1 - b1).T)),
        ]
        reach = np.ones(len(ca.robot), dtype=bool)
        for k in range(len(ca.robot)):
            i, j = int(ca.robot[k]), int(cb.robot[k])
            if (min(i, j), max(i, j)) in failed:
                reach[k] = False
                continue
            if closure.lower(i, float(ca.s0[k])).get(j, -math.inf) > cb.s1[k]:
                reach[k] = False
            elif closure.lower(j, float(cb.s0[k])).get(i, -math.inf) > ca.s1[k]:
                reach[k] = False
            else:
                for x, y, dist in corners:
                    if (
                        dist[k] < gap
                        and closure.lower(i, float(x[k])).get(j, -math.inf) <= y[k]
                        and closure.lower(j, float(y[k])).get(i, -math.inf) <= x[k]
                    ):
                        failed.add((min(i, j), max(i, j)))
                        reach[k] = False
                        break
        idx = np.flatnonzero(reach)
        ca, cb = ca.take(idx), cb.take(idx)
        if len(ca.robot) == 0:
            break
        la, lb = ca.s1 - ca.s0, cb.s1 - cb.s0
        small = (np.maximum(la, lb) <= resolution) | (_round == _MAX_SPLITS)
        if len(ca.robot) > _MAX_PENDING:
            small[:] = True
        for k in np.flatnonzero(small).tolist():
            i, j = int(ca.robot[k]), int(cb.robot[k])
            failed.add((min(i, j), max(i, j)))
        big = np.flatnonzero(~small)
        ca, cb = ca.take(big), cb.take(big)
        la, lb = la[big], lb[big]
        cut_a = la >= lb
        ia, ib = np.flatnonzero(cut_a), np.flatnonzero(~cut_a)
        ha = ca.take(ia).halves()
        hb = cb.take(ib).halves()
        ca = _concat([ha[0], ha[1], ca.take(ib), ca.take(ib)])
        cb = _concat([cb.take(ia), cb.take(ia), hb[0], hb[1]])
    return failed


def _concat(parts: list[_Chords]) -> _Chords:
    return _Chords(
        np.concatenate([p.robot for p in parts]),
        np.concatenate([p.ctrl for p in parts]).reshape(-1, 3, 2),
        np.concatenate([p.arc for p in parts]),
        np.concatenate([p.t0 for p in parts]),
        np.concatenate([p.t1 for p in parts]),
        np.concatenate([p.s0 for p in parts]),
        np.concatenate([p.s1 for p in parts]),
    )
