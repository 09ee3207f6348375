"""Shortest paths in the visibility graph: A* over a compiled adjacency.

The adjacency (CSR rows of both edge directions, with edge ids) is built once per graph
state; each search only changes which edges are usable.  A* with the straight-line
heuristic is exact here (edge weights are straight-line lengths, so the heuristic is
consistent) and settles far fewer nodes than Dijkstra from the source.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nipath._types import BoolArray, Coords, FloatArray, IntArray
from nipath.kernels import astar, extend_rows, path_edges
from nipath.visibility import VisibilityGraph

__all__ = ["Adjacency", "independent_paths", "shortest_path"]


@dataclass(frozen=True)
class Adjacency:
    """CSR adjacency of an undirected graph, both directions, with edge ids.

    Build it with :meth:`of`.  Row ``v`` lists, in this order, the edges ``(v, w)``
    (``v`` first in ``edges``) by edge id, then the edges ``(w, v)`` by edge id: the
    order a stable sort of both directions by source node gives, on which the
    tie-breaking of the search depends.
    """

    coords: Coords
    weights: FloatArray
    indptr: IntArray
    nbr: IntArray
    eid: IntArray
    #: Robot endpoint nodes are ``n_corners .. n_base - 1``.
    n_corners: int
    n_base: int
    #: Per node, how many row entries come from its edges listed first (``(v, w)``).
    forward: IntArray | None = field(default=None, repr=False, compare=False)
    #: The graph this was built from (edges, raw weights, quantum), to extend it.
    _source: tuple[IntArray, FloatArray, float] | None = field(
        default=None, repr=False, compare=False
    )

    @classmethod
    def of(
        cls,
        graph: VisibilityGraph,
        n_base: int | None = None,
        quantum: float = 0.0,
        previous: Adjacency | None = None,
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
        previous : Adjacency, optional
            An adjacency of an earlier state of the same growing graph (a lanes
            roadmap, which only ever appends nodes and edges, and never writes rows it
            has in place: an earlier row at the same address counts as unchanged).

        Returns
        -------
        Adjacency

        Notes
        -----
        When ``graph`` is ``previous``'s graph with nodes and edges appended (checked
        element by element, so a wrong ``previous`` only costs a full build), the new
        rows are merged into the old ones in linear time instead of sorting every edge
        again.  The result is the same arrays either way.
        """
        n = len(graph.coords)
        nb = n if n_base is None else n_base
        if previous is not None:
            grown = previous._extended(graph, nb, quantum)
            if grown is not None:
                return grown
        return cls._build(graph, nb, quantum)

    @classmethod
    def _build(cls, graph: VisibilityGraph, n_base: int, quantum: float) -> Adjacency:
        n = len(graph.coords)
        m = len(graph.edges)
        edges = np.asarray(graph.edges, dtype=np.int64).reshape(-1, 2)
        a = np.concatenate([edges[:, 0], edges[:, 1]])
        b = np.concatenate([edges[:, 1], edges[:, 0]])
        ids = np.concatenate([np.arange(m), np.arange(m)])
        # A stable sort by source node: deterministic, and cheaper than a full lexsort.
        order = np.argsort(a, kind="stable")
        a, b, ids = a[order], b[order], ids[order]
        indptr = np.zeros(n + 1, dtype=np.int64)
        indptr[1:] = np.cumsum(np.bincount(a, minlength=n))
        raw = np.asarray(graph.weights, dtype=float)
        return cls(
            np.ascontiguousarray(graph.coords, dtype=float),
            np.ascontiguousarray(_quantise(raw, quantum)),
            indptr,
            b.astype(np.int64),
            ids.astype(np.int64),
            graph.n_corners,
            n_base,
            np.bincount(edges[:, 0], minlength=n).astype(np.int64),
            (edges, raw, quantum),
        )

    def _extended(self, graph: VisibilityGraph, n_base: int, quantum: float) -> Adjacency | None:
        """Return the adjacency of ``graph`` if it is this one's graph grown, else None."""
        if self._source is None or self.forward is None:
            return None
        old_edges, old_raw, old_quantum = self._source
        n0, m0 = len(self.coords), len(old_edges)
        n, m = len(graph.coords), len(graph.edges)
        edges = np.asarray(graph.edges).reshape(-1, 2)
        raw = np.asarray(graph.weights, dtype=float)
        if (
            quantum != old_quantum
            or n_base != self.n_base
            or graph.n_corners != self.n_corners
            or n < n0
            or m < m0
            or len(raw) != m
            or not _is_prefix(old_edges, edges)
            or not _is_prefix(old_raw, raw)
            or not _is_prefix(self.coords, np.asarray(graph.coords))
        ):
            return None
        # No copy: the roadmap's edges are views of one growing buffer, so the next
        # call finds its prefix at the same address.
        edges = edges.astype(np.int64, copy=False)
        if m == m0 and n == n0:
            return self
        # One compiled pass: the old rows copied round the new entries (linear time).
        indptr, nbr, eid, forward = extend_rows(
            self.indptr, self.nbr, self.eid, self.forward, n, edges[m0:], m0
        )
        return Adjacency(
            np.ascontiguousarray(graph.coords, dtype=float),
            np.ascontiguousarray(np.concatenate([self.weights, _quantise(raw[m0:], quantum)])),
            indptr,
            nbr,
            eid,
            self.n_corners,
            n_base,
            forward,
            (edges, raw, quantum),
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

        Raises
        ------
        ValueError
            If two consecutive nodes have no edge between them.
        """
        out = path_edges(self.indptr, self.nbr, self.eid, np.asarray(nodes, dtype=np.int64))
        if (out < 0).any():
            raise ValueError("edge_ids: consecutive nodes without an edge between them")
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


def _is_prefix(head: np.ndarray[Any, Any], whole: np.ndarray[Any, Any]) -> bool:
    """Whether ``head`` equals the first ``len(head)`` rows of ``whole``.

    The same memory needs no comparison (a growing roadmap's arrays are views of one
    buffer); anything else is compared element by element.
    """
    if len(head) > len(whole) or head.shape[1:] != whole.shape[1:]:
        return False
    part = whole[: len(head)]
    same = (
        head.dtype == part.dtype
        and head.strides == part.strides
        and head.__array_interface__["data"][0] == part.__array_interface__["data"][0]
    )
    return same or bool(np.array_equal(part, head))


def _quantise(weights: FloatArray, quantum: float) -> FloatArray:
    """Round ``weights`` to multiples of ``quantum`` (unchanged when it is 0)."""
    if quantum > 0:
        return np.round(weights / quantum) * quantum  # type: ignore[no-any-return]
    return weights
