"""Every promise of the spatial verifier, broken just past and just inside its tolerance.

Issue 27, part 1.  Each test takes a small good plan, built by hand, and breaks exactly
one property: by about twice its tolerance (the plan must be rejected, with that
violation's kind) and by about half of it (the plan must pass).  The older corruption
tests moved points by half a unit, so a tolerance ten times too loose went unnoticed.

Where the verifier is conservative on purpose the test sits at the margin the design
documents (``docs/design.md`` §4 and the comments of ``nipath/verify.py``): the
curvature doubt ``rho (1 - 16 eps L / a) >= R (1 - tol.curvature)``, the G1 allowance
``_G1_ANGLE + 8 tol.rounding / t``, pinch points (the part of the plane within
``tol.separation`` of two pieces of material), and point robots, which must keep *more*
than ``tol.separation`` from everything (so there 2x passes and 0.5x is rejected).

Tolerances are read from ``nipath.load_problem(request).tolerance``; the reported
figures of a corrupted plan are recomputed so that only the property under test breaks
(except in the report tests, which use closed forms).
"""

from __future__ import annotations

import copy
import importlib
import itertools
import math

import numpy as np
import pytest
import shapely

import nipath

# ``nipath.verify`` is the function; the module holds the constants and budgets.
VERIFY = importlib.import_module("nipath.verify")

#: The verifier's documented allowances (``nipath/verify.py``, design §4) as numbers:
#: read from the module, a changed constant would move the tests with it unnoticed.
G1_ANGLE = 1e-7
EPS = 2.0**-52
REPORT_REL = 1e-6

#: Factors of a tolerance past it (rejected) and inside it (accepted), for the checks
#: that decide exactly (lines, joints, ends).  Checks that split arcs into chords get
#: only 0.5 inside: below a quarter of the tolerance they give up (design §4).
PAST = (2.0, 1.25)
INSIDE = (0.5, 0.8)


def _cases(past=PAST, inside=INSIDE):
    return [(f, False) for f in past] + [(f, True) for f in inside]


def _shaped(exact, split):
    """(shape, factor, ok) cases: exact shapes at every factor, split ones at 0.5 inside."""
    return [(s, *c) for s in exact for c in _cases()] + [
        (s, *c) for s in split for c in _cases(inside=(0.5,))
    ]


# --- building plans ------------------------------------------------------------------


def _line(a, b):
    return {"type": "line", "points": [[float(v) for v in a], [float(v) for v in b]]}


def _quad(a, b, c):
    return {"type": "quadratic", "points": [[float(v) for v in p] for p in (a, b, c)]}


def _figures(segments):
    """Length and min_turn_radius as the verifier measures them (None for a polyline)."""
    length, radius = 0.0, math.inf
    for s in segments:
        p = np.array(s["points"], dtype=float)
        if len(p) == 2:
            length += math.dist(p[0], p[1])
        else:
            length += float(VERIFY._quad_length(*p))
            radius = min(radius, float(VERIFY._del_min_radius(*p)[0]))
    return length, None if math.isinf(radius) else radius


def _feature(rid, segments=None, *, waits=(), wave=None):
    if segments is None:
        props = {"status": "discarded", "segments": None, "length": None}
        props.update(min_turn_radius=None, waits=[])
    else:
        length, radius = _figures(segments)
        props = {"status": "planned", "segments": segments, "length": length}
        props.update(min_turn_radius=radius, waits=list(waits))
    if wave is not None:
        props["wave"] = wave
    return {
        "type": "Feature",
        "id": rid,
        "geometry": None,
        "properties": {"robot_id": rid, **props},
    }


def _plan(*features):
    return {"type": "FeatureCollection", "features": list(features)}


def _tol(request):
    return nipath.load_problem(request).tolerance


def _verdict(request, plan):
    return nipath.verify(request, plan)


def _kinds(request, plan):
    return sorted({v.kind for v in _verdict(request, plan).violations})


def _bezier(ctrl, t):
    """The arc's point at ``t``, or its points at an array of ``t``."""
    p0, p1, p2 = (np.array(p, dtype=float) for p in ctrl)
    t = np.asarray(t, dtype=float)[..., None]
    return (1 - t) ** 2 * p0 + 2 * t * (1 - t) * p1 + t**2 * p2


