"""Tests that kill the mutants of ``nipath/collision.py`` the other tests let live (issue 27).

Each builds a small scene the collision checker answers right and a mutant of it
(``scripts/mutation --module collision``) answers wrong: a hit it must find, a pass it
must give, at the distances its tolerances promise.  Survivors that no input can tell
apart are listed with their reason in ``EQUIVALENT`` of ``scripts/mutation.py``.

The scenes are 20 x 10 maps (``tol.separation`` 2e-8).  The checker keeps
``least_gap + tol.separation / 2`` from other paths and standing robots, and obstacles
shrunk by half the tolerance; a line's samples have no error, so these distances are
exact.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nipath.collision import CollisionChecker, Samples, least_gap, sample_smoothed
from nipath.geometry import Tolerance
from nipath.pieces import Piece
from nipath.problem import make_problem
from nipath.smoothing import Smoothed

TOL = 2e-8


def _problem(obstacles=(), robots=None, radius=0.0, bounds=(0.0, 0.0, 20.0, 10.0)):
    robots = robots or [
        {"id": "a", "source": [1.0, 1.0], "destination": [19.0, 1.0]},
        {"id": "b", "source": [1.0, 9.0], "destination": [19.0, 9.0]},
    ]
    body = {
        "map": {"obstacles": [list(map(list, o)) for o in obstacles], "bounds": list(bounds)},
        "robots": robots,
        "robot_radius": radius,
    }
    problem = make_problem(body)
    assert problem.tolerance.separation == TOL
    return problem


def _checker(problem):
    return CollisionChecker(problem, separation=problem.options.separation)


def _path(*pieces, chord=1e-4):
    """Samples of a chain of pieces: ``(p, q)`` lines and ``(p0, p1, p2)`` arcs."""
    made = tuple(
        Piece("line" if len(p) == 2 else "quadratic", np.array(p, dtype=float)) for p in pieces
    )
    smoothed = Smoothed(made, tuple((0, 0) for _ in made), None)
    return sample_smoothed(smoothed, chord)


def _line(y, x0=2.0, x1=18.0):
    return _path(((x0, y), (x1, y)))


def _box(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


# --- the gap to other paths and standing robots --------------------------------------


def test_least_gap_is_the_tolerance_for_point_robots():
    tol = Tolerance(20.0)
    assert least_gap(0.0, tol) == tol.separation
    assert least_gap(1.0, tol) == 1.0 - tol.separation


@pytest.mark.parametrize(
    ("apart", "hit"), [(1.25, True), (1.45, True), (1.55, False), (2.0, False)]
)
def test_a_path_beside_an_accepted_one_keeps_half_a_tolerance_more(apart, hit):
    # Point robots: the verifier's gap is the tolerance, the checker's 1.5 of it.
    checker = _checker(_problem())
    checker.accept(_line(5.0))
    got = checker.first_collision(_line(5.0 + apart * TOL), 1)
    assert (got is not None) == hit


@pytest.mark.parametrize(("apart", "hit"), [(1.25, True), (1.75, False)])
def test_a_path_beside_a_standing_robot_keeps_half_a_tolerance_more(apart, hit):
    robots = [
        {"id": "a", "source": [1.0, 1.0], "destination": [19.0, 1.0]},
        {"id": "s", "source": [10.0, 5.0], "destination": [10.0, 8.0]},
    ]
    checker = _checker(_problem(robots=robots))
    got = checker.first_collision(_line(5.0 + apart * TOL), 0)
    assert (got is not None) == hit


def test_a_path_from_its_own_source_is_not_a_collision_with_it():
    # Its own endpoints are no obstacle to a robot; another robot's are.
    robots = [
        {"id": "a", "source": [1.0, 1.0], "destination": [19.0, 1.0]},
        {"id": "b", "source": [1.0, 5.0], "destination": [19.0, 5.0]},
    ]
    checker = _checker(_problem(robots=robots))
    assert checker.first_collision(_path(((1.0, 5.0), (19.0, 5.0))), 1) is None
    assert checker.first_collision(_path(((1.0, 1.0), (19.0, 1.0))), 0) is None
    assert checker.first_collision(_path(((1.0, 5.0), (19.0, 5.0))), 0) == 0


def test_a_fresh_wave_forgets_the_accepted_paths_and_stands_robots_anew():
    checker = _checker(_problem())
    checker.accept(_line(5.0))
    assert checker.first_collision(_line(5.0), 1) == 0
    wave = checker.fresh(np.array([[10.0, 7.0]]), np.array([0]))
    assert wave.first_collision(_line(5.0), 1) is None
    assert wave.first_collision(_line(7.0), 1) is not None
    assert wave.first_collision(_line(7.0), 0) is None  # its own point
    empty = checker.fresh(np.zeros((0, 2)), np.zeros(0, dtype=np.int64))
    assert empty.first_collision(_line(1.0), 0) is None


def test_a_released_point_is_no_obstacle():
    checker = _checker(_problem()).fresh(np.array([[10.0, 7.0], [12.0, 7.0]]), np.array([0, 0]))
    assert checker.first_collision(_line(7.0), 1) is not None
    checker.release(np.array([0]))
    assert checker.first_collision(_line(7.0), 1) is not None  # the other is still there
    checker.release(np.array([1]))
    assert checker.first_collision(_line(7.0), 1) is None


# --- obstacles, shrunk by half the tolerance -----------------------------------------


@pytest.mark.parametrize(
    ("depth", "hit"), [(-0.5, False), (0.25, False), (0.75, True), (3.0, True)]
)
def test_a_path_along_an_obstacle_may_enter_it_by_less_than_half_a_tolerance(depth, hit):
    checker = _checker(_problem(obstacles=[_box(8.0, 5.0, 12.0, 7.0)]))
    got = checker.first_collision(_line(5.0 + depth * TOL), 0)
    assert (got is not None) == hit


def test_only_the_samples_near_an_obstacle_are_hits():
    # A line sample 0.01 off an obstacle, in a path whose arc has a chord error far
    # larger: the arc's error widens the index query, not the line's own bound.
    checker = _checker(_problem(obstacles=[_box(8.0, 5.01, 12.0, 7.0)]))
    path = _path(((2.0, 5.0), (16.0, 5.0)), ((16.0, 5.0), (18.0, 5.0), (18.0, 3.0)), chord=0.05)
    assert path.err.max() > 0.01
    assert checker.first_collision(path, 0) is None


def test_only_the_samples_near_a_path_or_robot_are_hits():
    robots = [
        {"id": "a", "source": [1.0, 1.0], "destination": [19.0, 1.0]},
        {"id": "s", "source": [10.0, 5.01], "destination": [10.0, 8.0]},
    ]
    path = _path(((2.0, 5.0), (16.0, 5.0)), ((16.0, 5.0), (18.0, 5.0), (18.0, 3.0)), chord=0.05)
    assert path.err.max() > 0.01
    checker = _checker(_problem(robots=robots))
    assert checker.first_collision(path, 0) is None
    checker = _checker(_problem()).fresh(np.zeros((0, 2)), np.zeros(0, dtype=np.int64))
    checker.accept(_line(5.01, 8.0, 12.0))
    assert checker.first_collision(path, 1) is None


# --- splitting a doubtful arc sample ---------------------------------------------------

#: y = 2 + 16 t (1 - t) over x = 2 + 16 t, cut into 8 samples (chord error 1/16 each); at
#: t = 0.4 the arc is 0.04 off its sample [3/8, 1/2] and 0.0025 off the first of the
#: four parts that sample is split into (error 1/256).  A speck of obstacle on the
#: arc there (0.001 above and below it, 0.002 either side) is 0.001 off that part: a
#: hit only once the part is split again, which an error bound ten times too small
#: would not do.  The same speck 0.015 above the arc is cleared by splitting.
BULGE = ((2.0, 2.0), (10.0, 10.0), (18.0, 2.0))


def _bulge():
    return _path(BULGE, chord=1.0 / 16)


@pytest.mark.parametrize(("shift", "hit"), [(0.0, True), (0.015, False)])
def test_an_arc_sample_is_split_until_it_is_clear_or_sure(shift, hit):
    robots = [
        {"id": "a", "source": [2.0, 2.0], "destination": [18.0, 2.0]},
        {"id": "b", "source": [1.0, 9.0], "destination": [19.0, 9.0]},
    ]
    problem = _problem(obstacles=[_box(8.398, 5.839 + shift, 8.402, 5.841 + shift)], robots=robots)
    samples = _bulge()
    assert len(samples.a) == 8 and samples.err.max() == pytest.approx(1.0 / 16)
    got = _checker(problem).first_collision(samples, 0)
    assert (got == 3) if hit else (got is None)


# --- the bounds ----------------------------------------------------------------------


@pytest.mark.parametrize("side", ["left", "bottom", "right", "top"])
@pytest.mark.parametrize(("out", "hit"), [(0.0, False), (1e-6, True)])
def test_a_control_point_on_the_bounds_is_inside(side, out, hit):
    problem = _problem()
    x0, y0, x1, y1 = problem.inner_bounds
    via = {
        "left": (x0 - out, 5.0),
        "bottom": (10.0, y0 - out),
        "right": (x1 + out, 5.0),
        "top": (10.0, y1 + out),
    }[side]
    path = _path(((6.0, 4.0), via), (via, (14.0, 6.0)))
    got = _checker(problem).first_collision(path, 0)
    assert (got is not None) == hit


def test_samples_are_frozen():
    samples = _line(5.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        samples.a = samples.b  # type: ignore[misc]
    assert isinstance(samples, Samples)


def test_a_sample_is_sure_only_below_an_eighth_of_the_slack():
    # The bulge sampled finely (chord error 3e-8, between slack / 8 = 5e-9 and ten
    # times it): a speck 1.5e-8 off the arc, once shrunk, beside a sample point is
    # within the sample's error, so the sample is flagged; it is no sure hit (its error
    # is above slack / 8) and splitting clears it.
    samples = _path(BULGE, chord=3e-8)
    assert 2.5e-8 < samples.err.max() <= 3e-8
    k = int(0.4 * len(samples.a))
    p = samples.a[k]
    tangent = samples.b[k] - samples.a[k - 1]
    tangent /= np.hypot(*tangent)
    up = np.array([-tangent[1], tangent[0]])
    if up[1] < 0:
        up = -up
    w = 1e-6
    corners = [p + 0.5e-8 * up - w * tangent, p + 0.5e-8 * up + w * tangent]
    corners += [corners[1] + w * up, corners[0] + w * up]
    robots = [
        {"id": "a", "source": [2.0, 2.0], "destination": [18.0, 2.0]},
        {"id": "b", "source": [1.0, 9.0], "destination": [19.0, 9.0]},
    ]
    problem = _problem(obstacles=[[tuple(c) for c in corners]], robots=robots)
    checker = _checker(problem)
    assert len(checker._near_obstacles(samples.a, samples.b, samples.err))
    assert checker.first_collision(samples, 0) is None
    # and the same speck 1.5e-8 into the arc, once shrunk, is a hit
    inside = [c - 3e-8 * up for c in corners]
    problem = _problem(obstacles=[[tuple(c) for c in inside]], robots=robots)
    assert _checker(problem).first_collision(samples, 0) is not None


def test_a_map_far_out_with_no_obstacles_is_checked():
    # Far from the origin rounding noise sets the tolerance (tol.noisy); the walls are
    # then shrunk about a point of the map, but a map without obstacles has none to
    # take (``tol.noisy and problem.merged``: with ``or`` this raised IndexError).
    off = 1e7
    problem = make_problem(
        {
            "map": {"obstacles": []},
            "robots": [{"id": "a", "source": [off, off], "destination": [off + 10.0, off]}],
        }
    )
    assert problem.tolerance.noisy and not problem.merged
    checker = CollisionChecker(problem, separation=0.0)
    piece = Piece("line", np.array([[off, off], [off + 10.0, off]]))
    samples = sample_smoothed(Smoothed((piece,), ((0, 0),), None), problem.tolerance.sample)
    assert checker.first_collision(samples, 0) is None


def test_the_head_shortcut_counts_a_sample_at_an_eighth_of_the_slack_as_sure():
    # A robot whose last path hit near its start is checked on its first samples
    # first; a sample whose error is exactly slack / 8 is a sure hit there as in the
    # whole-path check (``<=``), so both give the same first collision.
    pieces = [((2.0 + 0.5 * k, 5.0), (2.5 + 0.5 * k, 5.0)) for k in range(30)]
    samples = _path(*pieces)
    problem = _problem(obstacles=[[(3.2, 4.0), (4.8, 4.0), (4.8, 6.0), (3.2, 6.0)]])
    checker = _checker(problem)
    first = checker.first_collision(samples, 0)
    assert first is not None and 0 < first < 16 < len(samples.a)
    err = samples.err.copy()
    err[first] = checker._slack / 8.0
    tied = dataclasses.replace(samples, err=err)
    assert checker.first_collision(tied, 0) == first  # the head shortcut (recent hit)
    assert _checker(problem).first_collision(tied, 0) == first  # the whole path


@pytest.mark.parametrize(("scale", "offset"), [(1.0, 0.0), (1e-3, 0.0), (10.0, 1e6), (100.0, 1e9)])
def test_the_distance_screen_decides_as_numpy_to_the_bit_with_no_slack(scale, offset):
    # Why _SCREEN_SLACK's value only moves pairs between the screen and numpy (its
    # mutants are equivalent): the compiled distances are numpy's bit for bit, so even
    # at slack 0 a bound at numpy's distance is "within" and one ulp below it "beyond",
    # for every pair the screen decides (segments and points, long, short and tiny).
    from nipath.geometry import point_segment_distance, segment_distance
    from nipath.geometry.grid import screen_pairs

    rng = np.random.default_rng(7)
    n = 2000
    size = scale * rng.choice([1.0, 1e-3, 1e-8], (n, 1))
    a = rng.uniform(-1, 1, (n, 2)) * scale + offset
    b = a + rng.uniform(-1, 1, (n, 2)) * size
    c = rng.uniform(-1, 1, (n, 2)) * scale + offset
    d = c + rng.uniform(-1, 1, (n, 2)) * size[rng.permutation(n)]
    qi, ti = np.arange(n), rng.permutation(n)
    decided = 0
    for tb in (d, None):
        if tb is None:
            dist = point_segment_distance(c[ti], a[qi], b[qi])
        else:
            dist = segment_distance(a[qi], b[qi], c[ti], d[ti])
        for bound, want in ((dist, 1), (np.nextafter(dist, -np.inf), 0)):
            flag = screen_pairs(a, b, c, tb, qi, ti, bound, 0.0)
            sure = flag != 2
            assert (flag[sure] == want).all()
            decided += int(sure.sum())
    assert decided > 0.99 * 4 * n
