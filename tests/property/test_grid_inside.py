"""The grid's compiled inside test gives the GEOS region's verdicts.

``ObstacleSet.inside`` asks the edge grid (an even-odd ray cast through its cells, after
a tolerance test against the edges of the point's own cell) instead of preparing a GEOS
polygon for every corridor (issue 9).  Points outside the grid's extent ask the region.
The verdicts are checked against :meth:`Region.strictly_contains` on lattice floors,
holes and concave merges among them, and slanted polygons, at ring vertices, at points
a fraction of a tolerance to many tolerances either side of every edge, at lattice
points on the edges' lines, and at points outside a grid drawn smaller than the floor.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.geometry.constructive import Region
from nipath.visibility import ObstacleSet, obstacle_edges
from tests.property.test_graph_cull import lattice_floors, polygons_in_a_row

#: Offsets from an edge's line, in tolerances.
_OFF = (-40.0, -3.0, -1.01, -0.99, -0.5, 0.0, 0.5, 0.99, 1.01, 3.0, 40.0)


def _probes(obstacles, tol, extra, rng):
    edges = obstacle_edges(obstacles, tolerance=tol)
    d = edges.b - edges.a
    unit = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    normal = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    pts = [edges.a, extra]
    for f in (0.0, 0.3, 0.5):
        for off in _OFF:
            pts.append(edges.a + f * d + off * tol * normal)
    lo, hi = edges.a.min(axis=0) - 2.0, edges.a.max(axis=0) + 2.0
    pts.append(rng.uniform(lo, hi, (300, 2)))
    return np.concatenate(pts)


def _check(obstacles, tol, extra, seed, shrink):
    rng = np.random.default_rng(seed)
    pts = _probes(obstacles, tol, extra, rng)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    # A grid over only part of the floor (as a corridor's set is drawn over the nodes'
    # box): the points beyond it take the region's test.
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * shrink
    a, b = mid - half, mid + half
    s = ObstacleSet(obstacles, tol, (float(a[0]), float(a[1]), float(b[0]), float(b[1])))
    got = s.inside(pts)
    want = Region(obstacles).strictly_contains(pts, tolerance=tol)
    bad = np.flatnonzero(got != want)
    assert not len(bad), [(pts[k].tolist(), bool(want[k])) for k in bad[:5]]
    return want


@settings(max_examples=60, deadline=None)
@given(lattice_floors(), st.integers(0, 10_000), st.sampled_from([1.0, 1.5, 0.6]))
def test_grid_inside_agrees_with_the_region_on_lattice_floors(floor, seed, shrink):
    obstacles, tol, extra = floor
    if obstacles:
        _check(obstacles, tol, extra, seed, shrink)


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 9), st.floats(0.0, 6.3), st.integers(0, 10_000))
def test_grid_inside_agrees_with_the_region_round_slanted_polygons(k, turn, seed):
    obstacles, extra = polygons_in_a_row(k, turn, seed)
    want = _check(obstacles, 1e-9 * 60, extra, seed, 1.0)
    # Both verdicts occur.
    assert want.any() and not want.all()


def test_no_obstacles_contain_nothing():
    s = ObstacleSet((), 1e-9)
    assert s.inside(np.array([[0.0, 0.0], [1.0, 2.0]])).tolist() == [False, False]