def _frame_at(ctrl, t):
    """Unit tangent and unit normal to the convex (outer) side of an arc at ``t``."""
    p0, p1, p2 = (np.array(p, dtype=float) for p in ctrl)
    d = 2 * (1 - t) * (p1 - p0) + 2 * t * (p2 - p1)
    tangent = d / np.hypot(*d)
    normal = np.array([-tangent[1], tangent[0]])
    # The arc bends towards p0 - 2 p1 + p2: the outer side is the other way.
    if normal @ (p0 - 2 * p1 + p2) > 0:
        normal = -normal
    return tangent, normal


# --- start and end -------------------------------------------------------------------


def _straight(**extra):
    return {
        "map": {"obstacles": [], "bounds": [0, -10, 20, 10]},
        "robots": [{"id": "a", "source": [2, 0], "destination": [18, 0]}],
        "turning_radius": 1.0,
        **extra,
    }


def test_the_straight_plan_is_good():
    req = _straight()
    assert _kinds(req, _plan(_feature("a", [_line((2, 0), (18, 0))]))) == []


@pytest.mark.parametrize("end", ["start", "end"])
@pytest.mark.parametrize("direction", [(0.0, 1.0), (-0.6, -0.8)])
@pytest.mark.parametrize(("factor", "ok"), _cases())
def test_a_path_end_off_its_robot(end, direction, factor, ok):
    req = _straight()
    a, b = np.array([2.0, 0.0]), np.array([18.0, 0.0])
    shift = factor * _tol(req).linear * np.array(direction)
    if end == "start":
        a = a + shift
    else:
        b = b + shift * np.array([-1.0, 1.0])  # outwards too
    plan = _plan(_feature("a", [_line(a, b)]))
    assert _kinds(req, plan) == ([] if ok else ["endpoint"])


# --- bounds --------------------------------------------------------------------------


def _bounded(radius):
    return {
        "map": {"obstacles": [], "bounds": [0, 0, 20, 10]},
        "robots": [{"id": "a", "source": [6, 4], "destination": [14, 6]}],
        "robot_radius": radius,
    }


@pytest.mark.parametrize("radius", [0.0, 0.5])
@pytest.mark.parametrize("side", ["left", "bottom", "right", "top"])
@pytest.mark.parametrize(
    ("factor", "ok"),
    # Outwards (> 0) by any amount is out: the bounds have no tolerance, so half a
    # linear tolerance out is rejected too; on the line and inside pass.
    [(2.0, False), (0.5, False), (0.0, True), (-0.5, True), (-2.0, True)],
)
def test_a_control_point_past_one_side_of_the_bounds(radius, side, factor, ok):
    req = _bounded(radius)
    x0, y0, x1, y1 = nipath.load_problem(req).inner_bounds
    assert (x0, y0, x1, y1) == (radius, radius, 20 - radius, 10 - radius)
    out = factor * _tol(req).linear
    via = {
        "left": (x0 - out, 5.0),
        "bottom": (10.0, y0 - out),
        "right": (x1 + out, 5.0),
        "top": (10.0, y1 + out),
    }[side]
    plan = _plan(_feature("a", [_line((6, 4), via), _line(via, (14, 6))]))
    assert _kinds(req, plan) == ([] if ok else ["bounds"])


def test_an_arc_whose_control_point_leaves_the_bounds_is_rejected():
    # The arc itself stays inside (its top is at y = 5.5), but the verifier only
    # knows that an arc lies in the hull of its control points.
    req = _bounded(0.0) | {"robots": [{"id": "a", "source": [6, 4], "destination": [14, 4]}]}
    lin = _tol(req).linear
    inside = _plan(_feature("a", [_quad((6, 4), (10, 10 - lin), (14, 4))]))
    outside = _plan(_feature("a", [_quad((6, 4), (10, 10 + 2 * lin), (14, 4))]))
    assert _kinds(req, inside) == []
    assert _kinds(req, outside) == ["bounds"]


# --- gaps and kinks ------------------------------------------------------------------


@pytest.mark.parametrize("direction", ["along", "across"])
@pytest.mark.parametrize(("factor", "ok"), _cases())
def test_a_gap_between_two_pieces(direction, factor, ok):
    req = _straight()
    g = factor * _tol(req).linear
    start = (10.0 + g, 0.0) if direction == "along" else (10.0, g)
    plan = _plan(_feature("a", [_line((2, 0), (10, 0)), _line(start, (18, 0))]))
    assert _kinds(req, plan) == ([] if ok else ["gap"])


