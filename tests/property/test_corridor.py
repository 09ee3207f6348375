"""A corridor holds the whole spacing band of its path and never swallows an endpoint.

The band is what later paths may not enter; an endpoint farther from the path than the
spacing must stay outside, or its robot has no way out (stress run 2: an endpoint 2.1
from a path with spacing 2 was swallowed by a corridor 2.3 wide, and two robots on an
empty floor came back one `no_path`).
"""

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import nipath
from nipath.geometry import Tolerance
from nipath.lanes import corridor
from nipath.pieces import sample_path
from nipath.rounding import round_corners
from nipath.smoothing import Misfit

TOL = Tolerance(100.0)


@st.composite
def paths(draw):
    """A smoothed path: a random polyline rounded with a random turning radius."""
    n = draw(st.integers(2, 6))
    pts = np.array(
        [[draw(st.floats(-40, 40)), draw(st.floats(-40, 40))] for _ in range(n)], dtype=float
    )
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assume((steps >= 1.0).all() and math.dist(pts[0], pts[-1]) >= 1.0)
    radius = draw(st.sampled_from([0.5, 1.0, 3.0]))
    rounded = round_corners(pts, turning_radius=radius, tolerance=TOL)
    if isinstance(rounded, Misfit):
        rounded = round_corners(pts[[0, -1]], turning_radius=radius, tolerance=TOL)
    assert not isinstance(rounded, Misfit)
    return rounded.pieces


def _trace(pieces, err):
    pts = sample_path(pieces, err)
    return shapely.LineString(pts) if len(pts) > 1 else shapely.Point(pts[0])


@settings(max_examples=150, deadline=None)
@given(paths(), st.sampled_from([0.2, 0.6, 2.0]), st.sampled_from([0.0, 1.0, 3.0]), st.data())
def test_the_corridor_holds_the_band_and_leaves_endpoints_out(pieces, spacing, turn, data):
    fine = _trace(pieces, 1e-5 * spacing)
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    # Endpoints from the spacing itself out (two robots may start s apart), and
    # anywhere near the path.
    lo, hi = np.array(fine.bounds[:2]) - 3 * spacing, np.array(fine.bounds[2:]) + 3 * spacing
    cand = rng.uniform(lo, hi, (400, 2))
    d = shapely.distance(fine, shapely.points(cand))
    others = cand[d >= spacing * (1 + 1e-6)][:12]
    shape = corridor(pieces, spacing=spacing, cap=turn + spacing, keep_out=others, tolerance=TOL)
    assert shape.is_valid and not shape.interiors
    # Every point within the spacing of the exact path (its dense samples, and discs
    # round them at the spacing) is covered.
    on = np.asarray(fine.coords) if fine.geom_type == "LineString" else np.array([fine.coords[0]])
    ang = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ring = on[:, None, :] + spacing * np.stack([np.cos(ang), np.sin(ang)], axis=1)[None]
    probe = ring.reshape(-1, 2)
    # (Round another robot's endpoint the band's last thousandth is left open, so that
    # an endpoint at the spacing itself stays out; the collision check judges there.)
    if len(others):
        near = np.hypot(*(probe[:, None, :] - others[None, :, :]).transpose(2, 0, 1)).min(1)
        probe = probe[near > 1.2 * spacing]
    gap = shapely.distance(shape, shapely.points(probe))
    assert gap.max() <= 1e-9 * (1 + spacing), f"band point {gap.max():.3g} outside"
    # And no other robot's endpoint is inside, unless the path closes round it: where
    # the path comes back within 2.4 s of itself the corridor (up to 1.16 s wide, see
    # corridor()) may close the gap, and the room behind is the corridor's.
    if len(others):
        loop = fine.buffer(1.2 * spacing, quad_segs=32)
        filled = shapely.unary_union(
            [shapely.Polygon(g.exterior) for g in getattr(loop, "geoms", [loop])]
        )
        free = ~shapely.contains_xy(filled, others[:, 0], others[:, 1])
        inside = shapely.contains_xy(shape, others[:, 0], others[:, 1]) & free
        assert not inside.any(), others[inside]


def test_two_robots_on_an_empty_floor_both_plan():
    # b starts 2.1 from a's path, with a spacing of 2: it must go round a's end.
    body = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [5, -2.1], "destination": [10, 30]},
        ],
        "robot_radius": 1,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["planned"] == 2 and out["summary"]["verified"]
    side = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [10, 30], "destination": [5, -2.1]},
            {"id": "b", "source": [0, 0], "destination": [20, 0]},
        ],
        "robot_radius": 0.5,
        "clearance": 1,
    }
    out = nipath.plan_json(side)
    assert out["summary"]["planned"] == 2 and out["summary"]["verified"]


