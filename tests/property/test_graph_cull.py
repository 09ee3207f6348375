"""The visibility kernel's occlusion cull (issue 9) skips only pairs the exact test blocks.

``EdgeGrid.cross_edges(..., cull=True)`` floods grid cells round each source and skips
the partners that nearer obstacle edges certainly hide; ``cull=False`` tries every pair.
Both must return exactly the same pairs in the same order, on random convex floors and
on lattice floors full of collinear corners, grazing lines and merged concave shapes.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.geometry import merge_obstacles
from nipath.io import load_problem
from nipath.scenarios import random_pairs
from nipath.visibility import ObstacleSet, obstacle_edges


def _both(obstacles, tol, u, up, un, v, vp, vn, extent):
    grid = ObstacleSet(obstacles, tol, extent)._grid
    assert grid is not None
    got = grid.cross_edges(u, up, un, v, vp, vn, cull=True)
    want = grid.cross_edges(u, up, un, v, vp, vn, cull=False)
    return got, want


def _check(obstacles, tol, extra, extent=None):
    """Corner pairs, extra points to corners, and extra points to every point."""
    edges = obstacle_edges(obstacles, tolerance=tol)
    corner = np.flatnonzero(edges.convex)
    cv, cp, cq = edges.a[corner], edges.prev[corner], edges.b[corner]
    pts = np.concatenate([cv, extra])
    if extent is None:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        extent = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    nan = np.full_like(extra, np.nan)
    allp, allq = np.concatenate([cp, nan]), np.concatenate([cq, nan])
    for u, up, un, v, vp, vn in (
        (cv, cp, cq, cv, cp, cq),
        (extra, nan, nan, cv, cp, cq),
        (pts, allp, allq, pts, allp, allq),
        (cv, cp, cq, pts, allp, allq),
    ):
        (gi, gj), (wi, wj) = _both(obstacles, tol, u, up, un, v, vp, vn, extent)
        assert np.array_equal(gi, wi)
        assert np.array_equal(gj, wj)


@settings(max_examples=40, deadline=None)
@given(st.integers(8, 60), st.integers(0, 10_000))
def test_cull_matches_every_pair_on_random_convex_floors(n, seed):
    p = load_problem(random_pairs(n, max(n // 2, 1), seed=seed, robot_radius=0.0).request)
    ends = np.array([r.source for r in p.robots] + [r.destination for r in p.robots], float)
    _check(p.merged, p.tolerance.linear, ends)


@st.composite
def lattice_floors(draw):
    """Axis-aligned boxes and triangles on an integer lattice: shared lines, corners in a
    row, touching pieces merged into concave shapes (and rings round holes)."""
    shapes = []
    for _ in range(draw(st.integers(1, 14))):
        x, y = draw(st.integers(0, 18)), draw(st.integers(0, 18))
        w, h = draw(st.integers(1, 4)), draw(st.integers(1, 4))
        kind = draw(st.sampled_from(["box", "box", "tri", "diamond"]))
        if kind == "box":
            shapes.append([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
        elif kind == "tri":
            shapes.append([[x, y], [x + w, y], [x, y + h]])
        else:
            shapes.append([[x + w, y], [x + 2 * w, y + h], [x + w, y + 2 * h], [x, y + h]])
    scale = draw(st.sampled_from([1.0, 10.0, 0.37]))
    polys = [np.array(s, float) * scale for s in shapes]
    obstacles = merge_obstacles(polys, tolerance=1e-9 * 25 * scale)
    # Lattice points (many exactly on the lines of edges and through corners), plus a
    # few anywhere, some outside the corners' box (as lanes corners can be).
    k = draw(st.integers(1, 12))
    lat = [[draw(st.integers(-2, 24)), draw(st.integers(-2, 24))] for _ in range(k)]
    off = [[draw(st.floats(-3, 27)), draw(st.floats(-3, 27))] for _ in range(3)]
    extra = np.array(lat + off, float) * scale
    return obstacles, 1e-9 * 25 * scale, extra


@settings(max_examples=60, deadline=None)
@given(lattice_floors())
def test_cull_matches_every_pair_with_collinear_and_grazing_lines(floor):
    obstacles, tol, extra = floor
    if not obstacles:
        return
    _check(obstacles, tol, extra)
    # A grid that does not cover every point: points outside are tested without the
    # cull, sources outside take the plain loop.
    edges = obstacle_edges(obstacles, tolerance=tol)
    lo, hi = edges.a.min(axis=0), edges.a.max(axis=0)
    mid = (lo + hi) / 2
    _check(obstacles, tol, extra, (float(lo[0]), float(lo[1]), float(mid[0]), float(mid[1])))


@settings(max_examples=20, deadline=None)
@given(st.integers(3, 9), st.floats(0.0, 2 * math.pi), st.integers(0, 1000))
def test_cull_matches_every_pair_round_regular_polygons(k, turn, seed):
    """Regular polygons in a row: corners seen exactly edge-on, tangents grazing
    the next polygon's corners."""
    obstacles, extra = polygons_in_a_row(k, turn, seed)
    _check(obstacles, 1e-9 * 60, extra)


def polygons_in_a_row(k, turn, seed):
    """Six regular k-gons turned by ``turn``, zigzagging in a row, and 8 free points."""
    rng = np.random.default_rng(seed)
    polys = []
    for c in range(6):
        a = turn + 2 * math.pi * np.arange(k) / k
        centre = np.array([10.0 * c, 10.0 * (c % 2)])
        polys.append(centre + 3.0 * np.stack([np.cos(a), np.sin(a)], axis=1))
    obstacles = merge_obstacles(polys, tolerance=1e-9 * 60)
    return obstacles, rng.uniform((-5.0, -5.0), (55.0, 15.0), (8, 2))


def test_cull_floods_a_single_column_of_cells():
    # A grid one flood cell wide: the cell above the source is c + 1, which the flood
    # once took for the (missing) cell to the right and never entered.
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    obstacles = merge_obstacles([sq], tolerance=2.5e-8)
    edges = obstacle_edges(obstacles, tolerance=2.5e-8)
    corner = np.flatnonzero(edges.convex)
    cv, cp, cq = edges.a[corner], edges.prev[corner], edges.b[corner]
    source = np.array([[0.0, -1.0]])
    nan = np.full_like(source, np.nan)
    (gi, gj), (wi, wj) = _both(
        obstacles, 2.5e-8, source, nan, nan, cv, cp, cq, (0.0, -1.0, 1.0, 1.0)
    )
    assert len(wi) == 3
    assert np.array_equal(gi, wi)
    assert np.array_equal(gj, wj)