def _kinked(joint, angle):
    """Two pieces from (2, 0) to (18, 0) whose tangents differ by ``angle`` at x = 10."""
    if joint == "line-line":
        e = 8.0 * math.tan(angle / 2.0)
        return [_line((2, 0), (10, e)), _line((10, e), (18, 0))]
    # Arcs leave or enter the joint at (10, 0) tilted by their share of the angle.
    into = {"line-arc": 0.0, "arc-line": angle, "arc-arc": angle / 2.0}[joint]
    out = angle - into
    first = _quad((2, 0), (6, 4 * math.tan(into)), (10, 0)) if into else _line((2, 0), (10, 0))
    second = _quad((10, 0), (14, 4 * math.tan(out)), (18, 0)) if out else _line((10, 0), (18, 0))
    return [first, second]


def _g1_allowance(tol, segments):
    """The documented G1 allowance at the joint: 1e-7 + 8 r / t (t the shorter tangent)."""
    a = np.array(segments[0]["points"])
    b = np.array(segments[1]["points"])
    t = min(np.hypot(*(a[-1] - a[-2])), np.hypot(*(b[1] - b[0])))
    return G1_ANGLE + 8.0 * tol.rounding / t


@pytest.mark.parametrize("joint", ["line-line", "line-arc", "arc-line", "arc-arc"])
@pytest.mark.parametrize(("factor", "ok"), _cases())
def test_a_kink_between_two_pieces(joint, factor, ok):
    req = _straight()
    tol = _tol(req)
    allowance = _g1_allowance(tol, _kinked(joint, G1_ANGLE))
    assert allowance == pytest.approx(G1_ANGLE, rel=1e-5)
    plan = _plan(_feature("a", _kinked(joint, factor * allowance)))
    assert _kinds(req, plan) == ([] if ok else ["kink"])


@pytest.mark.parametrize("angle", [2.0 * G1_ANGLE, math.pi / 2])
def test_a_polyline_may_kink_when_the_turning_radius_is_zero(angle):
    req = _straight(turning_radius=0.0)
    assert _kinds(req, _plan(_feature("a", _kinked("line-line", angle)))) == []
    # and the same kink with a turning radius is one
    assert _kinds(_straight(), _plan(_feature("a", _kinked("line-line", angle)))) == ["kink"]
    # A joint with a gap inside the tolerance takes the exact test: a kink is still fine.
    gapped = _kinked("line-line", angle)
    gapped[1]["points"][0][1] += 0.8 * _tol(req).linear
    assert _kinds(req, _plan(_feature("a", gapped))) == []


# --- curvature -----------------------------------------------------------------------


def _arc_request(radius, *, half=200.0, **extra):
    return {
        "map": {"obstacles": [], "bounds": [-half, -half, half, half]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [2, 0]}],
        "turning_radius": radius,
        **extra,
    }


def _doubt(h):
    """The arc (0, 0), (1, h), (2, 0): its least radius 1 / h and its curvature doubt."""
    legs = 2.0 * math.hypot(1.0, h)
    return 1.0 / h, 16.0 * EPS * legs / h


#: A round arc (doubt 1e-14, far below the tolerance) and an arc so flat that its
#: doubt is twice ``tol.curvature`` (design §4, "curvature doubt").
ROUND = 1.0
FLAT = 32.0 * EPS / (2.0 * 1e-9)


@pytest.mark.parametrize("h", [ROUND, FLAT], ids=["round", "flat"])
@pytest.mark.parametrize(("factor", "ok"), _cases(inside=(0.5, 0.8)))
def test_an_arc_tighter_than_the_turning_radius(h, factor, ok):
    rho, doubt = _doubt(h)
    c = _tol(_arc_request(1.0)).curvature
    assert c == 1e-9
    if h == FLAT:
        assert doubt == pytest.approx(2 * c, rel=1e-6)
    # The arc's radius net of its doubt is short of R by factor * c (relative).
    radius = rho * (1.0 - doubt) / (1.0 - factor * c)
    req = _arc_request(radius)
    assert _tol(req).curvature == c
    plan = _plan(_feature("a", [_quad((0, 0), (1, h), (2, 0))]))
    assert _kinds(req, plan) == ([] if ok else ["curvature"])


