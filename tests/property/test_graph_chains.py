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
from nipath.kernels import chain_pairs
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


def _turned(racks, seed, turn, shift):
    """An aisles floor turned by ``turn`` and moved by ``(shift, -shift)``, unbounded."""
    req = aisles(racks, racks // 2, seed=seed).request
    c, s = math.cos(turn), math.sin(turn)

    def rot(p):
        return [p[0] * c - p[1] * s + shift, p[0] * s + p[1] * c - shift]

    req["map"] = {"obstacles": [[rot(p) for p in o] for o in req["map"]["obstacles"]]}
    for r in req["robots"]:
        r["source"], r["destination"] = rot(r["source"]), rot(r["destination"])
    return load_problem(req)


@settings(max_examples=12, deadline=None)
@given(
    st.floats(0.0, 2 * math.pi),
    st.integers(0, 1000),
    st.sampled_from([0.0, 0.0, 1e3, 8e5]),
)
def test_chains_give_the_tested_graph_on_turned_aisles(turn, seed, shift):
    # Racks in rows turned by any angle (corners nearly, not exactly, on common lines),
    # and far from the origin (rounding makes them drift round the lines by about the
    # stop test's bound).
    p = _turned(24, seed, turn, shift)
    _same(p.merged, *_ends(p), p.tolerance, p.inner_bounds)


def test_corners_drifting_round_their_lines_fall_back_to_testing_every_pair():
    # Turned, 8e5 from the origin: corners lie 0.0007-0.0011 tolerances off the lines
    # of long pairs, round the 2^-10 bound; chains there missed 376 of 8448 edges.
    p = _turned(80, 0, 0.5748838414036347, 818174.722780885)
    lanes = build_visibility_graph(
        p.merged, *_ends(p), bounds=p.inner_bounds, tolerance=p.tolerance, through_nodes=False
    )
    found = chain_pairs(
        lanes.coords, lanes.prev, lanes.next, lanes.edges, lanes.n_corners, p.tolerance.linear
    )
    assert found is None
    direct = _same(p.merged, *_ends(p), p.tolerance, p.inner_bounds)
    assert len(direct.edges) == 8448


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
