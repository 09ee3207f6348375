"""Path shifting and Bezier smoothing of reference paths (SPEC section 3).

At a turning point with deflection ``phi`` a quadratic arc with equal legs ``L`` replaces
the corner.  ``thesis`` legs are ``R tan(phi/2)`` (which turn tighter than ``R``:
``rho_min = R cos(phi/2)``); ``curvature`` legs are ``R sin(phi/2) / cos^2(phi/2)``,
for which ``rho_min = R`` exactly.  Before smoothing, each turning point is pushed
outward along its bisector by the arc's apex offset ``(L/2) sin(phi/2)`` plus a small
margin, so that the arc passes just outside the obstacle corner it turns around.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nipath._types import Coords, FloatArray
from nipath.geometry import Tolerance, quad_min_radius
from nipath.pieces import Piece
from nipath.problem import Smoothing

__all__ = ["Misfit", "Smoothed", "deflections", "leg_lengths", "shift_path", "smooth_path"]

#: How often the shift is recomputed from the shifted polyline's own angles.
_SHIFT_ROUNDS = 3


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
    return np.where(cos > 1e-12, legs, np.inf)  # type: ignore[no-any-return]


def shift_path(
    points: Coords, *, turning_radius: float, mode: Smoothing, tolerance: Tolerance
) -> Coords:
    """Push every turning point outward along its bisector (SPEC 2.6b).

    Parameters
    ----------
    points : (m + 1, 2) ndarray of float
        The reference path; its ends stay where they are.
    turning_radius : float
    mode : Smoothing
    tolerance : Tolerance
        ``tolerance.margin`` is added to every shift when ``turning_radius > 0`` (with
        ``R = 0`` the path keeps its corners and touches the obstacles there, which is
        allowed).

    Returns
    -------
    (m + 1, 2) ndarray of float

    Notes
    -----
    The thesis shifts by the apex offset computed from the reference angles.  Shifting
    changes the angles, and with them the arcs, so the offset is recomputed from the
    shifted polyline a few times; the shift direction stays the reference bisector.

    Examples
    --------
    >>> p = np.array([[0., 0.], [10., 0.], [10., 10.]])
    >>> shift_path(p, turning_radius=1.0, mode=Smoothing.CURVATURE,
    ...            tolerance=Tolerance(1.0)).round(3).tolist()
    [[0.0, 0.0], [10.413, -0.413], [10.0, 10.0]]
    """
    if len(points) < 3:
        return points.copy()
    phi = deflections(points)
    turning = phi > tolerance.angle
    back = points[:-2] - points[1:-1]
    ahead = points[2:] - points[1:-1]
    inner = back / np.hypot(*back.T)[:, None] + ahead / np.hypot(*ahead.T)[:, None]
    norm = np.hypot(*inner.T)
    inner = inner / np.where(norm > 0, norm, 1.0)[:, None]
    shifted = points.copy()
    margin = tolerance.margin if turning_radius > 0 else 0.0
    for _ in range(_SHIFT_ROUNDS if turning_radius > 0 else 0):
        cur = deflections(shifted)
        legs = leg_lengths(cur, turning_radius, mode)
        legs = np.where(np.isfinite(legs), legs, 0.0)
        d = np.where(turning, legs / 2.0 * np.sin(cur / 2.0) + margin, 0.0)
        shifted[1:-1] = points[1:-1] - d[:, None] * inner
    return shifted


@dataclass(frozen=True, slots=True)
class Smoothed:
    """A smoothed path and, per piece, the reference edges its two halves follow."""

    pieces: tuple[Piece, ...]
    #: ``(first half, second half)`` reference-edge index of every piece.
    edges: tuple[tuple[int, int], ...]
    min_radius: float | None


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
