"""Shortest paths in the visibility graph: A* over a compiled adjacency.

The adjacency (CSR rows of both edge directions, with edge ids) is built once per graph
state; each search only changes which edges are usable.  A* with the straight-line
heuristic is exact here (edge weights are straight-line lengths, so the heuristic is
consistent) and settles far fewer nodes than Dijkstra from the source.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nipath._types import BoolArray, Coords, FloatArray, IntArray
from nipath.kernels import astar
from nipath.visibility import VisibilityGraph

__all__ = ["Adjacency", "independent_paths", "shortest_path"]


@dataclass(frozen=True)
class Adjacency:
    """CSR adjacency of an undirected graph, both directions, with edge ids.

    Build it with :meth:`of`.
    """

    coords: Coords
    weights: FloatArray
    indptr: IntArray
    nbr: IntArray
    eid: IntArray
    #: Robot endpoint nodes are ``n_corners .. n_base - 1``.
    n_corners: int
    n_base: int

    @classmethod
    def of(
        cls, graph: VisibilityGraph, n_base: int | None = None, quantum: float = 0.0
    ) -> Adjacency:
        """Return the adjacency of ``graph``.

        Parameters
        ----------
        graph : VisibilityGraph
        n_base : int, optional
            End of the robot endpoint nodes (default: every node after the corners).
        quantum : float, optional
            Edge weights are rounded to multiples of this (the linear tolerance), so
            that two routes equally long up to rounding noise tie exactly, and the tie
            goes the same way wherever the map lies.

        Returns
        -------
        Adjacency
        """
        n = len(graph.coords)
        m = len(graph.edges)
        a = np.concatenate([graph.edges[:, 0], graph.edges[:, 1]])
        b = np.concatenate([graph.edges[:, 1], graph.edges[:, 0]])
        ids = np.concatenate([np.arange(m), np.arange(m)])
        # A stable sort by source node: deterministic, and cheaper than a full lexsort.
        order = np.argsort(a, kind="stable")
        a, b, ids = a[order], b[order], ids[order]
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.add.at(indptr, a + 1, 1)
        indptr = np.cumsum(indptr)
        weights = np.asarray(graph.weights, dtype=float)
        if quantum > 0:
            weights = np.round(weights / quantum) * quantum
        return cls(
            np.ascontiguousarray(graph.coords, dtype=float),
            np.ascontiguousarray(weights),
            indptr,
            b.astype(np.int64),
            ids.astype(np.int64),
            graph.n_corners,
            n if n_base is None else n_base,
        )

    def edge_ids(self, nodes: IntArray) -> IntArray:
        """Return the id of the edge between each pair of consecutive ``nodes``.

        Parameters
        ----------
        nodes : (k,) ndarray of int
            A path in this graph.

        Returns
        -------
        (k - 1,) ndarray of int
        """
        out = np.empty(max(len(nodes) - 1, 0), dtype=np.int64)
        for k in range(len(out)):
            a, b = int(nodes[k]), int(nodes[k + 1])
            row = slice(self.indptr[a], self.indptr[a + 1])
            # With parallel edges (none are made) the first in the row would win.
            out[k] = self.eid[row][np.flatnonzero(self.nbr[row] == b)[0]]
        return out

    def path(self, source: int, target: int, usable: BoolArray) -> IntArray | None:
        """Return the nodes of a shortest path, or None (see :func:`shortest_path`)."""
        if source == target:
            return np.array([source], dtype=np.int64)
        nodes = astar(
            self.indptr,
            self.nbr,
            self.eid,
            self.weights,
            np.ascontiguousarray(usable, dtype=np.bool_),
            self.coords,
            source,
            target,
            self.n_corners,
            self.n_base,
        )
        return nodes if len(nodes) else None


def shortest_path(
    graph: VisibilityGraph | Adjacency, source: int, target: int, *, usable: BoolArray
) -> IntArray | None:
    """Return the nodes of a shortest path from ``source`` to ``target``, or None.

    Parameters
    ----------
    graph : VisibilityGraph or Adjacency
        An :class:`Adjacency` saves rebuilding it for each search.
    source, target : int
        Node indices.
    usable : (m,) ndarray of bool
        Which edges of ``graph`` may be used.

    Returns
    -------
    (k,) ndarray of int or None
        ``None`` when ``target`` cannot be reached.  The path never passes through
        another robot's endpoint.

    Notes
    -----
    The result is a deterministic function of the graph and the mask: the adjacency
    is sorted, and A* breaks ties by node index.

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
    adj = graph if isinstance(graph, Adjacency) else Adjacency.of(graph)
    return adj.path(source, target, usable)


def independent_paths(graph: VisibilityGraph) -> list[IntArray | None]:
    """Return every robot's shortest path on the map alone (no other robot planned).

    Parameters
    ----------
    graph : VisibilityGraph

    Returns
    -------
    list of (k,) ndarray of int or None
        Per robot, the nodes from its source to its destination; no path passes
        through another robot's endpoint, just as in the per-robot searches.
    """
    adj = Adjacency.of(graph)
    robots = (len(graph.coords) - graph.n_corners) // 2
    usable = np.ones(len(graph.edges), dtype=bool)
    return [
        adj.path(graph.source_node(k), graph.destination_node(k), usable) for k in range(robots)
    ]
