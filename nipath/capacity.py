"""How many robots each strategy plans: the capacity benchmark (``nipath bench capacity``).

For every floor of a suite (the thesis suite, warehouse aisles, random pairs) and both
strategies it plans twice, with and without waves, and records

* the robots planned in wave 1 (waves off),
* the waves needed to plan every robot that can be planned (waves on),
* the price of not crossing: the planned paths' total length over the sum of the same
  robots' independent shortest paths (each on the map alone, as a polyline),
* the crossing-free bound: the most robots whose independent shortest paths keep the
  robots' spacing from each other.  A plan in which every robot takes its own shortest
  route can plan no more in one wave; a plan that beats it has sent robots round each
  other (lanes do, by going round the ends of earlier paths),
* the time of both plans.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
import shapely

from nipath._types import Coords
from nipath.api import plan_json
from nipath.io import load_problem
from nipath.lanes import lane_spacing
from nipath.scenarios import aisles_suite, random_suite, suite
from nipath.search import independent_paths
from nipath.visibility import build_visibility_graph

__all__ = [
    "SUITES",
    "Case",
    "CapacityRow",
    "cases",
    "crossing_free_bound",
    "run_capacity",
    "summarise",
]

SUITES = ("thesis", "aisles", "random")
STRATEGIES = ("thesis", "lanes")


@dataclass(frozen=True, slots=True)
class Case:
    """One floor to plan: which suite, a label, its size and its request."""

    suite: str
    label: str
    obstacles: int
    request: dict[str, Any]
    #: Thesis-suite coordinates (empty strings / 0 for the other suites).
    shape: str = ""
    pattern: int = 0
    formation: int = 0


@dataclass(frozen=True, slots=True)
class CapacityRow:
    """The outcome of one case under one strategy."""

    suite: str
    label: str
    shape: str
    pattern: int
    formation: int
    obstacles: int
    robots: int
    strategy: str
    wave1: int
    planned_with_waves: int
    waves: int
    price: float
    verified: bool
    wave1_ms: float
    waves_ms: float
    #: The crossing-free bound (see the module's docstring); the same for both strategies.
    bound: int = 0


def cases(names: Iterable[str] = SUITES, *, quick: bool = False) -> Iterator[Case]:
    """Yield the floors of the named suites.

    Parameters
    ----------
    names : iterable of str
        Any of ``"thesis"``, ``"aisles"``, ``"random"``.
    quick : bool, default False
        A subset: thesis k = 2, 5, 9 only, one seed for the others.

    Yields
    ------
    Case

    Examples
    --------
    >>> sum(1 for _ in cases(["aisles", "random"], quick=True))
    7
    """
    for name in names:
        if name == "thesis":
            for s in suite():
                if quick and s.k not in (2, 5, 9):
                    continue
                label = f"{s.shape} k={s.k} p{s.pattern} f{s.formation}"
                yield Case("thesis", label, s.k * s.k, s.request, s.shape, s.pattern, s.formation)
        elif name in ("aisles", "random"):
            floors = aisles_suite if name == "aisles" else random_suite
            for f in floors(seeds=1 if quick else 2):
                label = f"{f.obstacles} obstacles, {f.robots} robots, seed {f.seed}"
                yield Case(name, label, f.obstacles, f.request)
        else:
            raise ValueError(f"unknown suite {name!r}; choose from {', '.join(SUITES)}")


def _independent(request: dict[str, Any]) -> tuple[list[float | None], int]:
    """Each robot's shortest path on the map alone (its length), and the crossing-free bound."""
    problem = load_problem(request)
    s = np.array([r.source for r in problem.robots], dtype=float)
    d = np.array([r.destination for r in problem.robots], dtype=float)
    graph = build_visibility_graph(
        problem.merged, s, d, bounds=problem.inner_bounds, tolerance=problem.tolerance
    )
    lengths: list[float | None] = []
    paths = []
    for nodes in independent_paths(graph):
        if nodes is None:
            lengths.append(None)
        else:
            pts = graph.coords[nodes]
            paths.append(pts)
            lengths.append(float(np.sum(np.hypot(*np.diff(pts, axis=0).T))))
    spacing = lane_spacing(problem.options.separation, problem.tolerance)
    return lengths, crossing_free_bound(paths, spacing)


