"""The thesis graph's edges through nodes come from chains of shorter edges (issue 9).

``build_visibility_graph(..., through_nodes=True)`` builds the graph whose segments
stop at the first corner they pass cleanly, then adds every pair joined by a straight
chain of its edges through such corners (``kernels.chain_pairs``).  That must be
exactly the graph that tests every pair (``chains=False``): the same edges, weights
and owners, in the same order, on lattice floors (shared lines, corners in a row,
merged concave shapes, slivers), slanted polygons, rotated rack rows and the suites'
floors.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.geometry import MergedObstacle
from nipath.geometry.tolerance import LINEAR_REL, Tolerance
from nipath.io import load_problem
from nipath.scenarios import aisles, random_pairs
from nipath.visibility import build_visibility_graph
from tests.property.test_graph_cull import lattice_floors, polygons_in_a_row
from tests.property.test_graph_through_nodes import SLIVERS


def _same(obstacles, sources, destinations, tolerance, bounds=None):
    tol = tolerance if isinstance(tolerance, Tolerance) else Tolerance(tolerance / LINEAR_REL)
    derived, direct = (
        build_visibility_graph(
            obstacles, sources, destinations, bounds=bounds, tolerance=tol, chains=chains
        )
        for chains in (True, False)
    )
    assert np.array_equal(derived.edges, direct.edges)
    assert np.array_equal(derived.weights, direct.weights)
    assert np.array_equal(derived.owner, direct.owner)
    return direct


def _ends(p):
    src = np.array([r.source for r in p.robots], dtype=float)
    dst = np.array([r.destination for r in p.robots], dtype=float)
    return src, dst


@settings(max_examples=300, deadline=None)
@given(lattice_floors())
def test_chains_give_the_tested_graph_on_lattice_floors(floor):
    obstacles, tol, extra = floor
    if not obstacles or len(extra) < 2:
        return
    k = len(extra) // 2
    _same(obstacles, extra[:k], extra[k : 2 * k], tol)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([3, 4, 5, 6, 8]), st.floats(0.0, 2 * math.pi), st.integers(0, 1000))
def test_chains_give_the_tested_graph_round_slanted_polygons(k, turn, seed):
    obstacles, pts = polygons_in_a_row(k, turn, seed)
    _same(obstacles, pts[:4], pts[4:], 60.0)


@pytest.mark.parametrize("rings", SLIVERS)
def test_chains_give_the_tested_graph_past_slivers(rings):
    obstacles = tuple(
        MergedObstacle((np.array(r, dtype=float),), (k,)) for k, r in enumerate(rings)
    )
    ends = np.zeros((2, 2))
    _same(obstacles, ends[:1], ends[1:], 2.5e-8)


@settings(max_examples=12, deadline=None)
@given(st.floats(0.0, 2 * math.pi), st.integers(0, 1000))
def test_chains_give_the_tested_graph_on_turned_aisles(turn, seed):
    # Racks in rows turned by any angle: corners nearly, not exactly, on common lines.
    req = aisles(24, 12, seed=seed).request
    c, s = math.cos(turn), math.sin(turn)

    def rot(p):
        return [p[0] * c - p[1] * s, p[0] * s + p[1] * c]

    req["map"] = {"obstacles": [[rot(p) for p in o] for o in req["map"]["obstacles"]]}
    for r in req["robots"]:
        r["source"], r["destination"] = rot(r["source"]), rot(r["destination"])
    p = load_problem(req)
    _same(p.merged, *_ends(p), p.tolerance, p.inner_bounds)


@pytest.mark.parametrize(
    "floor",
    [aisles(60, 30, seed=0), aisles(120, 40, seed=1), random_pairs(60, 30, seed=2)],
    ids=["aisles-60", "aisles-120", "random-60"],
)
def test_chains_give_the_tested_graph_on_suite_floors(floor):
    p = load_problem(floor.request)
    direct = _same(p.merged, *_ends(p), p.tolerance, p.inner_bounds)
    if floor.kind == "aisles":
        # Most of the graph runs through corners in a row: the chains found it.
        lanes = build_visibility_graph(
            p.merged, *_ends(p), bounds=p.inner_bounds, tolerance=p.tolerance, through_nodes=False
        )
        assert len(direct.edges) > 2 * len(lanes.edges)