def test_the_doubt_rejects_a_flat_arc_that_meets_the_radius_itself():
    # rho = R (1 - c / 2): inside the bare tolerance, but the doubt of this arc is 2 c.
    rho, doubt = _doubt(FLAT)
    c = 1e-9
    radius = rho / (1.0 - 0.5 * c)
    req = _arc_request(radius)
    assert rho >= radius * (1.0 - c) and rho * (1.0 - doubt) < radius * (1.0 - c)
    plan = _plan(_feature("a", [_quad((0, 0), (1, FLAT), (2, 0))]))
    assert _kinds(req, plan) == ["curvature"]
    # exactly the radius, less the doubt, less half the tolerance passes
    ok = _arc_request(rho * (1.0 - doubt) / (1.0 - 0.5 * c))
    assert _kinds(ok, plan) == []


def test_thesis_smoothing_does_not_promise_the_turning_radius():
    rho, _ = _doubt(ROUND)
    req = _arc_request(2.0 * rho, smoothing="thesis")
    assert _kinds(req, _plan(_feature("a", [_quad((0, 0), (1, ROUND), (2, 0))]))) == []


# --- reported length and radius ------------------------------------------------------


def _reported(s):
    """A parabolic arc of size ``s``: its least radius ``s`` and length, in closed form."""
    req = {
        "map": {"obstacles": [], "bounds": [-1, -1, 2 * s + 1, s + 1]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [2 * s, 0]}],
        "turning_radius": s / 2,
    }
    feat = _feature("a", [_quad((0, 0), (s, s), (2 * s, 0))])
    length = s * (math.sqrt(2.0) + math.asinh(1.0))
    feat["properties"].update(length=length, min_turn_radius=float(s))
    return req, feat, length, float(s)


