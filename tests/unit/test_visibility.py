import itertools

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon

from nipath.geometry import Tolerance, merge_obstacles
from nipath.problem import make_problem
from nipath.search import shortest_path
from nipath.visibility import build_visibility_graph
from tests.scenes import convex_scenes


def graph_for(obstacles, pairs, bounds=None, scale=100.0):
    merged = merge_obstacles([np.array(o, float) for o in obstacles], tolerance=1e-9 * scale)
    s = np.array([p[0] for p in pairs], float)
    d = np.array([p[1] for p in pairs], float)
    return build_visibility_graph(merged, s, d, bounds=bounds, tolerance=Tolerance(scale))


def path_length(g, robot=0):
    nodes = shortest_path(
        g,
        g.source_node(robot),
        g.destination_node(robot),
        usable=(g.owner == -1) | (g.owner == robot),
    )
    if nodes is None:
        return None, None
    pts = g.coords[nodes]
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T))), pts


def test_around_one_square():
    g = graph_for([[[4, -1], [6, -1], [6, 1], [4, 1]]], [((0, 0), (10, 0))])
    length, pts = path_length(g)
    assert length == pytest.approx(2 * np.hypot(4, 1) + 2)
    assert len(pts) == 4


def test_around_two_squares():
    sq1 = [[2, -2], [4, -2], [4, 2], [2, 2]]
    sq2 = [[6, -1], [8, -1], [8, 3], [6, 3]]
    g = graph_for([sq1, sq2], [((0, 0), (10, 0))])
    length, _pts = path_length(g)
    # below both, cutting from sq1's corner straight to sq2's far corner:
    # (0,0)-(2,-2)-(4,-2)-(8,-1)-(10,0)
    want = np.hypot(2, 2) + 2 + np.hypot(4, 1) + np.hypot(2, 1)
    assert length == pytest.approx(want)


def test_straight_line_when_clear():
    g = graph_for([[[4, 5], [6, 5], [5, 7]]], [((0, 0), (10, 0))])
    length, pts = path_length(g)
    assert length == pytest.approx(10.0)
    assert len(pts) == 2


def test_segment_along_a_side_and_through_collinear_vertices():
    # three squares in a row share the line y = 2 along their tops; a robot running
    # exactly along it must be allowed to pass along the sides and through the corners
    squares = [[[x, 0], [x + 2, 0], [x + 2, 2], [x, 2]] for x in (0, 4, 8)]
    g = graph_for(squares, [((-2, 2), (12, 2))])
    length, _pts = path_length(g)
    assert length == pytest.approx(14.0)


def test_segment_through_a_vertex_into_the_interior_is_blocked():
    # the diagonal from (-1,-1) through the square's corner (0,0) enters the square
    g = graph_for([[[0, 0], [2, 0], [2, 2], [0, 2]]], [((-1, -1), (3, 3))])
    length, _ = path_length(g)
    assert length > np.hypot(4, 4) + 1e-9


def test_endpoint_on_the_boundary():
    g = graph_for([[[0, 0], [2, 0], [2, 2], [0, 2]]], [((1, 0), (1, 2))])
    length, _pts = path_length(g)
    assert length == pytest.approx(4.0)  # along the bottom, up a side, along the top


def test_concave_obstacle_pocket():
    # a U-shaped obstacle: from inside the pocket the robot leaves by its mouth,
    # over an arm's top and down its outer side: (3,4)-(4,6)-(6,6)-(6,0)-(3,-2)
    u = [[0, 0], [6, 0], [6, 6], [4, 6], [4, 2], [2, 2], [2, 6], [0, 6]]
    g = graph_for([u], [((3, 4), (3, -2))])
    length, pts = path_length(g)
    assert length == pytest.approx(np.hypot(1, 2) + 2 + 6 + np.hypot(3, 2))
    poly = Polygon(u)
    assert all(
        not LineString([a, b]).relate_pattern(poly, "T********")
        for a, b in itertools.pairwise(pts.tolist())
    )


def test_merged_touching_obstacles_block_the_seam():
    a = [[0, 0], [2, 0], [2, 2], [0, 2]]
    b = [[2, 0], [4, 0], [4, 2], [2, 2]]
    g = graph_for([a, b], [((2, -1), (2, 3))])
    length, _pts = path_length(g)
    assert length == pytest.approx(2 * np.hypot(2, 1) + 2)  # around, not along the seam


