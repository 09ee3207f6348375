"""Predicates: orientation and point-in-polygon tests, vectorised and tolerance-aware."""

from __future__ import annotations

import numpy as np

from nipath._types import BoolArray, FloatArray
from nipath.geometry.measurement import point_segment_distance

__all__ = ["points_strictly_inside"]


def points_strictly_inside(
    points: FloatArray, edge_a: FloatArray, edge_b: FloatArray, *, tolerance: float
) -> BoolArray:
    """Return which points lie inside the region bounded by the given edges.

    Parameters
    ----------
    points : (n, 2) ndarray of float
    edge_a, edge_b : (m, 2) ndarray of float
        Directed edges of all the closed rings of one region (outer rings and holes).
    tolerance : float
        A point within this distance of an edge counts as on the boundary, not inside.

    Returns
    -------
    (n,) ndarray of bool

    Notes
    -----
    Crossing-number (even-odd) rule over a horizontal ray, O(n m).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> points_strictly_inside(np.array([[.5, .5], [1., .5], [2., .5]]), sq,
    ...                        np.roll(sq, -1, axis=0), tolerance=1e-9).tolist()
    [True, False, False]
    """
    p = points[:, None, :]
    a = edge_a[None, :, :]
    b = edge_b[None, :, :]
    straddle = (a[..., 1] > p[..., 1]) != (b[..., 1] > p[..., 1])
    dy = b[..., 1] - a[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[..., 0] + (p[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0]) / dy
    hits = straddle & (p[..., 0] < x_at)
    odd = (np.count_nonzero(hits, axis=1) % 2) == 1
    near = np.min(point_segment_distance(p, a, b), axis=1) <= tolerance
    return odd & ~near  # type: ignore[no-any-return]
