"""Exact paths: chains of straight lines and quadratic Bezier arcs, and their sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from nipath._types import Coords, FloatArray
from nipath.geometry import quad_chord_error, quad_length
from nipath.geometry.grid import pieces_as_quadratics, sample_quadratics

__all__ = ["Piece", "path_length", "sample_path", "steps_for"]


@dataclass(frozen=True, slots=True)
class Piece:
    """One piece of a path: a ``line`` (2 points) or a ``quadratic`` arc (3 control points)."""

    kind: Literal["line", "quadratic"]
    points: Coords

    @property
    def start(self) -> FloatArray:
        """The first point of the piece."""
        return self.points[0]  # type: ignore[no-any-return]

    @property
    def end(self) -> FloatArray:
        """The last point of the piece."""
        return self.points[-1]  # type: ignore[no-any-return]

    def length(self) -> float:
        """Return the exact length of the piece."""
        if self.kind == "line":
            return math.dist(self.points[0], self.points[1])
        p = self.points
        return quad_length(p[0], p[1], p[2])


def path_length(pieces: tuple[Piece, ...]) -> float:
    """Return the exact length of a path.

    Parameters
    ----------
    pieces : tuple of Piece

    Returns
    -------
    float

    Examples
    --------
    >>> path_length((Piece("line", np.array([[0., 0.], [3., 4.]])),))
    5.0
    """
    return math.fsum(p.length() for p in pieces)


def steps_for(piece: Piece, chord_error: float) -> int:
    """Return the even number of equal steps that samples ``piece`` within ``chord_error``.

    Parameters
    ----------
    piece : Piece
    chord_error : float
        Largest distance allowed between the piece and its sampled polyline.

    Returns
    -------
    int
        1 for a line.

    Examples
    --------
    >>> arc = Piece("quadratic", np.array([[0., 0.], [1., 1.], [2., 0.]]))
    >>> steps_for(arc, 0.01)
    8
    """
    if piece.kind == "line":
        return 1
    pts = piece.points
    n = math.ceil(math.sqrt(quad_chord_error(pts[0], pts[1], pts[2], 1) / chord_error))
    n = max(2, n)
    return n + (n % 2)


def sample_path(pieces: tuple[Piece, ...], chord_error: float) -> Coords:
    """Return points along the path, within ``chord_error`` of it, without repeats.

    Parameters
    ----------
    pieces : tuple of Piece
    chord_error : float

    Returns
    -------
    (k, 2) ndarray of float

    Examples
    --------
    >>> sample_path((Piece("line", np.array([[0., 0.], [1., 0.]])),), 0.1).tolist()
    [[0.0, 0.0], [1.0, 0.0]]
    """
    # Every piece at once, with the arithmetic of steps_for and quad_points element by
    # element (the points are those of sampling each piece alone), in two compiled
    # calls; a line's sample is its own end point.
    line = np.fromiter((p.kind == "line" for p in pieces), dtype=bool, count=len(pieces))
    points = np.concatenate([p.points for p in pieces])
    quads, steps, first, _ = pieces_as_quadratics(points, line, chord_error, midpoint=False)
    return sample_quadratics(quads, line, steps, first)
