"""Collision checks of a smoothed path against obstacles, accepted paths and endpoints.

The smoothed path is sampled with a known chord error ``e`` per sample segment (0 on
lines), so every check is a distance test with that error added: conservative, never
optimistic.  A sample segment too close to call is not taken as a collision at once:
its sub-arc is split, with the error bound shrinking fourfold per split, until it is
cleared or its error is below the verifier's tolerance.  So an arc that clears a
corner by a margin far smaller than the sampling error is accepted, as the smoothing
intends, and the planner and the verifier agree.  Obstacles are tested after
shrinking them by half the verifier's separation, so that running along an obstacle
side is allowed but entering it is not.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nipath._types import Coords, FloatArray, IntArray
from nipath.geometry import (
    PointIndex,
    SegmentIndex,
    Tolerance,
    boundary_segments,
    distinct,
    erode,
    point_segment_distance,
    segment_distance,
)
from nipath.geometry.grid import (
    cut_quadratics,
    pieces_as_quadratics,
    screen_pairs,
    split_quadratics,
)
from nipath.problem import Problem
from nipath.smoothing import Smoothed

__all__ = ["CollisionChecker", "Samples", "least_gap", "sample_smoothed"]

#: Which sample segments ``(a, b, err)`` come too close to something.
_Near = Callable[[Coords, Coords, FloatArray], IntArray]


@dataclass(frozen=True)
class Samples:
    """A path cut into straight sample segments ``a[i] - b[i]``."""

    a: Coords
    b: Coords
    #: Chord error of each sample segment (0 for pieces that are lines).
    err: FloatArray
    #: Reference-edge index each sample segment follows.
    edge: IntArray
    #: Every control point of every piece, and the first sample segment of its piece
    #: (the arc lies in the hull of its control points: the exact bounds test).
    ctrl: Coords
    ctrl_sample: IntArray
    #: Per sample segment: the control points of its piece (a line's middle control
    #: point is its midpoint) and its parameter range there, so that a doubtful one
    #: can be split; the sub-arcs are only built for those.
    piece: FloatArray
    t0: FloatArray
    t1: FloatArray

    def sub(self, idx: IntArray) -> FloatArray:
        """Return the control points ``(k, 3, 2)`` of the sub-arcs of samples ``idx``."""
        c, u, v = self.piece[idx], self.t0[idx], self.t1[idx]
        sub = np.empty((len(idx), 3, 2))
        # The ends must be the sample points exactly: they are the chords tested (so
        # only the middle control point is evaluated, the polar form at (u, v)).
        sub[:, 0], sub[:, 1], sub[:, 2] = self.a[idx], _blossom(c, u, v), self.b[idx]
        return sub


def _blossom(c: FloatArray, u: FloatArray, v: FloatArray) -> FloatArray:
    """Evaluate the polar form of quadratics ``c`` (k, 3, 2) at parameter pairs ``(u, v)``."""
    u, v = u[:, None], v[:, None]
    return (  # type: ignore[no-any-return]
        (1 - u) * (1 - v) * c[:, 0] + ((1 - u) * v + u * (1 - v)) * c[:, 1] + u * v * c[:, 2]
    )


def _err(sub: FloatArray) -> FloatArray:
    d = sub[:, 0] - 2.0 * sub[:, 1] + sub[:, 2]
    return np.hypot(d[:, 0], d[:, 1]) / 4.0  # type: ignore[no-any-return]


def sample_smoothed(smoothed: Smoothed, chord_error: float) -> Samples:
    """Cut a smoothed path into sample segments within ``chord_error``.

    Parameters
    ----------
    smoothed : Smoothed
    chord_error : float

    Returns
    -------
    Samples

    Notes
    -----
    Every piece is cut at once, with the arithmetic of :func:`~nipath.pieces.steps_for`,
    ``numpy.linspace`` and :func:`~nipath.geometry.quad_points` element by element
    (so the samples are those of cutting each piece alone); a line's samples are its
    own two points.
    """
    pieces = smoothed.pieces
    line = np.fromiter((p.kind == "line" for p in pieces), dtype=bool, count=len(pieces))
    # Every piece as a quadratic (a line's middle control point is its midpoint, as
    # ``mean`` makes it: the sum of the two, halved), its steps and chord error, in one
    # compiled call: paths have dozens of pieces and are sampled per attempt.
    ctrl = (
        smoothed.points
        if smoothed.points is not None
        else np.concatenate([p.points for p in pieces])
    )
    quads, steps, first, err_of = pieces_as_quadratics(ctrl, line, chord_error, midpoint=True)
    edge_of = np.array(smoothed.edges, dtype=np.int64).reshape(-1, 2)
    a, b, errs, edge, c, t0, t1 = cut_quadratics(quads, line, steps, first, err_of, edge_of)
    ctrl_sample = np.repeat(first, np.where(line, 2, 3))
    return Samples(a, b, errs, edge, ctrl, ctrl_sample.astype(np.int64), c, t0, t1)


def least_gap(separation: float, tolerance: Tolerance) -> float:
    """Return how near two paths, or a path and a robot standing still, may come.

    The verifier's bound.

    Parameters
    ----------
    separation : float
        ``2 * robot_radius + clearance``.
    tolerance : Tolerance

    Returns
    -------
    float
        The separation less the tolerance when it is positive (the separation itself,
        to the tolerance); for point robots the tolerance, so that no two paths share
        a point and none runs over another robot's endpoint.  The collision check keeps
        half a tolerance more; endpoints are refused nearer each other than the
        separation less a quarter (:func:`nipath.make_problem`).

    Examples
    --------
    >>> least_gap(1.0, Tolerance(1.0)) < 1.0 < least_gap(1.0, Tolerance(1.0)) + 1e-8
    True
    """
    if separation > 0:
        return separation - tolerance.separation
    return tolerance.separation


def _close(
    q: IntArray,
    t: IntArray,
    bound: FloatArray,
    a: Coords,
    b: Coords,
    ta: Coords,
    tb: Coords | None,
) -> IntArray:
    """Return the sorted distinct ``q`` of the pairs whose numpy distance is within bound.

    The distance is :func:`segment_distance` of sample segments ``a[q] b[q]`` and
    segments ``ta[t] tb[t]``, or :func:`point_segment_distance` of points ``ta[t]``
    (``tb`` None).  A compiled screen decides the pairs clearly within or beyond their
    bound, and numpy the rest, so the answer is numpy's for every pair.
    """
    flag = screen_pairs(a, b, ta, tb, q, t, bound, _SCREEN_SLACK)
    unsure = np.flatnonzero(flag == 2)
    if len(unsure):
        u, v = q[unsure], t[unsure]
        if tb is None:
            d = point_segment_distance(ta[v], a[u], b[u])
        else:
            d = segment_distance(a[u], b[u], ta[v], tb[v])
        flag[unsure] = d <= bound[unsure]
    return distinct(q[flag == 1])


#: Relative slack of the compiled distance screen (see :func:`screen_pairs`).
_SCREEN_SLACK = 1e-9


#: Sample segments checked first when the robot's last path hit among its first ones.
_HEAD = 16
#: Pieces per split of a doubtful sample segment, and how often it may be split.
_SPLIT_PARTS = 4
_SPLIT_ROUNDS = 12


class CollisionChecker:
    """Everything a new path must avoid, growing as paths are accepted.

    Parameters
    ----------
    problem : Problem
    separation : float
        Required gap between the paths of two robots (and a path and another robot's
        endpoint), before tolerances.
    """

    def __init__(self, problem: Problem, *, separation: float) -> None:
        tol: Tolerance = problem.tolerance
        self._slack = 2.0 * tol.separation
        # Another path, or a robot standing still, may be passed at the separation
        # itself, to the tolerance: two endpoints exactly 2 r + c apart are valid
        # input, and a path leaving one of them starts at that distance from the other
        # (stress run 2: robots at docks 2 r apart were all discarded).  The verifier
        # allows a whole tolerance less, the input a quarter (see ``least_gap``).
        self._gap = least_gap(separation, tol) + tol.separation / 2.0
        # Far out the obstacles are shrunk about a point of the map: GEOS shrank the
        # merged walls 1e10 out to nothing, and this check lost them (stress run 6).
        origin = None
        if tol.noisy and problem.merged:
            x, y = problem.merged[0].rings[0][0].tolist()
            origin = (x, y)
        ea, eb = boundary_segments(erode(problem.merged, tol.separation / 2.0, origin))
        if problem.inner_bounds is not None:
            # Paths stay in the bounds (their nodes do, and an arc lies in the hull of
            # its corners), so the walls' outer ring, a floor's width out, is never
            # near one; left in, it stretched the index's grid to three times the
            # floor, with every rack in a few cells.
            x0, y0, x1, y1 = problem.inner_bounds
            m = 0.25 * max(x1 - x0, y1 - y0)
            lo, hi = np.minimum(ea, eb), np.maximum(ea, eb)
            keep = (hi[:, 0] >= x0 - m) & (lo[:, 0] <= x1 + m)
            keep &= (hi[:, 1] >= y0 - m) & (lo[:, 1] <= y1 + m)
            ea, eb = ea[keep], eb[keep]
        # Grids, not STRtrees: many small queries per plan, where GEOS's per-query overhead
        # dominated; the answers are the same.
        self._obstacles = SegmentIndex(ea, eb, grid=True)
        self._oa, self._ob = ea, eb
        self._bounds = problem.inner_bounds
        self._endpoints = np.array(
            [xy for r in problem.robots for xy in (r.source, r.destination)], dtype=float
        )
        self._owner = np.repeat(np.arange(len(problem.robots)), 2)
        self._reset()

    def fresh(self, standing: Coords, owner: IntArray) -> CollisionChecker:
        """Return a checker for a new wave: no accepted paths, other robots standing.

        Parameters
        ----------
        standing : (k, 2) ndarray of float
            Where robots stand (or may stand) during the wave: no path comes closer
            than the separation, except to its own robot's points.
        owner : (k,) ndarray of int
            The robot standing at each point (-1: nobody planned in this wave).

        Returns
        -------
        CollisionChecker
            Sharing this one's obstacle index.
        """
        out = copy.copy(self)
        out._endpoints = np.asarray(standing, dtype=float).reshape(-1, 2)
        out._owner = np.asarray(owner, dtype=np.int64)
        out._reset()
        return out

    def release(self, points: IntArray) -> None:
        """Stop keeping paths off some standing points (a robot gone from the wave).

        Parameters
        ----------
        points : (k,) ndarray of int
            Indices into the ``standing`` array this checker was made with.
        """
        self._free[np.asarray(points, dtype=np.int64)] = True

    def _reset(self) -> None:
        pts = self._endpoints
        self._standing = PointIndex(pts, grid=True) if len(pts) else None
        self._free = np.zeros(len(pts), dtype=bool)
        self._acc_a: list[Coords] = []
        self._acc_b: list[Coords] = []
        self._acc_e: list[FloatArray] = []
        self._accepted = SegmentIndex(np.zeros((0, 2)), np.zeros((0, 2)), grid=True)
        self._aa = self._ab = np.zeros((0, 2))
        self._ae = np.zeros(0)
        # The robot and sample segment of the last hit found (see first_collision).
        self._recent: tuple[int, int] | None = None

    def first_collision(self, samples: Samples, robot: int) -> int | None:
        """Return the index of the first sample segment that collides, or None.

        Parameters
        ----------
        samples : Samples
        robot : int
            The robot the path belongs to (its own endpoints are not obstacles).

        Returns
        -------
        int or None
        """
        checks = (self._near_obstacles, self._near_paths, self._near_endpoints(robot))
        hit = None
        recent = self._recent
        if recent is not None and recent[0] == robot and recent[1] < _HEAD < len(samples.a):
            # The last path of this robot hit near its start (a robot parked beside its
            # source, passed too near attempt after attempt): its first samples alone
            # usually settle the answer, for a quarter of the cost.
            hit = self._head_hit(samples, checks)
        if hit is None:
            hit = self._full_hit(samples, checks)
        self._recent = None if hit is None else (robot, hit)
        return hit

    def _head_hit(self, samples: Samples, checks: tuple[_Near, ...]) -> int | None:
        """Return :meth:`first_collision`'s answer from the first samples, or None if undecided.

        The near tests flag each sample segment on its own, so the flags of the first
        ``_HEAD`` are those of the whole path.  A check that flags some of them and
        finds one sure at once returns the least sure one for the whole path too (the
        rest only add later indices); a check that flags none of them returns a later
        index, or nothing.  Only if every check is one of the two, and one has a hit,
        is the answer certain without the rest of the path.
        """
        a, b, err = samples.a[:_HEAD], samples.b[:_HEAD], samples.err[:_HEAD]
        best: int | None = None
        for near in checks:
            flagged = near(a, b, err)
            if not len(flagged):
                continue
            sure = flagged[err[flagged] <= self._slack / 8.0]
            if not len(sure):
                return None  # only splitting would tell: ask of the whole path
            first = int(sure.min())
            best = first if best is None else min(best, first)
        if best is None:
            return None
        out = self._outside(samples)
        return best if out is None else min(best, out)

    def _full_hit(self, samples: Samples, checks: tuple[_Near, ...]) -> int | None:
        hits: list[int] = []
        # No query lines are built here: the grid indexes build them only for the few
        # pairs GEOS must decide.
        for near in checks:
            hit = self._confirm(samples, near)
            if hit is not None:
                hits.append(hit)
        out = self._outside(samples)
        if out is not None:
            hits.append(out)
        return min(hits) if hits else None

    def _outside(self, samples: Samples) -> int | None:
        """Return the first sample segment whose piece has a control point out of bounds."""
        if self._bounds is None:
            return None
        x0, y0, x1, y1 = self._bounds
        c = samples.ctrl
        out = (c[:, 0] < x0) | (c[:, 0] > x1) | (c[:, 1] < y0) | (c[:, 1] > y1)
        bad = np.flatnonzero(out)
        return int(samples.ctrl_sample[bad[0]]) if len(bad) else None

    def _confirm(self, samples: Samples, near: _Near) -> int | None:
        """Return the first sample segment that ``near`` flags and splitting does not clear."""
        a, b, err = samples.a, samples.b, samples.err
        parent = np.arange(len(a))
        sub: FloatArray | None = None
        for _ in range(_SPLIT_ROUNDS):
            flagged = near(a, b, err)
            if not len(flagged):
                return None
            # A chord with (almost) no error that is still too close is a collision;
            # the others are split and looked at again.
            sure = flagged[err[flagged] <= self._slack / 8.0]
            if len(sure):
                return int(parent[sure].min())
            doubtful = samples.sub(flagged) if sub is None else sub[flagged]
            sub = split_quadratics(doubtful, _SPLIT_PARTS)
            parent = np.repeat(parent[flagged], _SPLIT_PARTS)
            a, b, err = sub[:, 0], sub[:, 2], _err(sub)
        return int(parent.min())

    def _near_obstacles(self, a: Coords, b: Coords, err: FloatArray) -> IntArray:
        q, t = self._obstacles.within(a, b, float(err.max(initial=0.0)))
        if not len(q):
            return q
        return _close(q, t, err[q], a, b, self._oa, self._ob)

    def _near_paths(self, a: Coords, b: Coords, err: FloatArray) -> IntArray:
        reach = self._gap + float(err.max(initial=0.0)) + float(self._ae.max(initial=0.0))
        q, t = self._accepted.within(a, b, reach + self._slack)
        if not len(q):
            return q
        bound = self._gap + err[q] + self._ae[t]
        return _close(q, t, bound, a, b, self._aa, self._ab)

    def _near_endpoints(self, robot: int) -> _Near:
        mine = self._owner == robot

        def near(a: Coords, b: Coords, err: FloatArray) -> IntArray:
            if self._standing is None:
                return np.zeros(0, dtype=np.int64)
            reach = self._gap + float(err.max(initial=0.0)) + self._slack
            q, t = self._standing.within(a, b, reach)
            keep = ~mine[t] & ~self._free[t]
            q, t = q[keep], t[keep]
            if not len(q):
                return q  # type: ignore[no-any-return]
            bound = self._gap + err[q]
            return _close(q, t, bound, a, b, self._endpoints, None)

        return near

    def accept(self, samples: Samples) -> None:
        """Add an accepted path: later paths must keep clear of it.

        Parameters
        ----------
        samples : Samples
        """
        self._acc_a.append(samples.a)
        self._acc_b.append(samples.b)
        self._acc_e.append(samples.err)
        self._aa = np.concatenate(self._acc_a)
        self._ab = np.concatenate(self._acc_b)
        self._ae = np.concatenate(self._acc_e)
        self._accepted = SegmentIndex(self._aa, self._ab, grid=True)