@pytest.mark.parametrize("s", [0.5, 10.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("figure", ["length", "min_turn_radius"])
@pytest.mark.parametrize(("factor", "ok"), _cases())
def test_a_misreported_figure(s, sign, figure, factor, ok):
    req, feat, length, radius = _reported(s)
    assert _kinds(req, _plan(feat)) == []
    true = length if figure == "length" else radius
    feat["properties"][figure] = true + sign * factor * REPORT_REL * max(true, 1.0)
    assert _kinds(req, _plan(feat)) == ([] if ok else ["report"])


@pytest.mark.parametrize(("factor", "ok"), _cases())
def test_a_misreported_polyline_length(factor, ok):
    req = _straight(turning_radius=0.0)
    feat = _feature("a", [_line((2, 0), (10, 3)), _line((10, 3), (18, 0))])
    length = 2.0 * math.hypot(8.0, 3.0)
    feat["properties"]["length"] = length + factor * REPORT_REL * length
    assert _kinds(req, _plan(feat)) == ([] if ok else ["report"])


def test_a_missing_or_invented_radius_is_misreported():
    req, feat, _, _ = _reported(1.0)
    feat["properties"]["min_turn_radius"] = None
    assert _kinds(req, _plan(feat)) == ["report"]
    req = _straight()
    line = _feature("a", [_line((2, 0), (18, 0))])
    line["properties"]["min_turn_radius"] = 1e6
    assert _kinds(req, _plan(line)) == ["report"]
    line["properties"].update(min_turn_radius=None, length=None)
    assert _kinds(req, _plan(line)) == ["report"]


def test_a_nan_length_is_misreported():
    req = _straight()
    line = _feature("a", [_line((2, 0), (18, 0))])
    line["properties"]["length"] = math.nan
    assert _kinds(req, _plan(line)) == ["report"]


def test_a_nan_radius_is_misreported():
    req, feat, _, _ = _reported(1.0)
    feat["properties"]["min_turn_radius"] = math.nan
    assert _kinds(req, _plan(feat)) == ["report"]


# --- obstacles -----------------------------------------------------------------------


def _floor(radius, obstacle):
    return {
        "map": {"obstacles": [obstacle]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [20, 0]}],
        "robot_radius": radius,
    }


@pytest.mark.parametrize("radius", [0.0, 0.5])
@pytest.mark.parametrize(("factor", "ok"), _cases())
def test_a_line_into_an_obstacle(radius, factor, ok):
    # The line y = 0 comes ``radius - factor * tol`` from the box (inside it, for 0).
    sep = _tol(_floor(radius, [[8, 1], [12, 1], [12, 4], [8, 4]])).separation
    y = radius - factor * sep
    req = _floor(radius, [[8, y], [12, y], [12, 4], [8, 4]])
    assert _tol(req).separation == sep
    plan = _plan(_feature("a", [_line((0, 0), (20, 0))]))
    assert _kinds(req, plan) == ([] if ok else ["obstacle"])


ARC = ((0.0, 0.0), (10.0, 4.0), (20.0, 0.0))
#: So flat that its first chords' error bound is only twice the tolerance (2e-8 on this
#: floor, 20 wide): it must be split, not given up on, to pass near an obstacle.
FLAT_ARC = ((0.0, 0.0), (10.0, 256 * 2e-8), (20.0, 0.0))


def _touching(radius, t, offset, ctrl=ARC):
    """A box whose lower edge is parallel to the arc at ``t``, ``offset`` out from it."""
    tangent, normal = _frame_at(ctrl, t)
    mid = _bezier(ctrl, t) + offset * normal
    ring = [mid - 0.5 * tangent, mid + 0.5 * tangent]
    ring += [ring[1] + normal, ring[0] + normal]
    return _floor(radius, [p.tolist() for p in ring])


@pytest.mark.parametrize("radius", [0.0, 0.5])
# 0.5: the arc's apex, a chord's end; 9/16: mid-chord, where the obstacle lies in the
# sliver between the arc and its chord, which alone would never come near it.
@pytest.mark.parametrize("t", [0.5, 9 / 16])
@pytest.mark.parametrize("ctrl", [ARC, FLAT_ARC], ids=["round", "flat"])
@pytest.mark.parametrize(("factor", "ok"), _cases(inside=(0.5,)))
def test_an_arc_into_an_obstacle(radius, t, ctrl, factor, ok):
    sep = _tol(_touching(radius, t, radius, ctrl)).separation
    req = _touching(radius, t, radius - factor * sep, ctrl)
    assert _tol(req).separation == sep
    if ctrl == FLAT_ARC:
        first = np.hypot(*(np.array(ctrl[0]) - 2 * np.array(ctrl[1]) + ctrl[2])) / (4 * 8**2)
        assert first == pytest.approx(2 * sep)
    box = shapely.Polygon(req["map"]["obstacles"][0])
    arc = shapely.LineString(_bezier(ctrl, np.linspace(0, 1, 20001)))
    assert box.distance(arc) == pytest.approx(max(radius - factor * sep, 0.0), abs=sep / 20)
    if t != 0.5 and ctrl == ARC:
        chords = shapely.LineString(_bezier(ctrl, np.linspace(0, 1, 9)))
        assert box.distance(chords) > radius + 0.02
    plan = _plan(_feature("a", [_quad(*ctrl)]))
    assert _kinds(req, plan) == ([] if ok else ["obstacle"])


# --- pinch points --------------------------------------------------------------------

PINCH = "where two pieces of material meet"


def _pinched(obstacles, source, destination, bounds=None):
    req = {
        "map": {"obstacles": obstacles},
        "robots": [{"id": "a", "source": list(source), "destination": list(destination)}],
    }
    if bounds is not None:
        req["map"]["bounds"] = bounds
    return req


def _pinch_kinds(req, plan):
    verdict = _verdict(req, plan)
    pinched = any(v.kind == "obstacle" and PINCH in v.detail for v in verdict.violations)
    return sorted({v.kind for v in verdict.violations}), pinched


def _slot(gap):
    """Two boxes, one above and one below y = 0, ``gap`` apart."""
    top = [[9, gap / 2], [11, gap / 2], [11, 3], [9, 3]]
    bottom = [[9, -3], [11, -3], [11, -gap / 2], [9, -gap / 2]]
    return [top, bottom]


#: A narrower gap than the tolerance is no gap; a wider one is a passage.
GAPS = [(0.5, False), (0.9, False), (1.25, True), (2.0, True)]


@pytest.mark.parametrize(("factor", "ok"), GAPS)
def test_a_line_through_a_gap_between_two_obstacles(factor, ok):
    sep = _tol(_pinched(_slot(1.0), (0, 0), (20, 0))).separation
    req = _pinched(_slot(factor * sep), (0, 0), (20, 0))
    assert _tol(req).separation == sep
    plan = _plan(_feature("a", [_line((0, 0), (20, 0))]))
    assert _pinch_kinds(req, plan) == (([], False) if ok else (["obstacle"], True))


CORNERS = [[[8, 0], [10, 0], [10, 2], [8, 2]], [[10, -2], [12, -2], [12, 0], [10, 0]]]


def test_a_line_through_the_point_where_two_obstacles_touch():
    # It touches each of them at (10, 0) only, which alone is allowed.
    req = _pinched(CORNERS, (7, -3), (13, 3))
    plan = _plan(_feature("a", [_line((7, -3), (13, 3))]))
    assert _pinch_kinds(req, plan) == (["obstacle"], True)


@pytest.mark.parametrize(("factor", "ok"), GAPS)
def test_a_corner_near_the_point_where_two_obstacles_touch(factor, ok):
    # The contact is the square within tol of both boxes, [10 -+ tol] x [-+ tol]: a
    # path that only turns beside the point, ``factor * tol`` out in x and y, passes
    # only outside it.
    req = _pinched(CORNERS, (16, 6), (16, 0.5))
    sep = _tol(req).separation
    via = (10 + factor * sep, factor * sep)
    plan = _plan(_feature("a", [_line((16, 6), via), _line(via, (16, 0.5))]))
    assert _pinch_kinds(req, plan) == (([], False) if ok else (["obstacle"], True))


def _walled(gap):
    box = [[9, -1], [11, -1], [11, 5 - gap], [9, 5 - gap]]
    return _pinched([box], (1, 0), (19, 0), [0, -5, 20, 5])


@pytest.mark.parametrize(("factor", "ok"), GAPS)
def test_a_line_between_an_obstacle_and_the_wall(factor, ok):
    sep = _tol(_walled(1.0)).separation
    g = factor * sep
    req = _walled(g)
    assert _tol(req).separation == sep
    y = 5 - g / 2
    pts = [(1, 0), (5, y), (15, y), (19, 0)]
    plan = _plan(_feature("a", [_line(a, b) for a, b in itertools.pairwise(pts)]))
    assert _pinch_kinds(req, plan) == (([], False) if ok else (["obstacle"], True))


def _arc_by_slot(factor):
    """An arc bulging left to ``factor * tol`` from the right end of the slot's contact.

    The slot is half the tolerance wide, so its contact is the strip between the boxes
    and ``tol`` beyond, to x = 11 + tol; the arc is clear of the boxes themselves.
    """
    sep = _tol(_pinched(_slot(1.0), (14, 4), (14, -4))).separation
    req = _pinched(_slot(0.5 * sep), (14, 4), (14, -4))
    assert _tol(req).separation == sep
    apex = 11 + sep + factor * sep
    ctrl = ((14, 4), (2 * apex - 14, 0), (14, -4))
    return req, _plan(_feature("a", [_quad(*ctrl)]))


@pytest.mark.parametrize(("factor", "ok"), [(-0.5, False), (-2.0, False), (0.5, True), (2.0, True)])
def test_an_arc_by_a_pinch_point(factor, ok):
    req, plan = _arc_by_slot(factor)
    assert _pinch_kinds(req, plan) == (([], False) if ok else (["obstacle"], True))


# --- separation between robots -------------------------------------------------------


def _pair(radius, clearance, b_source=(0, 5), b_destination=(20, 5)):
    return {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": list(b_source), "destination": list(b_destination)},
        ],
        "robot_radius": radius,
        "clearance": clearance,
    }


