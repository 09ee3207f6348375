"""Quadratic Bezier arcs: evaluation, splitting, curvature, length and sampling bounds.

A quadratic arc is given by its three control points ``p0, p1, p2``.  These functions
are the single definition of the arc's geometry that the planner, the verifier and the
output writer share.
"""

from __future__ import annotations

import math

import numpy as np

from nipath._types import FloatArray

__all__ = [
    "quad_chord_error",
    "quad_depth",
    "quad_length",
    "quad_min_radii",
    "quad_min_radius",
    "quad_points",
]


def quad_points(p0: FloatArray, p1: FloatArray, p2: FloatArray, t: FloatArray) -> FloatArray:
    """Return the points of the arc at parameters ``t``.

    Parameters
    ----------
    p0, p1, p2 : (2,) array_like of float
        Control points.
    t : (n,) array_like of float
        Parameters in ``[0, 1]``.

    Returns
    -------
    (n, 2) ndarray of float

    Examples
    --------
    >>> quad_points(np.array([0., 0.]), np.array([1., 1.]), np.array([2., 0.]),
    ...             np.array([0.5])).tolist()
    [[1.0, 0.5]]
    """
    t = np.asarray(t, dtype=float)[:, None]
    s = 1.0 - t
    return s * s * p0 + 2.0 * s * t * p1 + t * t * p2  # type: ignore[no-any-return]


def quad_chord_error(p0: FloatArray, p1: FloatArray, p2: FloatArray, n: int) -> float:
    """Return the bound on the chord error of the arc sampled in ``n`` equal steps.

    Parameters
    ----------
    p0, p1, p2 : (2,) array_like of float
    n : int
        Number of equal parameter steps (at least 1).

    Returns
    -------
    float
        ``|p0 - 2 p1 + p2| / (4 n^2)``: every point of the arc lies within this
        distance of the polyline through the ``n + 1`` samples.

    Examples
    --------
    >>> quad_chord_error(np.array([0., 0.]), np.array([1., 1.]), np.array([2., 0.]), 1)
    0.5
    """
    return float(np.hypot(*(p0 - 2.0 * p1 + p2))) / (4.0 * n * n)


def quad_min_radius(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> float:
    """Return the smallest radius of curvature of the arc (``inf`` for a straight one).

    Parameters
    ----------
    p0, p1, p2 : (2,) array_like of float

    Returns
    -------
    float

    Notes
    -----
    With ``a = p1 - p0``, ``b = p2 - p1`` the derivative is ``2 w(t)``,
    ``w(t) = a + t (b - a)``, and ``B' x B''`` is the constant ``4 a x b``; so the radius
    is ``2 |w(t)|^3 / |a x b|``, smallest where ``|w|`` is, which is found in closed form.

    Examples
    --------
    A symmetric corner with legs ``L = 1`` and a right-angle turn has
    ``rho_min = L cos^2(45 deg) / sin(45 deg)``:

    >>> round(quad_min_radius(np.array([-1., 0.]), np.array([0., 0.]), np.array([0., 1.])), 6)
    0.707107
    """
    a = p1 - p0
    b = p2 - p1
    axb = abs(float(a[0] * b[1] - a[1] * b[0]))
    if axb == 0.0:
        return math.inf
    c = b - a
    cc = float(c @ c)
    t = 0.0 if cc == 0.0 else min(1.0, max(0.0, -float(a @ c) / cc))
    w = a + t * c
    return 2.0 * float(np.hypot(w[0], w[1])) ** 3 / axb


def quad_min_radii(ctrl: FloatArray) -> list[float]:
    """Return :func:`quad_min_radius` of many arcs at once, to the bit.

    Parameters
    ----------
    ctrl : (k, 3, 2) array_like of float
        Control points of ``k`` arcs.

    Returns
    -------
    list of float

    Notes
    -----
    The same operations as :func:`quad_min_radius`, element by element: its dot
    products of 2-vectors are taken by stacked ``matmul``, which calls the same BLAS
    dot per arc (a fused multiply-add on most machines, so plain float arithmetic
    would not give the same bits), and its cube is Python's, not numpy's (whose SIMD
    ``power`` rounds differently).  A path's arcs cost one call, not one per arc.

    Examples
    --------
    >>> arcs = np.array([[[-1., 0.], [0., 0.], [0., 1.]], [[0., 0.], [1., 0.], [2., 0.]]])
    >>> [round(r, 6) for r in quad_min_radii(arcs)]
    [0.707107, inf]
    """
    ctrl = np.ascontiguousarray(ctrl, dtype=float).reshape(-1, 3, 2)
    a = ctrl[:, 1] - ctrl[:, 0]
    b = ctrl[:, 2] - ctrl[:, 1]
    axb = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).tolist()
    c = b - a
    cc = np.matmul(c[:, None, :], c[:, :, None])[:, 0, 0].tolist()
    ac = np.matmul(a[:, None, :], c[:, :, None])[:, 0, 0].tolist()
    # The clamped parameter of least speed, as quad_min_radius takes it.
    t = [0.0 if q == 0.0 else min(1.0, max(0.0, -d / q)) for q, d in zip(cc, ac, strict=True)]
    w = a + np.array(t)[:, None] * c
    speed = np.hypot(w[:, 0], w[:, 1]).tolist()
    return [math.inf if s == 0.0 else 2.0 * h**3 / s for h, s in zip(speed, axb, strict=True)]


