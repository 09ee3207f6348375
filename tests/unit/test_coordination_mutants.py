"""Tests that kill the mutants of ``nipath/coordination.py`` the other tests let live.

Issue 27.  Each builds an input that the time certifier handles right and a mutant of
it (``scripts/mutation --module coordination``) gets wrong.  Survivors that no input
can tell apart are listed with their reason in ``EQUIVALENT`` of ``scripts/mutation.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from nipath import load_problem, verify
from nipath.coordination import Wait, check_pairs, parse_waits
from tests.unit.test_verify_time import _feature, _plan, _request


@pytest.fixture(scope="module")
def problem():
    return load_problem(_request())


def _kinds(problem, plan):
    return sorted({v.kind for v in verify(problem, plan).violations})


@pytest.mark.parametrize(
    "wait",
    [
        {"at": -1.0, "robot_id": "B", "distance": 11.0},
        {"at": 20.0, "robot_id": "B", "distance": 11.0},
        {"at": 8.5, "robot_id": "B", "distance": 0.0},
        {"at": 8.5, "robot_id": "B", "distance": 20.5},
        {"at": 8.5, "robot_id": "B", "distance": "11"},
        {"at": 8.5, "robot_id": 1, "distance": 11.0},
        {"at": 8.5, "robot_id": "B", "distance": 11.0, "extra": 1},
    ],
)
def test_a_malformed_wait_is_dropped_not_followed(problem, wait):
    # A's only wait is the one that keeps it off B.  Malformed, it is reported and
    # dropped: A and B are then ordered by nothing, and their paths cross.  Followed
    # anyway (clamped, or out of its range) it would hide the crossing or report a
    # timing instead.
    assert _kinds(problem, _plan(a_waits=(wait,))) == ["crossing", "wait"]


@pytest.mark.parametrize("raw", [5, "waits", {"at": 8.5}])
def test_waits_that_are_not_a_list_are_one_problem(raw):
    assert parse_waits(raw, 0, {"A": 0, "B": 1}, {0, 1}, {0: 20.0, 1: 20.0}) == (
        [],
        ["waits must be a list"],
    )


def test_no_waits_are_no_problem():
    assert parse_waits(None, 0, {"A": 0, "B": 1}, {0, 1}, {0: 20.0, 1: 20.0}) == ([], [])
    assert parse_waits([], 0, {"A": 0, "B": 1}, {0, 1}, {0: 20.0, 1: 20.0}) == ([], [])


# --- arc lengths of sub-arcs ----------------------------------------------------------


def _blossom(ctrl, u, v):
    p0, p1, p2 = (np.array(p, dtype=float) for p in ctrl)
    return (1 - u) * (1 - v) * p0 + ((1 - u) * v + u * (1 - v)) * p1 + u * v * p2


def _sub_arc(ctrl, t0, t1):
    return [_blossom(ctrl, t0, t0), _blossom(ctrl, t0, t1), _blossom(ctrl, t1, t1)]


from tests.unit.test_verify_mutants import ARCS, SHARP, _reference_length  # noqa: E402

SPANS = [(0.0, 1.0), (0.3, 0.8), (0.0, 0.25), (0.6, 1.0)]


@pytest.mark.parametrize("ctrl", ARCS + SHARP + [((0, 0), (5, 0), (4, 0))])
@pytest.mark.parametrize(("t0", "t1"), SPANS)
def test_sub_arc_lengths_are_those_of_a_graded_quadrature(ctrl, t0, t1):
    from nipath.coordination import _arc_length

    c = np.array(ctrl, dtype=float)
    got = _arc_length(c[None], np.array([t0]), np.array([t1]))[0]
    want = _reference_length(*_sub_arc(ctrl, t0, t1))
    assert got == pytest.approx(want, rel=1e-12 if ctrl not in SHARP else 2e-12)


def test_no_paths_or_no_related_pairs_are_no_rejected_pairs():
    none = np.zeros((0, 0), dtype=bool)
    assert check_pairs({}, {}, none, 1.0, 1.0, 0.1) == set()
    paths = {0: [np.array([[0.0, 0.0], [10.0, 0.0]])], 1: [np.array([[5.0, -5.0], [5.0, 5.0]])]}
    # They cross, but no wait relates them: that is the spatial check's business.
    assert check_pairs(paths, {}, np.zeros((2, 2), dtype=bool), 1.0, 1.0, 0.1) == set()
    related = np.array([[False, True], [False, False]])
    waits = {0: [Wait(0.0, 1, 1.0)]}  # A waits at its start only until B is at 1
    assert check_pairs(paths, waits, related, 1.0, 1.0, 0.1) == {(0, 1)}
    # A held at its start until B is home: never together.
    assert check_pairs(paths, {0: [Wait(0.0, 1, 10.0)]}, related, 1.0, 1.0, 0.1) == set()


def _beside(distance):
    """A drives along y = 0 past B's source (5, 0.8), 0.8 off its path (separation 1).

    A holds at its start until B, driving north from there, is at ``distance``.
    """
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "A", "source": [0, 0], "destination": [10, 0]},
            {"id": "B", "source": [5, 0.8], "destination": [5, 5]},
        ],
        "robot_radius": 0.5,
    }
    a = _plan()["features"][0]
    a["properties"]["segments"] = [{"type": "line", "points": [[0, 0], [10, 0]]}]
    a["properties"]["length"] = 10.0
    a["properties"]["waits"] = [{"at": 0.0, "robot_id": "B", "distance": distance}]
    b = _plan()["features"][1]
    b["properties"]["segments"] = [{"type": "line", "points": [[5, 0.8], [5, 5]]}]
    b["properties"]["length"] = 4.2
    return req, {"type": "FeatureCollection", "features": [a, b]}


@pytest.mark.parametrize(("distance", "kinds"), [(1.0, []), (0.1, ["time_collision"])])
def test_a_pair_that_never_crosses_is_checked_where_it_comes_near(distance, kinds):
    # The chords never touch: only their boxes grown by the gap find the pair.
    req, plan = _beside(distance)
    assert sorted({v.kind for v in verify(req, plan).violations}) == kinds


def test_a_first_chord_length_of_zero_is_one_chord_a_piece():
    # check_pairs' own guard: with no positive step each piece starts as one chord
    # (then split as usual), the same answer as with a step; not a division by zero.
    paths = {0: [np.array([[0.0, 0.0], [10.0, 0.0]])], 1: [np.array([[5.0, -5.0], [5.0, 5.0]])]}
    related = np.array([[False, True], [False, False]])
    for step in (1.0, 0.0):
        assert check_pairs(paths, {0: [Wait(0.0, 1, 1.0)]}, related, 1.0, step, 0.1) == {(0, 1)}
        assert check_pairs(paths, {0: [Wait(0.0, 1, 10.0)]}, related, 1.0, step, 0.1) == set()


@pytest.mark.parametrize(("distance", "kinds"), [(11.0, []), (5.0, ["time_collision"])])
def test_point_robots_whose_chords_cross_between_their_ends_meet(distance, kinds):
    # Point robots (gap tol.separation): A waits at its start until B is at
    # ``distance``.  The first chords (30 / 64 long) cross at (10, 0), which is no
    # chord's end (the ends' distances are about 0.2): only the crossing test, with
    # orientation products of about 0.01, finds them.  At 5, B is short of the crossing
    # when A starts, and they can meet there.
    problem = load_problem(_request(robot_radius=0.0))
    assert problem.tolerance.scale == 30.0
    plan = _plan(a_waits=({"at": 0.0, "robot_id": "B", "distance": distance},))
    assert _kinds(problem, plan) == kinds


def test_a_robot_arrived_on_a_later_robots_path_is_met_whichever_is_listed_first():
    # tests/unit/test_verify_time.py parks the second robot on the first one's way;
    # here the first robot (A, index 0) parks at (10, 0) on B's way, and B waits at its
    # start for A's arrival: the cell of A's last chord is reachable exactly at its
    # end (A home), where B then drives through it.
    req = _request()
    req["robots"][:2] = [
        {"id": "A", "source": [10, -10], "destination": [10, 0]},
        {"id": "B", "source": [0, 0], "destination": [20, 0]},
    ]
    problem = load_problem(req)
    plan = _plan()
    plan["features"][:2] = [
        _feature("A", (10, -10), (10, 0)),
        _feature("B", (0, 0), (20, 0), [{"at": 0.0, "robot_id": "A", "distance": 10.0}]),
    ]
    assert _kinds(problem, plan) == ["time_collision"]
