"""The lanes graph leaves out edges that pass through a third node (issue 9, aisles).

``build_visibility_graph(..., through_nodes=False)`` drops every edge whose open
segment passes a node, since the edges between consecutive nodes make the same way.
On any floor it must keep a subset of the full graph's edges, drop only edges that
really pass a node, and leave every shortest-path length unchanged.
"""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.geometry import MergedObstacle
from nipath.geometry.tolerance import LINEAR_REL, Tolerance
from nipath.io import load_problem
from nipath.scenarios import aisles, random_pairs
from nipath.visibility import VisibilityGraph, build_visibility_graph
from tests.property.test_graph_cull import lattice_floors


def _graphs(obstacles, sources, destinations, tol, bounds=None):
    # The lattice floors give the linear tolerance, 1e-9 of the scale.
    tolerance = tol if isinstance(tol, Tolerance) else Tolerance(tol / LINEAR_REL)
    full, pruned = (
        build_visibility_graph(
            obstacles,
            sources,
            destinations,
            bounds=bounds,
            tolerance=tolerance,
            through_nodes=through,
        )
        for through in (True, False)
    )
    return full, pruned, tolerance.linear


def _nx(g: VisibilityGraph) -> nx.Graph:
    out = nx.Graph()
    out.add_nodes_from(range(len(g.coords)))
    out.add_weighted_edges_from(
        (int(i), int(j), float(w)) for (i, j), w in zip(g.edges, g.weights, strict=True)
    )
    return out


def _check(full: VisibilityGraph, pruned: VisibilityGraph, tol: float) -> int:
    assert np.array_equal(full.coords, pruned.coords)
    have = {tuple(e) for e in full.edges.tolist()}
    kept = {tuple(e) for e in pruned.edges.tolist()}
    assert kept <= have
    # Every dropped edge passes a corner node strictly inside its open segment.
    corners = full.coords[: full.n_corners]
    for i, j in sorted(have - kept):
        p, q = full.coords[i], full.coords[j]
        d = q - p
        length = float(np.hypot(*d))
        rel = corners - p
        off = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]) / length
        along = (rel @ d) / length
        assert np.any((off <= tol) & (along > tol) & (along < length - tol)), (i, j)
    # The same shortest-path length from every robot endpoint to every node.
    a, b = _nx(full), _nx(pruned)
    for s in range(full.n_corners, len(full.coords)):
        want = nx.single_source_dijkstra_path_length(a, s)
        got = nx.single_source_dijkstra_path_length(b, s)
        assert want.keys() == got.keys()
        for node, length in want.items():
            assert got[node] == pytest.approx(length, rel=1e-12, abs=10 * tol)
    return len(have) - len(kept)


@settings(max_examples=150, deadline=None)
@given(lattice_floors())
def test_pruned_graph_keeps_every_shortest_path_on_lattice_floors(floor):
    obstacles, tol, extra = floor
    if not obstacles or len(extra) < 2:
        return
    k = len(extra) // 2
    full, pruned, lin = _graphs(obstacles, extra[:k], extra[k : 2 * k], tol)
    _check(full, pruned, lin)


@settings(max_examples=15, deadline=None)
@given(st.integers(8, 40), st.integers(0, 10_000))
def test_pruned_graph_keeps_every_shortest_path_on_random_floors(n, seed):
    p = load_problem(random_pairs(n, max(n // 4, 1), seed=seed).request)
    src = np.array([r.source for r in p.robots], float)
    dst = np.array([r.destination for r in p.robots], float)
    full, pruned, lin = _graphs(p.merged, src, dst, p.tolerance, p.inner_bounds)
    _check(full, pruned, lin)


@pytest.mark.parametrize("seed", [0, 1])
def test_pruned_graph_on_an_aisles_floor_drops_the_edges_along_rows(seed):
    p = load_problem(aisles(24, 6, seed=seed).request)
    src = np.array([r.source for r in p.robots], float)
    dst = np.array([r.destination for r in p.robots], float)
    full, pruned, lin = _graphs(p.merged, src, dst, p.tolerance, p.inner_bounds)
    dropped = _check(full, pruned, lin)
    # Corners in a row along the aisles: most of the full graph's edges pass a node.
    assert dropped > len(full.edges) / 2


# Slivers that merging touching boxes leaves (found by hypothesis): a corner within the
# tolerance of a long edge's line, with a neighbour near the tolerance from it, fails a
# tangency test the long edge passes, so the long edge must be kept.
SLIVERS = [
    [
        [[5.0, 9.0], [6.0, 9.0], [5.00000000625, 12.999999975], [5.5, 13.0], [6.0, 11.0],
         [7.0, 15.0], [6.0, 19.0], [5.0, 15.0], [5.25, 14.0], [5.0, 14.0],
         [4.999999975, 12.999999975], [5.0, 12.999999975]],
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
    ],
    [
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        [[0.0, 4.0], [0.0, 3.0], [1.0, 3.0], [1.0, 4.0]],
        [[0.0, 7.0], [1.0, 7.0], [1.000000025, 11.0], [3.0, 11.0], [3.0, 12.0], [1.0, 12.0],
         [0.999999975, 11.0], [0.0, 11.0]],
    ],
]  # fmt: skip


@pytest.mark.parametrize("rings", SLIVERS)
def test_pruned_graph_keeps_the_long_edge_past_a_sliver(rings):
    obstacles = tuple(
        MergedObstacle((np.array(r, dtype=float),), (k,)) for k, r in enumerate(rings)
    )
    ends = np.zeros((2, 2))
    full, pruned, lin = _graphs(obstacles, ends[:1], ends[1:], 2.5e-8)
    _check(full, pruned, lin)