@settings(max_examples=25)
@given(convex_scenes(max_robots=1))
def test_shortest_length_equals_brute_force(body):
    from tests.scenes import brute_force_length

    g = graph_for(
        body["map"]["obstacles"],
        [(r["source"], r["destination"]) for r in body["robots"]],
        bounds=tuple(body["map"]["bounds"]),
    )
    length, _ = path_length(g)
    want = brute_force_length(body, 0)
    if want is None:
        assert length is None
    else:
        assert length == pytest.approx(want, rel=1e-9, abs=1e-9)


@settings(max_examples=25)
@given(convex_scenes(max_robots=2))
def test_every_edge_avoids_every_interior(body):
    g = graph_for(
        body["map"]["obstacles"], [(r["source"], r["destination"]) for r in body["robots"]]
    )
    union = shapely.unary_union([Polygon(o) for o in body["map"]["obstacles"]])
    if union.is_empty:
        return
    core = union.buffer(-1e-6)
    lines = shapely.linestrings(np.stack([g.coords[g.edges[:, 0]], g.coords[g.edges[:, 1]]], 1))
    assert not shapely.intersects(lines, core).any()


@settings(max_examples=30)
@given(st.integers(0, 10_000))
def test_the_compiled_kernel_agrees_with_the_vectorised_reference(seed):
    """Two implementations of "does this segment meet an interior": the grid kernel and
    the numpy test over bounding-box pairs, on segments between corners and free points."""
    from nipath.scenarios import random_pairs
    from nipath.visibility import ObstacleSet

    rng = np.random.default_rng(seed)
    floor = random_pairs(12, 2, seed=seed % 7, robot_radius=0.0).request
    p = make_problem(floor)
    x0, y0, x1, y1 = p.bounds
    obstacles = ObstacleSet(p.merged, p.tolerance.linear, (x0, y0, x1, y1))
    corners = np.concatenate([r for ob in p.merged for r in ob.rings])
    corners = corners[(corners[:, 0] >= x0) & (corners[:, 0] <= x1)]
    corners = corners[(corners[:, 1] >= y0) & (corners[:, 1] <= y1)]
    pts = np.concatenate([corners, rng.uniform((x0, y0), (x1, y1), (60, 2))])
    i, j = rng.integers(0, len(pts), 400), rng.integers(0, len(pts), 400)
    keep = np.hypot(*(pts[i] - pts[j]).T) > 1e-6
    u, v = pts[i[keep]], pts[j[keep]]
    assert (obstacles.blocked(u, v) == obstacles.blocked_numpy(u, v)).all()


@settings(max_examples=40)
@given(st.integers(0, 10_000))
def test_a_small_set_on_a_wide_floor_answers_as_the_reference(seed):
    """A corridor's own set: a little material, a grid over the whole floor.  Segments
    that pass its box, cross it, end on it or lie far off are judged as numpy does
    (the kernel skips the walk of those whose box misses the material's)."""
    from nipath.visibility import ObstacleSet

    rng = np.random.default_rng(seed)
    c = rng.uniform(40, 60, 2)
    blob = shapely.Point(c).buffer(rng.uniform(1, 5), quad_segs=3)
    blob = blob.union(shapely.box(*(c - rng.uniform(0, 3, 2)), *(c + rng.uniform(0, 3, 2))))
    merged = merge_obstacles([np.asarray(blob.exterior.coords)[:-1]], tolerance=1e-9 * 100)
    obstacles = ObstacleSet(merged, 1e-7, (0.0, 0.0, 100.0, 100.0))
    ring = np.concatenate([r for ob in merged for r in ob.rings])
    near = c + rng.uniform(-8, 8, (40, 2))
    pts = np.concatenate([ring, near, rng.uniform(0, 100, (40, 2))])
    i, j = rng.integers(0, len(pts), 500), rng.integers(0, len(pts), 500)
    keep = np.hypot(*(pts[i] - pts[j]).T) > 1e-6
    u, v = pts[i[keep]], pts[j[keep]]
    got = obstacles.blocked(u, v)
    assert (got == obstacles.blocked_numpy(u, v)).all()
    assert got.any() and not got.all()
