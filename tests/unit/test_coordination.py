"""The time certifier's parts, each against a plain reference written here.

Segment distances against GEOS, arc lengths against the closed form, the chord error
bound against the curve itself, the halving of chords, and the closure of the waits and
the deadlock fixpoint against brute force on random waits.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.coordination import (
    Closure,
    Wait,
    _arc_length,
    _Chords,
    _make,
    _segment_distance,
    incomplete,
    path_lengths,
)
from nipath.geometry import quad_length

# Coordinates of a magnitude under 1e-6 (but 0) are left out: GEOS's own distance
# between near-zero-length segments there is NaN, with a warning, not a reference.
coord = st.floats(-50, 50, allow_nan=False, allow_infinity=False).filter(
    lambda v: v == 0.0 or abs(v) >= 1e-6
)
point = st.tuples(coord, coord)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(point, point, point, point), min_size=1, max_size=8))
def test_segment_distances_are_those_of_geos(rows):
    a0, a1, b0, b1 = (np.array([r[k] for r in rows], dtype=float) for k in range(4))
    got = _segment_distance(a0, a1, b0, b1)
    want = shapely.distance(
        shapely.linestrings(np.stack([a0, a1], axis=1)),
        shapely.linestrings(np.stack([b0, b1], axis=1)),
    )
    assert np.allclose(got, want, rtol=1e-9, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(point, point, point)
def test_arc_lengths_are_the_closed_form(p0, p1, p2):
    ctrl = np.array([[p0, p1, p2]], dtype=float)
    want = quad_length(*ctrl[0])
    got = float(_arc_length(ctrl, np.zeros(1), np.ones(1))[0])
    assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9)


def _curve(ctrl, t):
    u = t[:, None]
    return (1 - u) ** 2 * ctrl[0] + 2 * u * (1 - u) * ctrl[1] + u**2 * ctrl[2]


@settings(max_examples=100, deadline=None)
@given(point, point, point, st.floats(0, 1), st.floats(0, 1))
def test_the_chord_error_bounds_the_curve_and_halves_add_up(p0, p1, p2, u, v):
    t0, t1 = min(u, v), max(u, v)
    ctrl = np.array([p0, p1, p2], dtype=float)
    s0 = float(_arc_length(ctrl[None], np.zeros(1), np.array([t0]))[0])
    s1 = float(_arc_length(ctrl[None], np.zeros(1), np.array([t1]))[0])
    ch = _Chords(
        np.zeros(1, dtype=np.int64), ctrl[None], np.ones(1, dtype=bool), np.array([t0]),
        np.array([t1]), np.array([s0]), np.array([s1]),
    )  # fmt: skip
    a, b = ch.ends()
    ts = np.linspace(t0, t1, 65)
    pts = _curve(ctrl, ts)
    ab = b[0] - a[0]
    ll = float(ab @ ab)
    tt = np.clip(((pts - a[0]) @ ab) / ll, 0, 1) if ll > 0 else np.zeros(len(pts))
    dev = np.hypot(*(a[0] + tt[:, None] * ab - pts).T).max()
    assert dev <= float(ch.err()[0]) * (1 + 1e-9) + 1e-9
    first, second = ch.halves()
    assert first.s0[0] == s0 and second.s1[0] == s1
    assert first.s1[0] == second.s0[0]
    assert s0 - 1e-9 <= first.s1[0] <= s1 + 1e-9
    mid = float(_arc_length(ctrl[None], np.zeros(1), np.array([(t0 + t1) / 2]))[0])
    assert math.isclose(first.s1[0], mid, rel_tol=1e-9, abs_tol=1e-9)


def test_chords_cover_each_path_end_to_end_with_its_length():
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    arc = np.array([[10.0, 0.0], [15.0, 0.0], [15.0, 5.0]])
    chords, lengths = _make({3: [line, arc]}, 1.0)
    assert lengths == path_lengths({3: [line, arc]})
    assert math.isclose(lengths[3], 10.0 + quad_length(*arc), rel_tol=1e-12)
    assert chords.s0[0] == 0.0 and math.isclose(chords.s1[-1], lengths[3], rel_tol=1e-12)
    assert np.all(chords.s0[1:] == chords.s1[:-1])
    # ceil(length / step) chords a piece: 10 on the line, then the arc's
    assert np.count_nonzero(~chords.arc) == 10
    assert np.count_nonzero(chords.arc) == math.ceil(quad_length(*arc) / 1.0)
    assert set(chords.robot.tolist()) == {3}


def _brute_lower(waits, robot, x):
    """The least progress of every robot while ``robot`` is past x, by repeated sweeps."""
    low = {robot: x}  # robot itself at x: its waits with at < x apply, and so on
    changed = True
    while changed:
        changed = False
        for r, pos in list(low.items()):
            for w in waits.get(r, []):
                if w.at < pos and w.robot != robot and w.distance > low.get(w.robot, -math.inf):
                    low[w.robot] = w.distance
                    changed = True
    low.pop(robot)
    return low


def _brute_incomplete(waits, lengths):
    pos = dict.fromkeys(lengths, 0.0)
    while True:
        moved = False
        for i in lengths:
            cap = lengths[i]
            for w in waits.get(i, []):
                if pos[w.robot] < w.distance:
                    cap = min(cap, w.at)
            if cap > pos[i]:
                pos[i], moved = cap, True
        if not moved:
            return {i: p for i, p in pos.items() if p < lengths[i]}


waits_strategy = st.dictionaries(
    st.integers(0, 4),
    st.lists(
        st.builds(
            Wait,
            st.integers(0, 9).map(float),
            st.integers(0, 4),
            st.integers(1, 10).map(float),
        ),
        max_size=4,
    ),
    max_size=5,
).map(lambda d: {i: [w for w in ws if w.robot != i] for i, ws in d.items()})


@settings(max_examples=300, deadline=None)
@given(waits_strategy, st.integers(0, 4), st.integers(0, 11).map(float))
def test_the_closure_of_the_waits_is_the_brute_force_one(waits, robot, x):
    assert Closure(waits).lower(robot, x) == _brute_lower(waits, robot, x)


@settings(max_examples=300, deadline=None)
@given(waits_strategy)
def test_the_deadlock_fixpoint_is_the_brute_force_one(waits):
    lengths = dict.fromkeys(range(5), 10.0)
    assert incomplete(waits, lengths) == _brute_incomplete(waits, lengths)


def test_related_marks_every_pair_a_chain_of_waits_orders():
    waits = {0: [Wait(1.0, 1, 5.0)], 1: [Wait(2.0, 2, 3.0)], 3: []}
    rel = Closure(waits).related(4)
    assert rel[0, 1] and rel[0, 2] and rel[1, 2]
    assert not rel[1, 0] and not rel[2, 0] and not rel[3].any() and not rel[:, 3].any()
