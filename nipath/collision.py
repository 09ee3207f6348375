"""Collision checks of a smoothed path against obstacles, accepted paths and endpoints.

The smoothed path is sampled with a known chord error ``e`` per sample segment (0 on
lines), so every check is a distance test with that error added: conservative, never
optimistic.  Obstacles are tested after shrinking them by half the verifier's
separation, so that running along an obstacle side is allowed but entering it is not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nipath._types import Coords, FloatArray, IntArray
from nipath.geometry import (
    SegmentIndex,
    Tolerance,
    boundary_segments,
    erode,
    point_segment_distance,
    quad_chord_error,
    quad_points,
    segment_distance,
)
from nipath.pieces import steps_for
from nipath.problem import Problem
from nipath.smoothing import Smoothed

__all__ = ["CollisionChecker", "Samples", "sample_smoothed"]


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


def sample_smoothed(smoothed: Smoothed, chord_error: float) -> Samples:
    """Cut a smoothed path into sample segments within ``chord_error``.

    Parameters
    ----------
    smoothed : Smoothed
    chord_error : float

    Returns
    -------
    Samples
    """
    pts, errs, edges = [], [], []
    ctrl, ctrl_sample = [], []
    count = 0
    for piece, (first, second) in zip(smoothed.pieces, smoothed.edges, strict=True):
        ctrl.append(piece.points)
        ctrl_sample.append(np.full(len(piece.points), count))
        n = steps_for(piece, chord_error)
        count += n
        if piece.kind == "line":
            pts.append(piece.points)
            errs.append(np.zeros(1))
            edges.append(np.array([first]))
            continue
        c = piece.points
        p = quad_points(c[0], c[1], c[2], np.linspace(0.0, 1.0, n + 1))
        pts.append(p)
        errs.append(np.full(n, quad_chord_error(c[0], c[1], c[2], n)))
        edges.append(np.where(np.arange(n) < n // 2, first, second))
    a = np.concatenate([p[:-1] for p in pts])
    b = np.concatenate([p[1:] for p in pts])
    return Samples(
        a,
        b,
        np.concatenate(errs),
        np.concatenate(edges).astype(np.int64),
        np.concatenate(ctrl),
        np.concatenate(ctrl_sample).astype(np.int64),
    )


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
        self._sep = separation
        ea, eb = boundary_segments(erode(problem.merged, tol.separation / 2.0))
        self._obstacles = SegmentIndex(ea, eb)
        self._oa, self._ob = ea, eb
        self._bounds = problem.inner_bounds
        self._endpoints = np.array(
            [xy for r in problem.robots for xy in (r.source, r.destination)], dtype=float
        )
        self._owner = np.repeat(np.arange(len(problem.robots)), 2)
        self._acc_a: list[Coords] = []
        self._acc_b: list[Coords] = []
        self._acc_e: list[FloatArray] = []
        self._accepted = SegmentIndex(np.zeros((0, 2)), np.zeros((0, 2)))
        self._aa = self._ab = np.zeros((0, 2))
        self._ae = np.zeros(0)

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
        a, b, err = samples.a, samples.b, samples.err
        hits: list[int] = []
        emax = float(err.max(initial=0.0))
        q, t = self._obstacles.within(a, b, emax)
        if len(q):
            d = segment_distance(a[q], b[q], self._oa[t], self._ob[t])
            bad = q[d <= err[q]]
            if len(bad):
                hits.append(int(bad.min()))
        reach = self._sep + emax + float(self._ae.max(initial=0.0)) + self._slack
        q, t = self._accepted.within(a, b, reach)
        if len(q):
            d = segment_distance(a[q], b[q], self._aa[t], self._ab[t])
            bad = q[d <= self._sep + err[q] + self._ae[t] + self._slack]
            if len(bad):
                hits.append(int(bad.min()))
        others = self._endpoints[self._owner != robot]
        if len(others):
            d = point_segment_distance(others[None, :, :], a[:, None, :], b[:, None, :])
            bad = np.flatnonzero((d <= (self._sep + err + self._slack)[:, None]).any(axis=1))
            if len(bad):
                hits.append(int(bad[0]))
        if self._bounds is not None:
            x0, y0, x1, y1 = self._bounds
            c = samples.ctrl
            out = (c[:, 0] < x0) | (c[:, 0] > x1) | (c[:, 1] < y0) | (c[:, 1] > y1)
            bad = np.flatnonzero(out)
            if len(bad):
                hits.append(int(samples.ctrl_sample[bad[0]]))
        return min(hits) if hits else None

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
        self._accepted = SegmentIndex(self._aa, self._ab)