def test_a_wide_end_disc_does_not_shut_an_endpoint_in():
    # The path runs round three sides of a triangle and ends 1.5 from where it started:
    # an end disc of R + s there would close the triangle round (-2.07, -0.84).
    poly = np.array([[0.0, 0.0], [-4.0, 0.35], [0.0, -4.0], [2.0, -0.2], [0.0, 2.0]])
    rounded = round_corners(poly, turning_radius=1.0, tolerance=TOL)
    assert not isinstance(rounded, Misfit)
    others = np.array([[-2.067, -0.843], [-1.294, 1.622], [2.763, -0.186], [-5.55, 0.984]])
    shape = corridor(rounded.pieces, spacing=0.6, cap=1.6, keep_out=others, tolerance=TOL)
    assert not shapely.contains_xy(shape, others[:, 0], others[:, 1]).any()
    # With nobody inside, the ends keep their wide discs.
    wide = corridor(rounded.pieces, spacing=0.6, cap=1.6, keep_out=others[1:], tolerance=TOL)
    assert wide.area > shape.area


def test_robots_exactly_the_separation_apart_plan():
    # Validation accepts endpoints 2 r + c apart; a path leaving one starts at exactly
    # that distance from the other.  They used to be discarded, every one (stress run 2).
    side = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [0, 2.0], "destination": [20.5, 2.0]},
        ],
        "robot_radius": 1,
    }
    out = nipath.plan_json(side)
    assert out["summary"]["planned"] == 2 and out["summary"]["verified"]
    # Three docks of robots of radius 0.5, 1.0 apart, off to shelves across the floor.
    docks = {
        "map": {"obstacles": [[[10, 2], [12, 2], [12, 4], [10, 4]]], "bounds": [-2, -2, 20, 8]},
        "robots": [
            {"id": f"r{k}", "source": [0, float(k)], "destination": [16, 1.5 * k]} for k in range(3)
        ],
        "robot_radius": 0.5,
        "turning_radius": 1,
        "waves": True,
    }
    out = nipath.plan_json(docks)
    assert out["summary"]["planned"] == 3 and out["summary"]["verified"]
    # Nearer than the separation (beyond the tolerance) stays an input error.
    side["robots"][1]["source"] = [0, 1.9999]
    with pytest.raises(nipath.InputError, match="need 2 \\* robot_radius"):
        nipath.plan_json(side)


@pytest.mark.parametrize("waves", [False, True])
def test_two_robots_blocking_each_others_start_on_an_empty_floor_plan(waves):
    # Each straight line passes 1.06 from the other's dock, the separation is 1.3, and
    # there is no corner to go round: both were discarded, waves or not (stress run 3).
    # Nodes round the robots standing in the way give the detour.
    body = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "d0", "source": [0.0, 0.0], "destination": [8.0, 8.0]},
            {"id": "d1", "source": [1.5, 0.0], "destination": [9.5, 8.0]},
        ],
        "robot_radius": 0.5,
        "clearance": 0.3,
        "waves": waves,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["planned"] == 2 and out["summary"]["verified"]


@pytest.mark.parametrize("strategy", ["lanes", "thesis"])
def test_a_discarded_robot_s_destination_is_not_kept_free(strategy):
    # Docks 2 r apart, trips on parallel diagonals: a robot discarded in a wave stays
    # at its source, so a later robot of that wave may pass its destination.  Kept
    # free, it blocked the next robot's straight line, wave after wave (stress run 3:
    # under the thesis strategy all but one of four were discarded, waves on).
    body = {
        "map": {"obstacles": []},
        "robots": [
            {"id": f"d{k}", "source": [float(k), 0.0], "destination": [10.0 + k, 10.0]}
            for k in range(4)
        ],
        "robot_radius": 0.5,
        "strategy": strategy,
        "waves": True,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["verified"]
    assert out["summary"]["planned"] >= (4 if strategy == "thesis" else 3)
    pair = dict(
        body,
        robots=[
            {"id": "d0", "source": [0.0, 0.0], "destination": [8.0, 8.0]},
            {"id": "d1", "source": [1.5, 0.0], "destination": [9.5, 8.0]},
        ],
        clearance=0.3,
    )
    assert nipath.plan_json(pair)["summary"]["planned"] == 2
