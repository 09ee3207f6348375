"""A segment that meets nothing but its own ends' edges takes its face from an end vertex.

The visibility kernel's walk ended every segment that crossed no edge with an inside
test at its midpoint (a ray cast through the grid).  When every edge the walk meets
keeps farther than the tolerance from the segment, but for the two edges at an end's
own ring vertex (their other ends off the line), the open segment lies in one face, and
the wedge at that vertex says which: no ray cast (issue 9).  The verdicts must stay the
inside test's, so they are checked against the vectorised numpy reference on lattice
floors and slanted polygons, with segments leaving every vertex a fraction of a
tolerance to many tolerances either side of its own edges, shorter and longer than
them, in both directions, and between vertices and free points.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.visibility import ObstacleSet, obstacle_edges
from tests.property.test_graph_cull import lattice_floors, polygons_in_a_row

#: Offsets of a segment's far end from a vertex's own edge line, in tolerances.
_OFF = (-12.0, -3.0, -1.5, -0.7, -0.3, 0.0, 0.3, 0.7, 1.5, 3.0, 12.0)
#: Lengths, as fractions of that edge.
_LEN = (0.05, 0.5, 0.98, 1.02, 2.0, 6.0)


def _grazing(obstacles, tol, rng):
    """Segments from ring vertices nearly along their own edges (and some at random)."""
    edges = obstacle_edges(obstacles, tolerance=tol)
    starts, ends = [], []
    for a, b in ((edges.a, edges.b), (edges.a, edges.prev)):
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        unit = d / length[:, None]
        normal = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
        for off in _OFF:
            for f in _LEN:
                starts.append(a)
                ends.append(a + f * d + off * tol * normal)
    u, v = np.concatenate(starts), np.concatenate(ends)
    k = rng.integers(0, len(edges.a), 200)
    turn = rng.uniform(0, 2 * np.pi, 200)
    far = rng.uniform(0.1, 20.0, 200)
    u = np.concatenate([u, edges.a[k]])
    v = np.concatenate([v, edges.a[k] + far[:, None] * np.stack([np.cos(turn), np.sin(turn)], 1)])
    return u, v


def _check(obstacles, tol, extra, seed):
    rng = np.random.default_rng(seed)
    u, v = _grazing(obstacles, tol, rng)
    edges = obstacle_edges(obstacles, tolerance=tol)
    pts = np.concatenate([edges.a, extra])
    i, j = rng.integers(0, len(pts), 400), rng.integers(0, len(pts), 400)
    u, v = np.concatenate([u, v, pts[i]]), np.concatenate([v, u, pts[j]])
    keep = np.hypot(*(u - v).T) > 4 * tol
    u, v = u[keep], v[keep]
    box = np.concatenate([u, v])
    lo, hi = box.min(axis=0) - 1.0, box.max(axis=0) + 1.0
    s = ObstacleSet(obstacles, tol, (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])))
    got, want = s.blocked(u, v), s.blocked_numpy(u, v)
    bad = np.flatnonzero(got != want)
    assert not len(bad), [(u[k].tolist(), v[k].tolist(), bool(want[k])) for k in bad[:5]]
    return want


@settings(max_examples=60, deadline=None)
@given(lattice_floors(), st.integers(0, 10_000))
def test_faces_at_vertices_agree_with_the_inside_test_on_lattice_floors(floor, seed):
    obstacles, tol, extra = floor
    if obstacles:
        _check(obstacles, tol, extra, seed)


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 9), st.floats(0.0, 6.3), st.integers(0, 10_000))
def test_faces_at_vertices_agree_with_the_inside_test_round_slanted_polygons(k, turn, seed):
    obstacles, extra = polygons_in_a_row(k, turn, seed)
    want = _check(obstacles, 1e-9 * 60, extra, seed)
    # Both verdicts occur: segments into the material from its own corners, and out.
    assert want.any() and not want.all()