def _b_path(shape, d):
    """Robot b's request and segments, its nearest point ``d`` from a's line y = 0."""
    if shape == "dip":
        pts = [(0, 5), (8, d), (12, d), (20, 5)]
        return ((0, 5), (20, 5)), [_line(a, b) for a, b in itertools.pairwise(pts)]
    if shape == "arc":
        return ((0, 5), (20, 5)), [_quad((0, 5), (10, 2 * d - 5), (20, 5))]
    if shape == "parked":
        return ((10, 5), (10, d)), [_line((10, 5), (10, d))]
    return ((10, d), (10, 5)), [_line((10, d), (10, 5))]  # waiting at its source


def _separated(shape, radius, clearance, d, waves=(None, None)):
    ends = _b_path(shape, d)[0]
    req = _pair(radius, clearance, *ends)
    plan = _plan(
        _feature("a", [_line((0, 0), (20, 0))], wave=waves[0]),
        _feature("b", _b_path(shape, d)[1], wave=waves[1]),
    )
    return req, plan


# Waves are information only: robots that no wait orders keep apart whatever their wave.
WAVES = [(None, None), (1, 2), (2, 2)]


@pytest.mark.parametrize("waves", WAVES)
@pytest.mark.parametrize(("shape", "factor", "ok"), _shaped(["dip", "parked", "waiting"], ["arc"]))
def test_two_robots_closer_than_the_separation(shape, waves, factor, ok):
    radius, clearance = 0.5, 0.25
    sep = 2 * radius + clearance
    tol = _tol(_pair(radius, clearance)).separation
    req, plan = _separated(shape, radius, clearance, sep - factor * tol, waves)
    assert _tol(req).separation == tol
    assert _kinds(req, plan) == ([] if ok else ["crossing"])