def quad_length(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> float:
    """Return the arc length of the arc.

    Parameters
    ----------
    p0, p1, p2 : (2,) array_like of float

    Returns
    -------
    float

    Notes
    -----
    ``B'(t) = 2 (a + t c)`` with ``a = p1 - p0``, ``c = p2 - 2 p1 + p0``.  Writing
    ``|a + t c| = |c| sqrt(s^2 + h^2)`` with ``s = t + a.c / |c|^2`` and
    ``h = |a x c| / |c|^2`` gives the closed form
    ``|c| [s sqrt(s^2 + h^2) + h^2 asinh(s / h)]`` between the ends, which stays
    accurate for flat and for cusp-like arcs alike.

    Examples
    --------
    >>> quad_length(np.array([0., 0.]), np.array([1., 0.]), np.array([2., 0.]))
    2.0
    >>> round(quad_length(np.array([0., 0.]), np.array([1., 1.]), np.array([2., 0.])), 9)
    2.295587149
    """
    a = p1 - p0
    c = p2 - 2.0 * p1 + p0
    cc = float(c @ c)
    if cc == 0.0:
        return 2.0 * float(np.hypot(a[0], a[1]))
    h = abs(float(a[0] * c[1] - a[1] * c[0])) / cc
    s0 = float(a @ c) / cc
    s1 = s0 + 1.0

    def prim(s: float) -> float:
        r = math.hypot(s, h)
        return s * r + (h * h * math.asinh(s / h) if h > 0 else 0.0)

    return math.sqrt(cc) * (prim(s1) - prim(s0))


def quad_depth(ctrl: FloatArray, normals: FloatArray, offsets: FloatArray) -> FloatArray:
    """Return exactly how deep each arc reaches into a convex region of half-planes.

    Parameters
    ----------
    ctrl : (k, 3, 2) ndarray of float
        Control points of ``k`` quadratic arcs.
    normals : (k, h, 2) ndarray of float
        Unit normals of ``h`` half-planes per arc, pointing into the region.
    offsets : (k, h) ndarray of float
        The region of arc ``i`` is ``{x : normals[i, j] . x >= offsets[i, j] for all j}``.

    Returns
    -------
    (k,) ndarray of float
        ``max_t min_j (normals[i, j] . B_i(t) - offsets[i, j])``: positive when the arc
        enters the region, and then a lower bound of how far; when negative, the arc
        keeps at least that distance from the region.

    Notes
    -----
    Each signed distance is a quadratic in ``t``, so the maximum of their minimum lies
    at ``t = 0`` or ``1``, at a stationary point of one of them, or where two cross:
    all those candidates are evaluated, and nothing is sampled.

    Examples
    --------
    >>> arc = np.array([[[-1., 0.], [0., 1.], [1., 0.]]])      # apex (0, 0.5)
    >>> up = np.array([[[0., 1.]]])                             # the region y >= 0.25
    >>> quad_depth(arc, up, np.array([[0.25]])).tolist()
    [0.25]
    """
    p0, p1, p2 = ctrl[:, 0, None, :], ctrl[:, 1, None, :], ctrl[:, 2, None, :]
    c0 = np.einsum("khd,kxd->kh", normals, p0) - offsets
    c1 = 2.0 * np.einsum("khd,kxd->kh", normals, p1 - p0)
    c2 = np.einsum("khd,kxd->kh", normals, p0 - 2.0 * p1 + p2)
    cands = [np.zeros_like(c0[:, :1]), np.ones_like(c0[:, :1])]
    with np.errstate(divide="ignore", invalid="ignore"):
        cands.append(-c1 / (2.0 * c2))
        h = c0.shape[1]
        for i in range(h):
            for j in range(i + 1, h):
                a, b, c = c2[:, i] - c2[:, j], c1[:, i] - c1[:, j], c0[:, i] - c0[:, j]
                disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
                # The stable pair of roots: q / a and c / q, the latter finite when a -> 0.
                q = -0.5 * (b + np.where(b >= 0, disc, -disc))
                cands += [(q / a)[:, None], (c / q)[:, None]]
    t = np.clip(np.nan_to_num(np.concatenate(cands, axis=1), nan=0.0), 0.0, 1.0)
    # values[k, candidate, half-plane]
    values = c0[:, None, :] + t[:, :, None] * (c1[:, None, :] + t[:, :, None] * c2[:, None, :])
    return values.min(axis=2).max(axis=1)  # type: ignore[no-any-return]
