"""Path shifting and Bezier smoothing of reference paths (docs/design.md §3).

At a turning point with deflection ``phi`` a quadratic arc with equal legs ``L`` replaces
the corner.  ``thesis`` legs are ``R tan(phi/2)`` (which turn tighter than ``R``:
``rho_min = R cos(phi/2)``); ``curvature`` legs are ``R sin(phi/2) / cos^2(phi/2)``,
for which ``rho_min = R`` exactly.  Before smoothing, each turning point is pushed
outward along its bisector by the arc's apex offset ``(L/2) sin(phi/2)`` plus a small
margin, so that the arc passes just outside the obstacle corner it turns around.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nipath._types import Coords, FloatArray
from nipath.geometry import Tolerance, quad_depth, quad_min_radius
from nipath.pieces import Piece
from nipath.problem import Smoothing

__all__ = ["Misfit", "Smoothed", "deflections", "leg_lengths", "shift_path", "smooth_path"]

#: How often the shift may be grown where an arc still cuts its corner.
_SHIFT_ROUNDS = 8


def deflections(points: Coords) -> FloatArray:
    """Return the deflection angle at each interior vertex of a polyline.

    Parameters
    ----------
    points : (m + 1, 2) ndarray of float

    Returns
    -------
    (m - 1,) ndarray of float
        0 = straight on, pi = U-turn.

    Examples
    --------
    >>> np.degrees(deflections(np.array([[0., 0.], [1., 0.], [1., 1.]]))).round(6).tolist()
    [90.0]
    """
    din = points[1:-1] - points[:-2]
    dout = points[2:] - points[1:-1]
    c = din[:, 0] * dout[:, 1] - din[:, 1] * dout[:, 0]
    d = np.einsum("ij,ij->i", din, dout)
    return np.arctan2(np.abs(c), d)  # type: ignore[no-any-return]


def leg_lengths(phi: FloatArray, turning_radius: float, mode: Smoothing) -> FloatArray:
    """Return the leg length of the arc at each deflection ``phi``.

    Parameters
    ----------
    phi : (k,) ndarray of float
    turning_radius : float
    mode : Smoothing

    Returns
    -------
    (k,) ndarray of float
        ``inf`` for a U-turn.

    Examples
    --------
    >>> right = np.array([np.pi / 2])
    >>> leg_lengths(right, 1.0, Smoothing.THESIS).round(6).tolist()
    [1.0]
    >>> leg_lengths(right, 1.0, Smoothing.CURVATURE).round(6).tolist()
    [1.414214]
    """
    half = phi / 2.0
    with np.errstate(divide="ignore"):
        cos = np.cos(half)
        if mode is Smoothing.THESIS:
            legs = turning_radius * np.tan(half)
        else:
            legs = turning_radius * np.sin(half) / (cos * cos)
    return np.where(cos > 1e-12, legs, np.inf)


def _corner_depth(
    shifted: Coords,
    corners: Coords,
    u_in: FloatArray,
    u_out: FloatArray,
    turning_radius: float,
    mode: Smoothing,
) -> FloatArray:
    """How far each corner's arc reaches into the corner's obstacle wedge (< 0: clear).

    The wedge at a corner is the region left of both the incoming and the outgoing
    reference line (right of both, for a right turn): where the obstacle the path turns
    around must lie.  The depth is exact (:func:`~nipath.geometry.quad_depth`), so the
    shift and the collision check agree on what clears the corner.
    """
    phi = deflections(shifted)
    legs = leg_lengths(phi, turning_radius, mode)
    legs = np.where(np.isfinite(legs), legs, 0.0)[:, None]
    t = shifted[1:-1]
    back = shifted[:-2] - t
    ahead = shifted[2:] - t
    p0 = t + legs * back / np.hypot(*back.T)[:, None]
    p2 = t + legs * ahead / np.hypot(*ahead.T)[:, None]
    side = np.sign(u_in[:, 0] * u_out[:, 1] - u_in[:, 1] * u_out[:, 0])[:, None]
    # Inward normals of the two reference lines (left of travel for a left turn).
    normals = side[:, :, None] * np.stack([_left(u_in), _left(u_out)], axis=1)
    offsets = np.einsum("khd,kd->kh", normals, corners)
    return quad_depth(np.stack([p0, t, p2], axis=1), normals, offsets)


def _left(u: FloatArray) -> FloatArray:
    return np.stack([-u[:, 1], u[:, 0]], axis=1)


def shift_path(
    points: Coords, *, turning_radius: float, mode: Smoothing, tolerance: Tolerance
) -> Coords:
    """Push every turning point outward along its bisector (docs/design.md §2.6).

    Parameters
    ----------
    points : (m + 1, 2) ndarray of float
        The reference path; its ends stay where they are.
    turning_radius : float
    mode : Smoothing
    tolerance : Tolerance
        ``tolerance.margin`` is the clearance sought between each arc and the corner
        it turns around, when ``turning_radius > 0`` (with ``R = 0`` the path keeps its
        corners and touches the obstacles there, which is allowed).

    Returns
    -------
    (m + 1, 2) ndarray of float

    Notes
    -----
    The thesis shifts by the apex offset ``d = (L/2) sin(phi/2)`` computed from the
    reference angles.  That is the first guess here too; but shifting sharpens the
    turn, which lengthens the legs and deepens the arc, so the shift is then grown
    where an arc still reaches into its corner's obstacle wedge, a few rounds at most.

    Examples
    --------
    >>> p = np.array([[0., 0.], [10., 0.], [10., 10.]])
    >>> shift_path(p, turning_radius=1.0, mode=Smoothing.CURVATURE,
    ...            tolerance=Tolerance(1.0)).round(3).tolist()
    [[0.0, 0.0], [10.415, -0.415], [10.0, 10.0]]
    """
    if len(points) < 3 or turning_radius <= 0:
        return points.copy()
    phi = deflections(points)
    turning = phi > tolerance.angle
    back = points[:-2] - points[1:-1]
    ahead = points[2:] - points[1:-1]
    u_in = -back / np.hypot(*back.T)[:, None]
    u_out = ahead / np.hypot(*ahead.T)[:, None]
    inner = u_out - u_in
    norm = np.hypot(*inner.T)
    inner = inner / np.where(norm > 0, norm, 1.0)[:, None]
    legs = leg_lengths(phi, turning_radius, mode)
    d = np.where(
        turning & np.isfinite(legs),
        np.where(np.isfinite(legs), legs, 0.0) / 2.0 * np.sin(phi / 2.0),
        0.0,
    )
    d = d + np.where(turning, tolerance.margin, 0.0)
    limit = 0.5 * np.minimum(np.hypot(*back.T), np.hypot(*ahead.T))
    d = np.minimum(d, limit)
    shifted = points.copy()
    rate = np.ones_like(d)
    last_d = last_depth = None
    for _ in range(_SHIFT_ROUNDS):
        shifted[1:-1] = points[1:-1] - d[:, None] * inner
        depth = _corner_depth(shifted, points[1:-1], u_in, u_out, turning_radius, mode)
        short = turning & (depth > -tolerance.margin / 2.0)
        if not short.any():
            break
        if last_d is not None and last_depth is not None:
            # Secant estimate of how far the arc moves per unit of shift.
            moved = d - last_d
            with np.errstate(divide="ignore", invalid="ignore"):
                rate = np.where(moved > 0, (last_depth - depth) / moved, rate)
            rate = np.clip(rate, 0.05, 1.0)
        last_d, last_depth = d, depth
        # Never push a corner past half its shorter leg: beyond that the turn is too
        # sharp to fix by shifting, and the collision check will say so.
        d = np.minimum(d + np.where(short, (depth + tolerance.margin) / rate, 0.0), limit)
    return shifted


@dataclass(frozen=True, slots=True)
class Smoothed:
    """A smoothed path and, per piece, the reference edges its two halves follow."""

    pieces: tuple[Piece, ...]
    #: ``(first half, second half)`` reference-edge index of every piece.
    edges: tuple[tuple[int, int], ...]
    min_radius: float | None
    #: Every piece's points in order, in one array, where the pieces are views of it
    #: (the collision check's samples start from it); None if they are not.
    points: Coords | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Misfit:
    """The legs do not fit on reference edge ``edge``: the turning radius cannot be met."""

    edge: int


def smooth_path(
    points: Coords, *, turning_radius: float, mode: Smoothing, tolerance: Tolerance
) -> Smoothed | Misfit:
    """Replace every turning point of a polyline by a quadratic Bezier arc.

    Parameters
    ----------
    points : (m + 1, 2) ndarray of float
        The (shifted) polyline.
    turning_radius : float
    mode : Smoothing
        ``thesis`` shortens legs that do not fit (and the path then turns tighter);
        ``curvature`` never does, and reports a :class:`Misfit` instead.
    tolerance : Tolerance

    Returns
    -------
    Smoothed or Misfit

    Examples
    --------
    >>> p = np.array([[0., 0.], [10., 0.], [10., 10.]])
    >>> s = smooth_path(p, turning_radius=2.0, mode=Smoothing.CURVATURE,
    ...                 tolerance=Tolerance(10.0))
    >>> [piece.kind for piece in s.pieces], round(s.min_radius, 6)
    (['line', 'quadratic', 'line'], 2.0)
    >>> smooth_path(p, turning_radius=20.0, mode=Smoothing.CURVATURE,
    ...             tolerance=Tolerance(10.0))
    Misfit(edge=0)
    """
    m = len(points) - 1
    seg = points[1:] - points[:-1]
    seglen = np.hypot(seg[:, 0], seg[:, 1])
    phi = deflections(points)
    legs = np.where(phi > tolerance.angle, leg_lengths(phi, turning_radius, mode), 0.0)
    if mode is Smoothing.CURVATURE:
        # Make the legs a hair longer than exact, so that neither float rounding of the
        # control points nor the verifier's own error bar can put an arc below R.  A
        # flat arc (tiny apex offset) is the ill-conditioned case and gets the most.
        apex = legs * np.sin(phi / 2.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            extra = np.where(apex > 0, 32.0 * tolerance.rounding / apex, 0.0)
        legs = legs * (1.0 + 0.4 * tolerance.curvature + extra)
    need = np.zeros(m)
    if m > 1:
        need[:-1] += legs
        need[1:] += legs
    over = need > seglen
    if over.any():
        if mode is Smoothing.CURVATURE:
            return Misfit(int(np.argmax(over)))
        # A U-turn's infinite leg becomes "as long as the whole path", then shrinks.
        legs = np.where(np.isfinite(legs), legs, float(seglen.sum()))
        need = np.zeros(m)
        need[:-1] += legs
        need[1:] += legs
        factor = np.where(over, seglen / np.where(need > 0, need, 1.0), 1.0)
        legs = legs * np.minimum(factor[:-1], factor[1:])
    unit = seg / np.where(seglen > 0, seglen, 1.0)[:, None]
    pieces: list[Piece] = []
    halves: list[tuple[int, int]] = []
    cursor = points[0]
    radii = []
    for k in range(1, m):
        leg = float(legs[k - 1])
        if leg <= 0.0:
            if phi[k - 1] > tolerance.angle:
                # R = 0: the corner stays a corner of the polyline.
                pieces.append(Piece("line", np.array([cursor, points[k]])))
                halves.append((k - 1, k - 1))
                cursor = points[k]
            continue
        start = points[k] - leg * unit[k - 1]
        if math.dist(cursor, start) > tolerance.snap:
            pieces.append(Piece("line", np.array([cursor, start])))
            halves.append((k - 1, k - 1))
        else:
            start = cursor
        end = points[k] + leg * unit[k]
        arc = np.array([start, points[k], end])
        pieces.append(Piece("quadratic", arc))
        halves.append((k - 1, k))
        radii.append(quad_min_radius(*arc))
        cursor = end
    if math.dist(cursor, points[m]) > tolerance.snap or not pieces:
        pieces.append(Piece("line", np.array([cursor, points[m]])))
        halves.append((m - 1, m - 1))
    else:
        last = pieces[-1]
        fixed = last.points.copy()
        fixed[-1] = points[m]
        pieces[-1] = Piece(last.kind, fixed)
    return Smoothed(tuple(pieces), tuple(halves), min(radii) if radii else None)