@pytest.mark.parametrize("shape", ["dip", "arc", "parked", "waiting"])
@pytest.mark.parametrize(("factor", "ok"), [(0.5, False), (2.0, True)])
def test_two_point_robots_closer_than_the_tolerance(shape, factor, ok):
    # Point robots must keep more than the tolerance: no two paths share a point.
    tol = _tol(_pair(0.0, 0.0)).separation
    req, plan = _separated(shape, 0.0, 0.0, factor * tol)
    assert _kinds(req, plan) == ([] if ok else ["crossing"])


def test_the_separation_is_the_footprints_plus_the_clearance():
    # 1.25 apart: enough for radius 0.5 and clearance 0.25, not for 0.5 and 0.3
    # (nor for radius 0.65 alone).
    req, plan = _separated("dip", 0.5, 0.25, 1.25)
    assert _kinds(req, plan) == []
    for radius, clearance in ((0.5, 0.3), (0.65, 0.0)):
        req, plan = _separated("dip", radius, clearance, 1.25)
        assert _kinds(req, plan) == ["crossing"]


# --- robots standing at their sources ------------------------------------------------


def _standing(shape, radius, clearance, d):
    """Robot a drives past discarded robot c, which stands ``d`` from a's path."""
    if shape == "line":
        segments, spot = [_line((0, 0), (20, 0))], (10, d)
    else:
        segments, spot = [_quad(*ARC)], (10, 2 + d)  # ARC's apex is (10, 2)
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "c", "source": list(spot), "destination": [10, 8]},
        ],
        "robot_radius": radius,
        "clearance": clearance,
    }
    return req, _plan(_feature("a", segments), _feature("c"))


@pytest.mark.parametrize(("shape", "factor", "ok"), _shaped(["line"], ["arc"]))
def test_a_path_closer_than_the_separation_to_a_discarded_robot(shape, factor, ok):
    radius, clearance = 0.5, 0.25
    tol = _tol(_standing(shape, radius, clearance, 1.25)[0]).separation
    req, plan = _standing(shape, radius, clearance, 1.25 - factor * tol)
    assert _kinds(req, plan) == ([] if ok else ["standing"])


@pytest.mark.parametrize("shape", ["line", "arc"])
@pytest.mark.parametrize(("factor", "ok"), [(0.5, False), (2.0, True)])
def test_a_path_closer_than_the_tolerance_to_a_discarded_point_robot(shape, factor, ok):
    tol = _tol(_standing(shape, 0.0, 0.0, 1.0)[0]).separation
    req, plan = _standing(shape, 0.0, 0.0, factor * tol)
    assert _kinds(req, plan) == ([] if ok else ["standing"])


# --- structure: non-finite coordinates -----------------------------------------------


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(
    ("kind", "point", "axis"),
    [("line", p, a) for p in range(2) for a in range(2)]
    + [("quadratic", p, a) for p in range(3) for a in range(2)],
)
def test_a_non_finite_coordinate_in_a_segment(value, kind, point, axis):
    req = _straight()
    seg = _line((2, 0), (18, 0)) if kind == "line" else _quad((2, 0), (10, 0), (18, 0))
    good = _plan(_feature("a", [seg]))
    assert _kinds(req, good) == []
    bad = copy.deepcopy(good)
    bad["features"][0]["properties"]["segments"][0]["points"][point][axis] = value
    assert _kinds(req, bad) == ["structure"]


# --- a degenerate quadratic that hides a kink ----------------------------------------


def _hooked(where, leg):
    """A path from (2, 0) to (15, 5) turning 45 deg at (10, 0), where a quadratic whose
    tangent there is ``leg`` long (along the direction it really takes) meets a line."""
    if where == "start":
        return [_line((2, 0), (10, 0)), _quad((10, 0), (10 + leg, leg), (15, 5))]
    return [_quad((2, 0), (10 - leg, 0), (10, 0)), _line((10, 0), (15, 5))]


def _leg(where, size):
    """A power of two (exact arithmetic, collinear control points) near ``size``."""
    per = math.sqrt(2.0) if where == "start" else 1.0
    return 2.0 ** round(math.log2(size / per))