def crossing_free_bound(paths: list[Coords], spacing: float) -> int:
    """Return the most paths that pairwise keep ``spacing`` apart (an exact maximum).

    Parameters
    ----------
    paths : list of (k, 2) ndarray of float
        Polylines, e.g. each robot's independent shortest path.
    spacing : float
        Paths closer than this conflict.

    Returns
    -------
    int
        The size of a maximum independent set of the conflict graph, found as a maximum
        clique of its complement (exact; exponential only in pathological graphs, and
        quick on the suites' 24-100 robots).

    Examples
    --------
    >>> lines = [np.array([[0., 0.], [9., 9.]]), np.array([[0., 9.], [9., 0.]]),
    ...          np.array([[20., 0.], [20., 9.]])]
    >>> crossing_free_bound(lines, 0.5)   # the first two cross
    2
    """
    if not paths:
        return 0
    lines = [shapely.linestrings(p) for p in paths]
    tree = shapely.STRtree(lines)
    qi, ti = tree.query(lines, predicate="dwithin", distance=spacing)
    conflicts = nx.Graph()
    conflicts.add_nodes_from(range(len(paths)))
    conflicts.add_edges_from((a, b) for a, b in zip(qi.tolist(), ti.tolist(), strict=True) if a < b)
    clique, _size = nx.max_weight_clique(nx.complement(conflicts), weight=None)
    return len(clique)


def run_capacity(
    chosen: Iterable[Case],
    *,
    strategies: Iterable[str] = STRATEGIES,
    progress: Callable[[], None] | None = None,
) -> list[CapacityRow]:
    """Plan every case under every strategy, with and without waves.

    Parameters
    ----------
    chosen : iterable of Case
    strategies : iterable of str, default ("thesis", "lanes")
    progress : callable, optional
        Called once after each case and strategy.

    Returns
    -------
    list of CapacityRow
    """
    rows = []
    for case in chosen:
        alone, bound = _independent(case.request)
        for strategy in strategies:
            first = plan_json(dict(case.request, strategy=strategy))
            all_waves = plan_json(dict(case.request, strategy=strategy, waves=True))
            planned: list[tuple[float, float]] = []
            for k, f in enumerate(first["features"]):
                ref = alone[k]
                if f["properties"]["status"] == "planned" and ref:
                    planned.append((float(f["properties"]["length"]), ref))
            price = (
                sum(a for a, _ in planned) / sum(b for _, b in planned) if planned else float("nan")
            )
            s1, sw = first["summary"], all_waves["summary"]
            rows.append(
                CapacityRow(
                    case.suite,
                    case.label,
                    case.shape,
                    case.pattern,
                    case.formation,
                    case.obstacles,
                    s1["robots"],
                    strategy,
                    s1["planned"],
                    sw["planned"],
                    sw["waves"],
                    price,
                    bool(s1["verified"] and sw["verified"]),
                    s1["timings_ms"]["total"],
                    sw["timings_ms"]["total"],
                    bound,
                )
            )
            if progress is not None:
                progress()
    return rows


def summarise(rows: list[CapacityRow]) -> list[dict[str, Any]]:
    """Average the rows per suite (and, for the thesis suite, per formation) and strategy.

    Parameters
    ----------
    rows : list of CapacityRow

    Returns
    -------
    list of dict
        ``group``, ``strategy``, ``cases``, ``robots``, ``wave1``, ``with_waves``,
        ``waves``, ``price``, ``wave1_ms``, ``waves_ms``, ``verified``, ``bound``.
    """
    groups: dict[tuple[str, str], list[CapacityRow]] = {}
    for r in rows:
        name = r.suite if r.suite != "thesis" else f"thesis f{r.formation}"
        groups.setdefault((name, r.strategy), []).append(r)
    out = []
    for (name, strategy), rs in sorted(groups.items()):
        prices = [r.price for r in rs if r.price == r.price]
        out.append(
            {
                "group": name,
                "strategy": strategy,
                "cases": len(rs),
                "robots": statistics.mean(r.robots for r in rs),
                "wave1": statistics.mean(r.wave1 for r in rs),
                "with_waves": statistics.mean(r.planned_with_waves for r in rs),
                "waves": statistics.mean(r.waves for r in rs),
                "price": statistics.mean(prices) if prices else float("nan"),
                "wave1_ms": statistics.mean(r.wave1_ms for r in rs),
                "waves_ms": statistics.mean(r.waves_ms for r in rs),
                "verified": all(r.verified for r in rs),
                "bound": statistics.mean(r.bound for r in rs),
            }
        )
    return out
