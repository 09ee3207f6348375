import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from nipath.geometry import (
    quad_chord_error,
    quad_length,
    quad_min_radius,
    quad_points,
    segment_distance,
)
from nipath.problem import Smoothing
from nipath.smoothing import leg_lengths


def corner(phi: float, leg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Symmetric corner at the origin: in along +x, out turned by phi (left)."""
    p1 = np.zeros(2)
    p0 = np.array([-leg, 0.0])
    p2 = leg * np.array([math.cos(phi), math.sin(phi)])
    return p0, p1, p2


def dense_min_radius(p0, p1, p2, n=200001):
    t = np.linspace(0, 1, n)
    d1 = 2 * ((1 - t)[:, None] * (p1 - p0) + t[:, None] * (p2 - p1))
    d2 = 2 * (p2 - 2 * p1 + p0)
    cr = np.abs(d1[:, 0] * d2[1] - d1[:, 1] * d2[0])
    speed = np.hypot(d1[:, 0], d1[:, 1])
    return float(np.min(speed**3 / cr))


@pytest.mark.parametrize("deg", [10, 30, 60, 90, 120, 150, 170])
def test_thesis_legs_turn_tighter_than_r(deg):
    phi = math.radians(deg)
    r = 7.0
    leg = float(leg_lengths(np.array([phi]), r, Smoothing.THESIS)[0])
    assert leg == pytest.approx(r * math.tan(phi / 2))
    rho = quad_min_radius(*corner(phi, leg))
    assert rho == pytest.approx(r * math.cos(phi / 2), rel=1e-9)
    assert rho == pytest.approx(dense_min_radius(*corner(phi, leg)), rel=1e-6)
    assert rho < r


@pytest.mark.parametrize("deg", [1, 30, 60, 90, 120, 150, 170])
def test_curvature_legs_meet_r_exactly(deg):
    phi = math.radians(deg)
    r = 3.0
    leg = float(leg_lengths(np.array([phi]), r, Smoothing.CURVATURE)[0])
    assert leg == pytest.approx(r * math.sin(phi / 2) / math.cos(phi / 2) ** 2)
    assert quad_min_radius(*corner(phi, leg)) == pytest.approx(r, rel=1e-9)
    assert dense_min_radius(*corner(phi, leg)) == pytest.approx(r, rel=1e-6)


def test_u_turn_has_no_finite_leg():
    assert math.isinf(leg_lengths(np.array([math.pi]), 1.0, Smoothing.CURVATURE)[0])


@given(st.lists(st.floats(-50, 50), min_size=6, max_size=6), st.integers(1, 40))
def test_chord_error_bound_holds(coords, n):
    p0, p1, p2 = np.array(coords).reshape(3, 2)
    bound = quad_chord_error(p0, p1, p2, n)
    ts = np.linspace(0, 1, n + 1)
    samples = quad_points(p0, p1, p2, ts)
    dense = quad_points(p0, p1, p2, np.linspace(0, 1, 40 * n + 1))
    # every dense point is within the bound of the sampled polyline
    d = segment_distance(dense[:, None], dense[:, None], samples[None, :-1], samples[None, 1:])
    assert d.min(axis=1).max() <= bound * (1 + 1e-9) + 1e-9


def test_length_of_quadratic():
    p0, p1, p2 = np.array([0.0, 0.0]), np.array([1.0, 2.0]), np.array([3.0, 0.0])
    t = np.linspace(0, 1, 200001)
    pts = quad_points(p0, p1, p2, t)
    poly = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    assert quad_length(p0, p1, p2) == pytest.approx(poly, rel=1e-9)
