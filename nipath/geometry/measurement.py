"""Measurements: vectorised distances and lengths between points and segments."""

from __future__ import annotations

import numpy as np

from nipath._types import FloatArray

__all__ = ["cross", "point_segment_distance", "segment_distance"]


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Return the z-component of the cross product of 2-D vectors ``a`` and ``b``.

    Parameters
    ----------
    a, b : (..., 2) array_like of float

    Returns
    -------
    (...) ndarray of float

    Examples
    --------
    >>> float(cross(np.array([1.0, 0.0]), np.array([0.0, 1.0])))
    1.0
    """
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Return the distance from points ``p`` to segments ``a``-``b`` (broadcast).

    Parameters
    ----------
    p, a, b : (..., 2) array_like of float

    Returns
    -------
    (...) ndarray of float

    Examples
    --------
    >>> float(point_segment_distance(np.array([0.0, 1.0]), np.array([-1.0, 0.0]),
    ...                              np.array([1.0, 0.0])))
    1.0
    """
    d = b - a
    dd = np.einsum("...i,...i->...", d, d)
    t = np.einsum("...i,...i->...", p - a, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[..., None] * d
    return np.hypot(p[..., 0] - q[..., 0], p[..., 1] - q[..., 1])  # type: ignore[no-any-return]


def segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray) -> FloatArray:
    """Return the distance between closed segments ``p0-p1`` and ``q0-q1`` (broadcast).

    Parameters
    ----------
    p0, p1, q0, q1 : (..., 2) array_like of float

    Returns
    -------
    (...) ndarray of float
        0 where the segments meet.

    Notes
    -----
    Two segments that do not meet are closest at an endpoint of one of them, so the
    distance is the smallest of four point-segment distances; a proper crossing is
    detected with orientation signs.

    Examples
    --------
    >>> z = np.array
    >>> float(segment_distance(z([0.0, 0.0]), z([2.0, 2.0]), z([0.0, 2.0]), z([2.0, 0.0])))
    0.0
    >>> float(segment_distance(z([0.0, 0.0]), z([1.0, 0.0]), z([0.0, 3.0]), z([1.0, 3.0])))
    3.0
    """
    d = np.minimum(
        np.minimum(point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1)),
        np.minimum(point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)),
    )
    dp = p1 - p0
    dq = q1 - q0
    o1 = cross(dp, q0 - p0)
    o2 = cross(dp, q1 - p0)
    o3 = cross(dq, p0 - q0)
    o4 = cross(dq, p1 - q0)
    # Signs, not products: two orientations near 1e160 each overflow when multiplied.
    crossing = (np.sign(o1) * np.sign(o2) < 0) & (np.sign(o3) * np.sign(o4) < 0)
    return np.where(crossing, 0.0, d)
