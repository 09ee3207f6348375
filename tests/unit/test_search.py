"""The search's adjacency: grown in place it equals the one built from scratch."""

from __future__ import annotations

import numpy as np
import pytest

from nipath.search import Adjacency, shortest_path
from nipath.visibility import VisibilityGraph


def _graph(rng: np.random.Generator, n: int, m: int) -> VisibilityGraph:
    coords = rng.uniform(0, 10, (n, 2))
    pairs = rng.integers(0, n, (m, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    edges = np.sort(pairs, axis=1)
    weights = np.hypot(*(coords[edges[:, 1]] - coords[edges[:, 0]]).T)
    return VisibilityGraph(coords, edges, weights, np.full(len(edges), -1), n // 2)


def _same(a: Adjacency, b: Adjacency) -> None:
    for name in ("coords", "weights", "indptr", "nbr", "eid"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.n_corners, a.n_base) == (b.n_corners, b.n_base)


@pytest.mark.parametrize("seed", range(8))
def test_grown_adjacency_equals_a_fresh_one(seed: int) -> None:
    rng = np.random.default_rng(seed)
    g = _graph(rng, 40, 120)
    adj = Adjacency._build(g, 30, 1e-3)
    for _ in range(5):
        # Append nodes and edges the way a lanes roadmap does (new edges may touch
        # old nodes on either side).
        extra = _graph(rng, len(g.coords) + int(rng.integers(0, 6)), int(rng.integers(0, 30)))
        coords = np.concatenate([g.coords, extra.coords[len(g.coords) :]])
        edges = np.concatenate([g.edges, extra.edges])
        weights = np.hypot(*(coords[edges[:, 1]] - coords[edges[:, 0]]).T)
        g = VisibilityGraph(coords, edges, weights, np.full(len(edges), -1), g.n_corners)
        grown = adj._extended(g, 30, 1e-3)
        assert grown is not None
        _same(grown, Adjacency._build(g, 30, 1e-3))
        _same(Adjacency.of(g, 30, 1e-3, previous=adj), grown)
        adj = grown


def test_a_graph_that_is_not_grown_is_built_afresh() -> None:
    rng = np.random.default_rng(1)
    g = _graph(rng, 30, 90)
    adj = Adjacency.of(g, quantum=1e-3)
    moved = VisibilityGraph(g.coords + 1.0, g.edges, g.weights, g.owner, g.n_corners)
    assert adj._extended(moved, adj.n_base, 1e-3) is None
    assert adj._extended(g, adj.n_base, 0.0) is None
    fewer = VisibilityGraph(g.coords, g.edges[:-1], g.weights[:-1], g.owner[:-1], g.n_corners)
    assert adj._extended(fewer, adj.n_base, 1e-3) is None
    _same(
        Adjacency.of(fewer, quantum=1e-3, previous=adj),
        Adjacency._build(fewer, len(g.coords), 1e-3),
    )
    path = shortest_path(
        Adjacency.of(fewer, quantum=1e-3), 0, 1, usable=np.ones(len(fewer.edges), bool)
    )
    assert path is None or (path[0], path[-1]) == (0, 1)


@pytest.mark.parametrize("seed", range(6))
def test_edge_ids_name_the_edges_of_a_path(seed: int) -> None:
    # Parallel edges (the random graph makes some) resolve to the first in the row, as
    # the search's own rows list them; every id joins the two nodes it is asked for.
    rng = np.random.default_rng(seed)
    g = _graph(rng, 30, 90)
    adj = Adjacency.of(g)
    walk = [int(rng.integers(30))]
    for _ in range(12):
        row = slice(adj.indptr[walk[-1]], adj.indptr[walk[-1] + 1])
        if row.start == row.stop:
            break
        walk.append(int(adj.nbr[row][int(rng.integers(row.stop - row.start))]))
    ids = adj.edge_ids(np.array(walk))
    assert len(ids) == len(walk) - 1
    for k, e in enumerate(ids):
        assert sorted(g.edges[e].tolist()) == sorted(walk[k : k + 2])
        row = slice(adj.indptr[walk[k]], adj.indptr[walk[k] + 1])
        assert e == adj.eid[row][np.flatnonzero(adj.nbr[row] == walk[k + 1])[0]]


def test_edge_ids_refuse_nodes_without_an_edge() -> None:
    coords = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    g = VisibilityGraph(coords, np.array([[0, 1]]), np.array([1.0]), np.array([-1]), 3)
    adj = Adjacency.of(g)
    assert adj.edge_ids(np.array([0, 1])).tolist() == [0]
    assert adj.edge_ids(np.array([1])).tolist() == []
    with pytest.raises(ValueError, match="without an edge"):
        adj.edge_ids(np.array([0, 1, 2]))


def test_views_of_one_growing_buffer_extend_without_a_rebuild() -> None:
    # The lanes roadmap's edges and weights are views of buffers that grow in place;
    # the prefix found at the same address is taken as it is, and the result is still
    # the adjacency built from scratch.
    rng = np.random.default_rng(3)
    g = _graph(rng, 30, 80)
    buf_e = np.zeros((400, 2), dtype=np.int64)
    buf_w = np.zeros(400)
    m = len(g.edges)
    buf_e[:m], buf_w[:m] = g.edges, g.weights
    view = VisibilityGraph(g.coords, buf_e[:m], buf_w[:m], np.full(m, -1), g.n_corners)
    adj = Adjacency.of(view, quantum=1e-3)
    for _ in range(4):
        extra = _graph(rng, len(g.coords), int(rng.integers(1, 20)))
        k = len(extra.edges)
        buf_e[m : m + k], buf_w[m : m + k] = extra.edges, extra.weights
        m += k
        view = VisibilityGraph(g.coords, buf_e[:m], buf_w[:m], np.full(m, -1), g.n_corners)
        grown = adj._extended(view, adj.n_base, 1e-3)
        assert grown is not None
        _same(grown, Adjacency._build(view, adj.n_base, 1e-3))
        adj = grown
    # A copy with a changed row is no prefix, wherever it lives.
    changed = buf_e[:m].copy()
    changed[0] = changed[0] + 1
    other = VisibilityGraph(g.coords, changed, buf_w[:m], np.full(m, -1), g.n_corners)
    assert adj._extended(other, adj.n_base, 1e-3) is None
    bigger = np.concatenate([changed, changed[:1]])
    other = VisibilityGraph(
        g.coords, bigger, np.concatenate([buf_w[:m], buf_w[:1]]), np.full(m + 1, -1), g.n_corners
    )
    assert adj._extended(other, adj.n_base, 1e-3) is None