@pytest.mark.parametrize("where", ["start", "end"])
@pytest.mark.parametrize(("factor", "ok"), [(0.0, False), (0.5, False), (2.0, True)])
def test_a_degenerate_quadratic_cannot_hide_a_kink(where, factor, ok):
    req = {
        "map": {"obstacles": [], "bounds": [0, -10, 20, 10]},
        "robots": [{"id": "a", "source": [2, 0], "destination": [15, 5]}],
        "turning_radius": 1.0,
    }
    snap = _tol(req).snap
    leg = _leg(where, factor * snap) if factor else 0.0
    tangent = leg * (math.sqrt(2.0) if where == "start" else 1.0)
    assert (tangent > snap) == ok and tangent < 4 * snap
    segments = _hooked(where, leg)
    # With p1 == p0 (or p2) the stored tangent is zero and the angle test sees no
    # kink: such a piece is rejected as degenerate up to ``tol.snap``, and past it the
    # kink shows.
    assert _kinds(req, _plan(_feature("a", segments))) == (["kink"] if ok else ["degenerate"])


def _reversing(turning_radius):
    """Robot a drives from (0, 0) out to x = 16/7 and back to (1, 0) in one quadratic.

    Its control points are collinear, the last one behind the middle one: the speed
    vanishes at t = 4/7 and the direction turns by 180 deg there, a kink hidden inside
    the piece (its ends' tangents are (4, 0) and (-3, 0), and its area, so its
    closed-form curvature, is 0).
    """
    req = {
        "map": {"obstacles": [], "bounds": [-10, -10, 10, 10]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [1, 0]}],
        "turning_radius": turning_radius,
    }
    return req, _plan(_feature("a", [_quad((0, 0), (4, 0), (1, 0))]))


def test_a_reversal_as_a_polyline_is_fine_without_a_turning_radius():
    req, plan = _reversing(0.0)
    assert _kinds(req, plan) == []
    lines = _plan(_feature("a", [_line((0, 0), (4, 0)), _line((4, 0), (1, 0))]))
    assert _kinds(req, lines) == []
    # with a turning radius the two lines are a 180 deg kink
    assert _kinds(_reversing(1.0)[0], lines) == ["kink"]


def test_a_quadratic_that_doubles_back_cannot_hide_a_kink():
    req, plan = _reversing(1.0)
    assert {"kink", "curvature", "degenerate"} & set(_kinds(req, plan))


# --- budgets: "unresolved" is never "clear" ------------------------------------------


def _doubtful_scenes():
    """Good plans with arcs close enough to something to need many rounds of splits."""
    scenes = {}
    for radius in (0.0, 0.5):
        sep = _tol(_touching(radius, 9 / 16, radius)).separation
        req = _touching(radius, 9 / 16, radius - 0.5 * sep)
        scenes[f"obstacle-r{radius}"] = (req, _plan(_feature("a", [_quad(*ARC)])), "obstacle")
    scenes["pinch"] = (*_arc_by_slot(2.0), PINCH)
    sep = _tol(_pair(0.5, 0.25)).separation
    scenes["standing"] = (*_standing("arc", 0.5, 0.25, 1.25 - 0.5 * sep), "standing")
    scenes["separation"] = (*_separated("arc", 0.5, 0.25, 1.25 - 0.5 * sep), "crossing")
    return scenes


SCENES = _doubtful_scenes()


@pytest.mark.parametrize("scene", sorted(SCENES))
@pytest.mark.parametrize(
    ("budget", "value"),
    [("_MAX_SPLITS", 0), ("_MAX_SPLITS", 3), ("_MAX_PENDING", 0), ("_MAX_PENDING", 1)],
)
def test_a_search_cut_short_by_its_budget_rejects(monkeypatch, scene, budget, value):
    req, plan, want = SCENES[scene]
    assert _kinds(req, plan) == [], "the plan is good when the search may finish"
    monkeypatch.setattr(VERIFY, budget, value)
    verdict = _verdict(req, plan)
    if want == PINCH:
        assert any(PINCH in v.detail for v in verdict.violations), verdict.violations
    else:
        assert want in {v.kind for v in verdict.violations}, verdict.violations


def test_the_scenes_need_the_budgets_they_are_cut_short_of(monkeypatch):
    # Enough splits (but far from the default 24) certify every scene: the budgets
    # above, not the geometry, are what reject.
    monkeypatch.setattr(VERIFY, "_MAX_SPLITS", 16)
    for name, (req, plan, _) in SCENES.items():
        assert _kinds(req, plan) == [], name
