"""The collision check's shortcut through a path's first samples gives the full answer.

After a robot's path hits near its start, the checker asks the next path's first
sample segments alone before the whole path (``CollisionChecker._head_hit``).  That is
only a saving if the answer is the one the whole path gives: these tests plant random
paths near obstacles, accepted paths and parked robots, and compare.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from nipath.collision import CollisionChecker, sample_smoothed
from nipath.errors import InputError
from nipath.problem import make_problem
from nipath.rounding import round_corners
from nipath.smoothing import Smoothed

coord = st.floats(0.5, 19.5, allow_nan=False)
point = st.tuples(coord, coord)
# Turning points may lie a little outside the bounds: arcs then leave them.
wide = st.floats(-1.0, 21.0, allow_nan=False)
turn = st.tuples(wide, wide)
nudge = st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5))


def _samples(points: list[tuple[float, float]], problem):  # type: ignore[no-untyped-def]
    pts = np.array(points, dtype=float)
    # No zero-length legs (a reference path never has one).
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-3
    pts = pts[keep]
    assume(len(pts) >= 2 and np.hypot(*(pts[-1] - pts[-2])) > 1e-3)
    smoothed = round_corners(pts, turning_radius=0.5, tolerance=problem.tolerance)
    assume(isinstance(smoothed, Smoothed))
    return sample_smoothed(smoothed, problem.tolerance.sample)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    racks=st.lists(point, max_size=4),
    ends=st.lists(point, min_size=6, max_size=6),
    accepted=st.lists(st.lists(point, min_size=1, max_size=3), max_size=2),
    via=st.lists(turn, min_size=1, max_size=4),
    beside=st.lists(nudge, max_size=4),
    radius=st.sampled_from([0.0, 0.3]),
)
def test_the_head_of_a_path_gives_the_whole_paths_first_collision(
    racks: list[tuple[float, float]],
    ends: list[tuple[float, float]],
    accepted: list[list[tuple[float, float]]],
    via: list[tuple[float, float]],
    beside: list[tuple[float, float]],
    radius: float,
) -> None:
    # Racks beside the turning points too, so that arcs pass close to them (the samples
    # the checks flag but cannot call at once).
    near = [(x + dx, y + dy) for (x, y), (dx, dy) in zip(via, beside, strict=False)]
    obstacles = [[[x, y], [x + 1.5, y], [x + 1.5, y + 1.0], [x, y + 1.0]] for x, y in racks + near]
    robots = [
        {"id": f"r{k}", "source": list(ends[2 * k]), "destination": list(ends[2 * k + 1])}
        for k in range(3)
    ]
    try:
        problem = make_problem(
            {
                "map": {"obstacles": obstacles, "bounds": [0.0, 0.0, 20.0, 20.0]},
                "robots": robots,
                "robot_radius": radius,
            }
        )
    except InputError:
        assume(False)
        raise
    checker = CollisionChecker(problem, separation=problem.options.separation)
    for k, legs in enumerate(accepted, start=1):
        r = problem.robots[k]
        checker.accept(_samples([r.source, *legs, r.destination], problem))
    r = problem.robots[0]
    # A path that leaves the source past the other robots' endpoints, so that hits near
    # the start are common; and a long tail, so that the head is a real part of it.
    samples = _samples([r.source, *via, r.destination], problem)
    whole = checker.first_collision(samples, 0)
    primed = CollisionChecker(problem, separation=problem.options.separation)
    for k, legs in enumerate(accepted, start=1):
        rk = problem.robots[k]
        primed.accept(_samples([rk.source, *legs, rk.destination], problem))
    primed._recent = (0, 0)  # as after a hit at this robot's first sample segment
    assert primed.first_collision(samples, 0) == whole


# Three paths built so that each rule of the shortcut decides the answer: a gentle
# first turn (a few arc samples) between two straight legs, on a 20 x 20 floor.
_PATH = np.array([[1.0, 1.0], [5.0, 1.0], [9.0, 2.0], [12.0, 8.0], [18.0, 9.0]])


def _plan_parts(obstacles, standing, bounds=(0.0, 0.0, 20.0, 20.0)):  # type: ignore[no-untyped-def]
    """Return the checker, a primed checker and the samples of ``_PATH`` for robot 0."""
    ends = [(1.0, 1.0), (18.0, 9.0), *standing]
    robots = [
        {"id": f"r{k}", "source": list(ends[2 * k]), "destination": list(ends[2 * k + 1])}
        for k in range(len(ends) // 2)
    ]
    problem = make_problem(
        {"map": {"obstacles": obstacles, "bounds": list(bounds)}, "robots": robots}
    )
    smoothed = round_corners(_PATH, turning_radius=1.0, tolerance=problem.tolerance)
    assert isinstance(smoothed, Smoothed)
    samples = sample_smoothed(smoothed, problem.tolerance.sample)
    fresh = CollisionChecker(problem, separation=problem.options.separation)
    primed = CollisionChecker(problem, separation=problem.options.separation)
    primed._recent = (0, 0)
    return fresh, primed, samples


def _first_leg_after_the_turn(samples) -> tuple[int, np.ndarray]:  # type: ignore[no-untyped-def]
    """Return the first straight sample after the first arc, and its midpoint."""
    k = int(np.flatnonzero(samples.err[1:] == 0.0)[0]) + 1
    return k, (samples.a[k] + samples.b[k]) / 2.0


def test_an_arc_the_head_cannot_call_at_once_is_asked_of_the_whole_path() -> None:
    # A rack just under the first arc (the arc dips below y = 1 round the corner): its
    # samples are flagged with an error bound, to be split; a robot parked on the leg
    # after the turn is a sure hit, later.  The arc's hit comes first.
    _, _, plain = _plan_parts([], [(15.0, 15.0), (18.0, 1.0)])
    leg, parked = _first_leg_after_the_turn(plain)
    rack = [[4.9, 0.5], [5.2, 0.5], [5.2, 0.995], [4.9, 0.995]]
    fresh, primed, samples = _plan_parts([rack], [tuple(parked), (18.0, 1.0)])
    hit = fresh.first_collision(samples, 0)
    assert hit is not None and 0 < hit < leg < 16 < len(samples.a)
    assert primed.first_collision(samples, 0) == hit


def test_the_first_sure_hit_of_a_check_is_its_answer_not_its_first_flag() -> None:
    # Racks under the arc (flagged, unsure) and across the leg after it (sure): the
    # check answers the sure one, the leg, as the whole path's check does.
    _, _, plain = _plan_parts([], [(15.0, 15.0), (18.0, 1.0)])
    leg, (x, y) = _first_leg_after_the_turn(plain)
    under = [[4.9, 0.5], [5.2, 0.5], [5.2, 0.995], [4.9, 0.995]]
    across = [[x - 0.1, y - 0.3], [x + 0.1, y - 0.3], [x + 0.1, y + 0.3], [x - 0.1, y + 0.3]]
    fresh, primed, samples = _plan_parts([under, across], [(15.0, 15.0), (18.0, 1.0)])
    hit = fresh.first_collision(samples, 0)
    assert hit == leg
    assert primed.first_collision(samples, 0) == hit


def test_a_control_point_out_of_bounds_counts_in_the_head() -> None:
    # Bounds drawn between the arc and its lowest control point: the arc is inside,
    # its piece is not, which the bounds test finds before the robot parked on the leg.
    _, _, plain = _plan_parts([], [(15.0, 15.0), (18.0, 1.0)])
    leg, parked = _first_leg_after_the_turn(plain)
    arc = plain.ctrl_sample == 1
    low_ctrl = float(plain.ctrl[arc, 1].min())
    low_arc = float(min(plain.a[1:leg, 1].min(), plain.b[1:leg, 1].min()))
    # Nearer the control point: the arc's samples stay clear of the wall by more than
    # their error bound, so that only the bounds test sees the piece.
    bottom = low_ctrl + 0.1 * (low_arc - low_ctrl)
    fresh, primed, samples = _plan_parts(
        [], [tuple(parked), (18.0, 1.0)], bounds=(0.0, bottom, 20.0, 20.0)
    )
    assert float(samples.ctrl[arc, 1].min()) < bottom  # the same pieces as without bounds
    hit = fresh.first_collision(samples, 0)
    assert hit == 1
    assert primed.first_collision(samples, 0) == hit
