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
