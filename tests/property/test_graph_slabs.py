"""The slab shortcut of the visibility kernel (issue 9) only ever says "visible" rightly.

Where many vertices share abscissae (racks in rows), ``EdgeGrid`` also cuts the plane
into vertical and horizontal slabs at the vertices, and a segment that stays in free
trapezoids (or runs along an edge) in every slab it crosses is visible without walking
the grid.  Every other segment is left to the walk.  So the verdicts must be exactly the
walk's, and the shortcut must never call a blocked segment visible: both are checked
against the grid alone and the vectorised numpy reference, on lattice floors full of
shared lines, corners in a row and merged concave shapes, and on slanted polygons.
"""

import math
from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath import kernels
from nipath.io import load_problem
from nipath.scenarios import aisles
from nipath.visibility import ObstacleSet, build_visibility_graph, obstacle_edges
from tests.property.test_graph_cull import lattice_floors, polygons_in_a_row

_NO_SLABS = (np.zeros(0), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)) * 2


def _every_segment():  # type: ignore[no-untyped-def]
    """Grids made under this try the slabs for every segment, however short."""
    return mock.patch.object(kernels, "_SLAB_MIN_CELLS", 0.0)


def _sets(obstacles, tol, pts):
    """The same obstacles with slabs forced on (every map, every segment), and with none.

    Forced for every segment: by default only those crossing many grid cells try the
    slabs, and the small floors here have few such pairs.
    """
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    with mock.patch.object(kernels, "_SLAB_SHARE", 1.0), _every_segment():
        slabbed = ObstacleSet(obstacles, tol, extent)
        assert slabbed._grid is not None  # built (and cached) here, with the patch
    plain = ObstacleSet(obstacles, tol, extent)
    plain._grid._slabs = _NO_SLABS
    return slabbed, plain


def _pairs(obstacles, tol, extra, seed):
    edges = obstacle_edges(obstacles, tolerance=tol)
    pts = np.concatenate([edges.a, extra])
    rng = np.random.default_rng(seed)
    i, j = rng.integers(0, len(pts), 600), rng.integers(0, len(pts), 600)
    # Every pair of a few points too: rows and columns of corners, exactly.
    few = min(len(pts), 24)
    gi, gj = np.meshgrid(np.arange(few), np.arange(few))
    i, j = np.concatenate([i, gi.ravel()]), np.concatenate([j, gj.ravel()])
    keep = np.hypot(*(pts[i] - pts[j]).T) > 1e-6
    return pts, pts[i[keep]], pts[j[keep]]


def _check(obstacles, tol, extra, seed):
    pts, u, v = _pairs(obstacles, tol, extra, seed)
    slabbed, plain = _sets(obstacles, tol, pts)
    assert slabbed._grid is not None and len(slabbed._grid._slabs[0]) > 0
    want = plain.blocked(u, v)
    assert (slabbed.blocked(u, v) == want).all()
    assert (want == plain.blocked_numpy(u, v)).all()
    # The shortcut alone: whatever it calls clear is visible.
    g = slabbed._grid
    clear = np.array(
        [
            kernels._slab_clear(
                a[0], a[1], b[0], b[1], g._ax, g._ay, g._bx, g._by, g._slabs, tol, math.inf, False
            )
            for a, b in zip(u, v, strict=True)
        ]
    )
    assert not (clear & want).any()
    # With stop flags (the lanes graph): the same pairs, with slabs and without.
    edges = obstacle_edges(obstacles, tolerance=tol)
    corner = np.flatnonzero(edges.convex)
    cv, cp, cq = edges.a[corner], edges.prev[corner], edges.b[corner]
    nan = np.full_like(extra, np.nan)
    for src, sp, sn in ((cv, cp, cq), (extra, nan, nan)):
        got = slabbed.cross_edges(src, sp, sn, cv, cp, cq, stop=edges.convex)
        ref = plain.cross_edges(src, sp, sn, cv, cp, cq, stop=edges.convex)
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    return clear


@settings(max_examples=80, deadline=None)
@given(lattice_floors(), st.integers(0, 10_000))
def test_slabs_agree_with_the_walk_on_lattice_floors(floor, seed):
    obstacles, tol, extra = floor
    if not obstacles:
        return
    _check(obstacles, tol, extra, seed)


@settings(max_examples=30, deadline=None)
@given(st.integers(3, 9), st.floats(0.0, 2 * math.pi), st.integers(0, 1000))
def test_slabs_agree_with_the_walk_round_slanted_polygons(k, turn, seed):
    obstacles, extra = polygons_in_a_row(k, turn, seed)
    _check(obstacles, 1e-9 * 60, extra, seed)


def test_the_shortcut_clears_sight_lines_down_aisles():
    # Not vacuous: on an aisles floor most visible pairs (rows and columns of corners,
    # diagonals across the cross-aisles) are cleared by the slabs alone.
    p = load_problem(aisles(40, 10, seed=3).request)
    edges = obstacle_edges(p.merged, tolerance=p.tolerance.linear)
    corners = edges.a[edges.convex]
    clear = _check(p.merged, p.tolerance.linear, corners[:40], 0)
    assert clear.sum() > 100


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 1000), st.booleans())
def test_the_graphs_are_the_same_with_and_without_slabs(seed, through_nodes):
    # Both strategies' graphs: every visible pair (thesis), or none through a corner
    # (lanes: stop flags).
    p = load_problem(aisles(24, 12, seed=seed, robot_radius=0.25).request)
    src = np.array([r.source for r in p.robots], float)
    dst = np.array([r.destination for r in p.robots], float)

    def graph():
        return build_visibility_graph(
            p.merged,
            src,
            dst,
            bounds=p.inner_bounds,
            tolerance=p.tolerance,
            through_nodes=through_nodes,
        )

    with _every_segment():
        with_slabs = graph()
    with mock.patch.object(kernels, "_build_slabs", lambda *a: _NO_SLABS):
        without = graph()
    assert np.array_equal(with_slabs.edges, without.edges)
    assert np.array_equal(with_slabs.weights, without.weights)
