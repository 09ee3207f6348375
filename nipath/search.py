"""Shortest paths in the visibility graph (Dijkstra, via scipy's compiled csgraph)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from nipath._types import BoolArray, IntArray
from nipath.visibility import VisibilityGraph

__all__ = ["independent_paths", "shortest_path"]


def shortest_path(
    graph: VisibilityGraph, source: int, target: int, *, usable: BoolArray
) -> IntArray | None:
    """Return the nodes of a shortest path from ``source`` to ``target``, or None.

    Parameters
    ----------
    graph : VisibilityGraph
    source, target : int
        Node indices.
    usable : (m,) ndarray of bool
        Which edges of ``graph`` may be used.

    Returns
    -------
    (k,) ndarray of int or None
        ``None`` when ``target`` cannot be reached.

    Notes
    -----
    O(m log n).  The result is a deterministic function of the graph and the mask:
    the edge list is sorted, and scipy's Dijkstra settles ties in a fixed order, so
    the same request always yields the same path.

    Examples
    --------
    >>> import numpy as np
    >>> g = VisibilityGraph(np.array([[0., 0.], [1., 0.], [2., 0.]]),
    ...                     np.array([[0, 1], [1, 2], [0, 2]]), np.array([1., 1., 2.5]),
    ...                     np.array([-1, -1, -1]), 3)
    >>> shortest_path(g, 0, 2, usable=np.ones(3, dtype=bool)).tolist()
    [0, 1, 2]
    >>> print(shortest_path(g, 0, 2, usable=np.array([True, False, False])))
    None
    """
    n = len(graph.coords)
    e = graph.edges[usable]
    mat = csr_matrix((graph.weights[usable], (e[:, 0], e[:, 1])), shape=(n, n))
    _, pred = dijkstra(mat, directed=False, indices=source, return_predecessors=True)
    if source != target and pred[target] < 0:
        return None
    path = [target]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    return np.array(path[::-1], dtype=np.int64)


def independent_paths(graph: VisibilityGraph) -> list[IntArray | None]:
    """Return every robot's shortest path on the map alone (no other robot planned).

    Parameters
    ----------
    graph : VisibilityGraph

    Returns
    -------
    list of (k,) ndarray of int or None
        Per robot, the nodes from its source to its destination.

    Notes
    -----
    One multi-source Dijkstra on a directed copy of the graph, in which a source node
    has only out-edges and a destination only in-edges: so no robot's path can pass
    through another robot's endpoint, just as in the per-robot searches.
    """
    n = len(graph.coords)
    nc = graph.n_corners
    r = (n - nc) // 2
    i, j = graph.edges[:, 0], graph.edges[:, 1]
    w = graph.weights

    def allowed(a: IntArray, b: IntArray) -> BoolArray:
        # a -> b may leave a source or enter a destination, never the reverse.
        leave_dst = (a >= nc) & ((a - nc) % 2 == 1)
        enter_src = (b >= nc) & ((b - nc) % 2 == 0)
        return ~leave_dst & ~enter_src  # type: ignore[no-any-return]

    fwd, bwd = allowed(i, j), allowed(j, i)
    rows = np.concatenate([i[fwd], j[bwd]])
    cols = np.concatenate([j[fwd], i[bwd]])
    mat = csr_matrix((np.concatenate([w[fwd], w[bwd]]), (rows, cols)), shape=(n, n))
    sources = nc + 2 * np.arange(r)
    _, pred = dijkstra(mat, directed=True, indices=sources, return_predecessors=True)
    out: list[IntArray | None] = []
    for k in range(r):
        dst = nc + 2 * k + 1
        if pred[k, dst] < 0:
            out.append(None)
            continue
        path = [dst]
        while path[-1] != sources[k]:
            path.append(int(pred[k, path[-1]]))
        out.append(np.array(path[::-1], dtype=np.int64))
    return out
