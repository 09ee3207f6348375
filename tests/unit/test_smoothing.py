import itertools
import math

import numpy as np
import pytest

from nipath.geometry import Tolerance, quad_points
from nipath.problem import Smoothing
from nipath.smoothing import Misfit, deflections, shift_path, smooth_path

TOL = Tolerance(100.0)


def test_deflection_angles():
    pts = np.array([[0, 0], [1, 0], [2, 1], [2, 3], [2, 5]], dtype=float)
    assert np.degrees(deflections(pts)).tolist() == pytest.approx([45, 45, 0])


@pytest.mark.parametrize("mode", list(Smoothing))
@pytest.mark.parametrize("deg", [20, 60, 90, 135])
def test_shift_puts_the_apex_just_outside_the_corner(mode, deg):
    """A single turn between far endpoints: after shifting and smoothing the arc's apex
    lies outside the original corner by about the margin, on the outer side."""
    phi = math.radians(deg)
    corner = np.array([0.0, 0.0])
    pts = np.array([[-60.0, 0.0], corner, 60.0 * np.array([math.cos(phi), math.sin(phi)])])
    r = 4.0
    shifted = shift_path(pts, turning_radius=r, mode=mode, tolerance=TOL)
    sm = smooth_path(shifted, turning_radius=r, mode=mode, tolerance=TOL)
    arc = next(p for p in sm.pieces if p.kind == "quadratic")
    dense = quad_points(*arc.points, np.linspace(0, 1, 20001))
    u_in = np.array([1.0, 0.0])
    u_out = np.array([math.cos(phi), math.sin(phi)])
    # the obstacle corner is the wedge left of both the incoming and the outgoing line
    left_in = u_in[0] * dense[:, 1] - u_in[1] * dense[:, 0]
    left_out = u_out[0] * dense[:, 1] - u_out[1] * dense[:, 0]
    assert not ((left_in > 0) & (left_out > 0)).any()
    gap = np.hypot(dense[:, 0], dense[:, 1]).min()
    assert 0.5 * TOL.margin < gap < 0.02 * r


def test_shift_distance_matches_formula_for_one_pass():
    # with legs that hardly change the angle (far endpoints, small radius) the shift is
    # (L/2) sin(phi/2) + margin along the outer bisector
    pts = np.array([[-1000.0, 0.0], [0.0, 0.0], [0.0, 1000.0]])
    shifted = shift_path(pts, turning_radius=1.0, mode=Smoothing.CURVATURE, tolerance=TOL)
    leg = math.sin(math.pi / 4) / math.cos(math.pi / 4) ** 2
    d = leg / 2 * math.sin(math.pi / 4) + TOL.margin
    assert np.hypot(*shifted[1]) == pytest.approx(d, rel=5e-3)
    assert shifted[1][0] > 0 and shifted[1][1] < 0  # away from the inside of the turn


def test_curvature_mode_reports_misfit_on_short_segment():
    pts = np.array([[0, 0], [10, 0], [10, 1], [0, 1]], dtype=float)
    assert smooth_path(pts, turning_radius=5.0, mode=Smoothing.CURVATURE, tolerance=TOL) == Misfit(
        1
    )


def test_thesis_mode_shortens_legs_and_reports_real_radius():
    pts = np.array([[0, 0], [10, 0], [10, 1], [0, 1]], dtype=float)
    sm = smooth_path(pts, turning_radius=5.0, mode=Smoothing.THESIS, tolerance=TOL)
    assert not isinstance(sm, Misfit)
    assert sm.min_radius < 5.0
    ends = [(p.start, p.end) for p in sm.pieces]
    for (_, e), (s, _) in itertools.pairwise(ends):
        assert np.allclose(e, s)


def test_straight_path_is_one_line():
    pts = np.array([[0, 0], [5, 0], [10, 0]], dtype=float)
    sm = smooth_path(pts, turning_radius=5.0, mode=Smoothing.CURVATURE, tolerance=TOL)
    assert [p.kind for p in sm.pieces] == ["line", "line"] or len(sm.pieces) == 1
    assert sm.min_radius is None


def test_zero_radius_keeps_the_corners():
    pts = np.array([[0, 0], [4, -1], [6, -1], [10, 0]], dtype=float)
    sm = smooth_path(pts, turning_radius=0.0, mode=Smoothing.CURVATURE, tolerance=TOL)
    assert [p.kind for p in sm.pieces] == ["line", "line", "line"]
    assert np.allclose([p.end for p in sm.pieces], pts[1:])
