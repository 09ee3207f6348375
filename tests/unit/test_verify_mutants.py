"""Tests that kill the mutants of ``nipath/verify.py`` the other tests let live (issue 27).

Each test builds an input that the verifier (or one of its kernels) handles right and
that a mutant of it (``scripts/mutation --module verify``) gets wrong: a plan the
original rejects and the mutant certifies, a radius or a length off its closed form,
a fallback taken where none is needed.  Survivors that no input can tell apart are
listed with their reason in ``EQUIVALENT`` of ``scripts/mutation.py``.
"""

from __future__ import annotations

import importlib
import itertools
import math

import numpy as np
import pytest

import nipath

VERIFY = importlib.import_module("nipath.verify")


# --- the kernels: the radius and the length of an arc, against closed forms ----------


def _exact_radius(p0, p1, p2):
    """Least radius of curvature of a quadratic arc: at the slowest point of [0, 1].

    ``B'(t) = d0 + t dd`` and ``B'' = dd``, so the curvature ``|d0 x dd| / |B'|^3`` is
    largest where the speed is least, at ``t*`` (clipped to the arc).
    """
    p0, p1, p2 = (np.array(p, dtype=float) for p in (p0, p1, p2))
    d0, dd = 2 * (p1 - p0), 2 * (p2 - 2 * p1 + p0)
    t = min(1.0, max(0.0, -float(d0 @ dd) / float(dd @ dd)))
    v = d0 + t * dd
    return float(np.hypot(*v)) ** 3 / abs(float(d0[0] * dd[1] - d0[1] * dd[0]))


def _reference_length(p0, p1, p2):
    """Arc length by Gauss-Legendre on a mesh graded towards the slowest point."""
    p0, p1, p2 = (np.array(p, dtype=float) for p in (p0, p1, p2))
    d0, dd = 2 * (p1 - p0), 2 * (p2 - 2 * p1 + p0)
    den = float(dd @ dd)
    cut = min(1.0, max(0.0, -float(d0 @ dd) / den)) if den > 0 else 0.0
    x, w = np.polynomial.legendre.leggauss(30)
    total = 0.0
    for far in (0.0, 1.0):
        span = far - cut
        marks = [0.0] + [0.5**k for k in range(60, -1, -1)]  # graded towards the cut
        for a, b in itertools.pairwise(marks):
            lo, hi = cut + a * span, cut + b * span
            t = (lo + hi) / 2 + (hi - lo) / 2 * x
            v = d0[None, :] + t[:, None] * dd[None, :]
            total += abs(hi - lo) / 2 * float(np.hypot(v[:, 0], v[:, 1]) @ w)
    return total


# The vertex (slowest point) inside the arc, and beyond either end of it.
VERTEX_INSIDE = ((-1.0, 1.0), (0.0, -1.0), (1.0, 1.0))  # y = x^2: radius 1/2 at 0
VERTEX_BEYOND_END = ((0.0, 0.0), (1.0, 0.0), (3.0, 1.0))
VERTEX_BEFORE_START = ((3.0, 1.0), (1.0, 0.0), (0.0, 0.0))


@pytest.mark.parametrize("ctrl", [VERTEX_INSIDE, VERTEX_BEYOND_END, VERTEX_BEFORE_START])
@pytest.mark.parametrize("scale", [1.0, 3.7, 1e-120, 1e120])
def test_the_least_radius_is_the_closed_form_at_any_scale(ctrl, scale):
    # At 1e120 the cubes of the legs overflow unless they are taken in units of a
    # power of two near their size; at 1e-120 their squares underflow.
    pts = [np.array(p) * scale for p in ctrl]
    want = _exact_radius(*[np.array(p) for p in ctrl]) * scale
    one = VERIFY._del_min_radius(*pts)
    many = VERIFY._del_min_radii([np.array(pts)])
    assert one[0] == pytest.approx(want, rel=1e-12)
    assert many[0][0] == pytest.approx(want, rel=1e-12)
    # The second figure is the size of p1 - m (m the midpoint of p0 p2).
    apex = float(np.hypot(*((pts[0] + pts[2]) / 2 - pts[1])))
    assert one[1] == pytest.approx(apex, rel=1e-12)
    assert many[0][1] == pytest.approx(apex, rel=1e-12)


def test_the_parabola_has_radius_one_half_exactly():
    # Dyadic control points: in units of a power of two every step is exact.
    assert VERIFY._del_min_radius(*map(np.array, VERTEX_INSIDE)) == (0.5, 2.0)
    assert VERIFY._del_min_radii([np.array(VERTEX_INSIDE)]) == [(0.5, 2.0)]


@pytest.mark.parametrize(
    "ctrl",
    [((0, 0), (0, 0), (0, 0)), ((0, 0), (1, 0), (2, 0)), ((0, 0), (0, 0), (1, 1))],
    ids=["point", "straight", "zero-leg"],
)
def test_an_arc_with_no_area_has_no_radius(ctrl):
    pts = [np.array(p, dtype=float) for p in ctrl]
    assert VERIFY._del_min_radius(*pts) == (math.inf, 0.0)
    assert VERIFY._del_min_radii([np.array(pts)]) == [(math.inf, 0.0)]


def _vertex_at_an_end(end):
    # b . m == 0 exactly (the slowest point is p2): a = -b + c perp(b).
    b = np.array([1.0, 1.0])
    a = -b + 0.125 * np.array([-b[1], b[0]])
    p1 = np.zeros(2)
    ctrl = [p1 + a, p1, p1 + b]
    return ctrl if end == "end" else ctrl[::-1]


@pytest.mark.parametrize("end", ["start", "end"])
def test_an_arc_whose_vertex_is_at_an_end_gives_the_same_bits_both_ways(end):
    # Where the slowest point is an end, the two formulas agree but for the last bit:
    # the batched kernel must take the branch the one-arc function takes.
    ctrl = _vertex_at_an_end(end)
    assert VERIFY._del_min_radii([np.array(ctrl)]) == [VERIFY._del_min_radius(*ctrl)]
    assert VERIFY._del_min_radius(*ctrl)[0] == pytest.approx(_exact_radius(*ctrl), rel=1e-14)
    # The end formula's bits, which the vertex formula misses by an ulp or two.
    a, b = ctrl[0] - ctrl[1], ctrl[2] - ctrl[1]
    area = abs(float(a[0] * b[1] - a[1] * b[0])) / 2
    kappa = max(area / float(np.hypot(*a)) ** 3, area / float(np.hypot(*b)) ** 3)
    assert VERIFY._del_min_radius(*ctrl)[0] == 1.0 / kappa


ARCS = [
    VERTEX_INSIDE,
    VERTEX_BEYOND_END,
    VERTEX_BEFORE_START,
    ((0.0, 0.0), (0.1, 0.0), (0.0, 0.05)),  # small (|dd|^2 < 1) and sharp
    ((0.0, 0.0), (1.0, 0.0), (0.2, 0.6)),
    ((0.0, 0.0), (1.0, 0.0), (100.0, 1.0)),  # slowest point far beyond the end
]
SHARP = [((0.0, 0.0), (1.0, 0.0), (0.0, 1e-3)), ((0.0, 0.0), (5.0, 0.0), (4.0, 0.01))]


@pytest.mark.parametrize("ctrl", ARCS + SHARP + [((0, 0), (1, 0), (2, 0))])
def test_arc_lengths_are_those_of_a_graded_quadrature(ctrl):
    pts = np.array(ctrl, dtype=float)
    want = _reference_length(*pts)
    assert VERIFY._quad_lengths(pts[None])[0] == pytest.approx(want, rel=1e-12)
    assert VERIFY._quad_length(*pts) == pytest.approx(want, rel=1e-12)


def test_a_straight_arc_is_as_long_as_its_chord():
    # p1 the midpoint: |B'| is constant and the quadratic in t degenerate (dd = 0).
    pts = np.array([[0.0, 0.0], [1.5, 2.0], [3.0, 4.0]])
    assert VERIFY._quad_length(*pts) == pytest.approx(5.0, rel=1e-14)
    assert VERIFY._quad_lengths(pts[None])[0] == pytest.approx(5.0, rel=1e-14)


@pytest.mark.parametrize("ctrl", ARCS)
def test_ordinary_arcs_need_no_adaptive_quadrature(monkeypatch, ctrl):
    # Split at the slowest point, the two Gauss rules agree on every arc but the
    # sharpest: the adaptive rule is a fallback, not the way lengths are measured.
    def refuse(*args):
        raise AssertionError("the adaptive rule was called")

    monkeypatch.setattr(VERIFY, "_quad_length", refuse)
    pts = np.array(ctrl, dtype=float)
    assert VERIFY._quad_lengths(pts[None])[0] == pytest.approx(_reference_length(*pts), rel=1e-12)


@pytest.mark.parametrize("ctrl", SHARP)
def test_a_sharp_arc_is_measured_again_by_the_adaptive_rule(monkeypatch, ctrl):
    calls = []
    adaptive = VERIFY._quad_length
    monkeypatch.setattr(VERIFY, "_quad_length", lambda *p: calls.append(1) or adaptive(*p))
    pts = np.array(ctrl, dtype=float)
    assert VERIFY._quad_lengths(pts[None])[0] == pytest.approx(_reference_length(*pts), rel=1e-12)
    assert calls == [1]


# --- plans: building them ------------------------------------------------------------

from tests.unit.test_verify_corruption import _feature, _plan, _quad  # noqa: E402


def _kinds(request, plan):
    return sorted({v.kind for v in nipath.verify(request, plan).violations})


# --- splitting: a doubtful chord is halved, each half with a quarter of its error ------

#: The arc x = 16 t, y = 16 t (1 - t): chords of 1/8 of it have error 1/16, their
#: halves 1/64.  At t = 0.4 (no chord's end at any depth below 5) the arc is 0.04 off
#: its first chord [3/8, 1/2] and 0.015 off that chord's first half [3/8, 7/16]: a half
#: whose error were taken ten times too small would be clear of what touches the arc
#: there, though the arc runs through it.
BULGE = ((0.0, 0.0), (8.0, 8.0), (16.0, 0.0))
AT = (6.4, 3.84)  # B(0.4)


def _bulge_request(what):
    req = {
        "map": {"obstacles": []},
        "robots": [{"id": "a", "source": [0, 0], "destination": [16, 0]}],
    }
    x, y = AT
    if what == "obstacle":
        req["map"]["obstacles"] = [[[x - 0.01, y - 0.005], [x + 0.01, y - 0.005],
                                    [x + 0.01, y + 0.005], [x - 0.01, y + 0.005]]]  # fmt: skip
    elif what == "standing":
        req["robots"].append({"id": "s", "source": [x, y], "destination": [x, y + 5]})
    else:
        req["robots"].append({"id": "b", "source": [x, y + 5], "destination": [x, y]})
    return req


def _bulge_plan(what):
    feats = [_feature("a", [_quad(*BULGE)])]
    if what == "standing":
        feats.append(_feature("s"))
    elif what == "path":
        x, y = AT
        feats.append(_feature("b", [{"type": "line", "points": [[x, y + 5], [x, y]]}]))
    return _plan(*feats)


@pytest.mark.parametrize(
    ("what", "kind"), [("obstacle", "obstacle"), ("standing", "standing"), ("path", "crossing")]
)
def test_an_arc_through_something_between_the_ends_of_its_chords_is_rejected(what, kind):
    x, y = AT
    t = 0.4
    assert np.allclose(((1 - t) ** 2 * np.array(BULGE[0]) + 2 * t * (1 - t) * np.array(BULGE[1])
                        + t**2 * np.array(BULGE[2])), (x, y))  # fmt: skip
    assert kind in _kinds(_bulge_request(what), _bulge_plan(what))


def _bulge_clear(what):
    """The same scene with the thing moved 0.015 up, off the arc.

    The first chord [3/8, 1/2] is still doubtful (about 0.055 off, error 1/16), its
    first half clear (about 0.03 off, error 1/64): the plan passes after one split.
    """
    req = _bulge_request(what)
    shift = 0.015
    if what == "obstacle":
        req["map"]["obstacles"] = [[[px, py + shift] for px, py in req["map"]["obstacles"][0]]]
    else:
        req["robots"][1]["source"][1] += shift
        req["robots"][1]["destination"][1] += shift
    plan = _bulge_plan(what)
    if what == "path":
        x, y = AT
        line = {"type": "line", "points": [[x, y + 5 + shift], [x, y + shift]]}
        plan = _plan(plan["features"][0], _feature("b", [line]))
    return req, plan


@pytest.mark.parametrize("what", ["obstacle", "standing", "path"])
def test_an_arc_clear_of_the_same_thing_is_certified(what):
    assert _kinds(*_bulge_clear(what)) == []


# --- the split budget: a doubt resolved in the last round passes, one round later fails


def _facing(excess):
    """Two point robots on arcs that bulge towards each other, ``(1 + excess) tol`` apart.

    No bounds: the scale is that of the robots (16), ``tol.separation`` 1.6e-8.  Each
    round of the separation check halves the larger of the two chords of a pair.
    """
    tol = 1.6e-8
    d = tol * (1.0 + excess)
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [16, 0]},
            {"id": "b", "source": [0, 8 + d], "destination": [16, 8 + d]},
        ],
    }
    plan = _plan(
        _feature("a", [_quad((0, 0), (8, 8), (16, 0))]),
        _feature("b", [_quad((0, 8 + d), (8, d), (16, 8 + d))]),
    )
    assert nipath.load_problem(req).tolerance.separation == tol
    return req, plan


#: The steep arc x = 16 t, y = 3.2e9 t (1 - t): near its start (x = y / 2e8) its
#: chords are so bent that something 1e-8 to 1e-7 off it is resolved only after 22
#: to 26 rounds of halving (one chord's error a quarter each round).
STEEP = ((0.0, 0.0), (8.0, 1.6e9), (16.0, 0.0))


def _steep(what, offset):
    x = 10.0 / 2e8 + offset  # right of the arc where it crosses y = 10
    req = {
        "map": {"obstacles": []},
        "robots": [{"id": "a", "source": [0, 0], "destination": [16, 0]}],
    }
    feats = [_feature("a", [_quad(*STEEP)])]
    if what == "obstacle":
        req["map"]["obstacles"] = [[[x, 10], [x + 1, 10], [x + 1, 11], [x, 11]]]
    else:
        req["robots"].append({"id": "s", "source": [x, 10.0], "destination": [5, 5]})
        feats.append(_feature("s"))
    assert nipath.load_problem(req).tolerance.separation == 1.6e-8
    return req, _plan(*feats)


# (scene, rounds it needs): measured by raising _MAX_SPLITS from 1 until it passes.
LAST_ROUND = [
    ("separation", lambda: _facing(0.5)),
    ("obstacle", lambda: _steep("obstacle", 5e-8)),
    ("standing", lambda: _steep("standing", 1e-7)),
]
ONE_ROUND_LATE = [
    ("separation", lambda: _facing(0.3)),
    ("obstacle", lambda: _steep("obstacle", 1e-8)),
    ("standing", lambda: _steep("standing", 5e-8)),
]


@pytest.mark.parametrize(("check", "scene"), LAST_ROUND, ids=[c for c, _ in LAST_ROUND])
def test_a_doubt_resolved_in_the_last_round_of_splitting_is_certified(monkeypatch, check, scene):
    assert VERIFY._MAX_SPLITS == 24
    req, plan = scene()
    assert _kinds(req, plan) == []
    # It takes every round: with one fewer the doubt is unresolved, and rejected.
    monkeypatch.setattr(VERIFY, "_MAX_SPLITS", 23)
    want = {"separation": "crossing", "obstacle": "obstacle", "standing": "standing"}[check]
    assert _kinds(req, plan) == [want]


@pytest.mark.parametrize(("check", "scene"), ONE_ROUND_LATE, ids=[c for c, _ in ONE_ROUND_LATE])
def test_a_doubt_the_budget_leaves_unresolved_is_rejected(monkeypatch, check, scene):
    # The plan is good (it passes with one more round), but "unresolved" must never
    # mean "clear": when the rounds run out the doubt is a violation.
    req, plan = scene()
    want = {"separation": "crossing", "obstacle": "obstacle", "standing": "standing"}[check]
    assert _kinds(req, plan) == [want]
    monkeypatch.setattr(VERIFY, "_MAX_SPLITS", 25)
    assert _kinds(req, plan) == []


@pytest.mark.parametrize(
    ("what", "kind"), [("obstacle", "obstacle"), ("standing", "standing"), ("path", "crossing")]
)
def test_doubts_past_the_pending_cap_are_rejected_unexamined(monkeypatch, what, kind):
    # The clear scenes above need their first half-chords split; with no room for any
    # pending half, the doubt is a violation, not a pass.
    req, plan = _bulge_clear(what)
    assert _kinds(req, plan) == []
    monkeypatch.setattr(VERIFY, "_MAX_PENDING", 0)
    assert _kinds(req, plan) == [kind]


# --- the verdict and its violations ----------------------------------------------------


def test_a_verdict_and_its_violations_are_frozen_values():
    import dataclasses

    v = VERIFY.Violation("a", "gap", "x")
    verdict = VERIFY.Verdict((v,))
    for obj, name in ((v, "kind"), (verdict, "violations")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, None)
        assert not hasattr(obj, "__dict__")  # slots: no per-instance dict
    assert not verdict.ok and VERIFY.Verdict(()).ok


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_an_obstacle_violation_says_which_promise_it_breaks(radius):
    req = {
        "map": {"obstacles": [[[8, -1], [12, -1], [12, 1], [8, 1]]]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [20, 0]}],
        "robot_radius": radius,
    }
    plan = _plan(_feature("a", [{"type": "line", "points": [[0, 0], [20, 0]]}]))
    found = [v for v in nipath.verify(req, plan).violations if v.kind == "obstacle"]
    want = (
        "comes closer than robot_radius 0.5 to an obstacle"
        if radius
        else "enters the interior of an obstacle"
    )
    assert [v.detail for v in found] == [want]


def test_a_feature_for_the_wrong_robot_is_only_a_structure_violation():
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [10, 0]},
            {"id": "b", "source": [0, 5], "destination": [10, 5]},
        ],
    }
    # b's feature in a's place: its path is not checked against a's ends.
    plan = _plan(
        _feature("b", [{"type": "line", "points": [[0, 5], [10, 5]]}]),
        _feature("b", [{"type": "line", "points": [[0, 5], [10, 5]]}]),
    )
    assert _kinds(req, plan) == ["structure"]


@pytest.mark.parametrize(("wave", "ok"), [(0, False), (-1, False), (1, True), (2, True)])
def test_a_wave_is_an_integer_from_one(wave, ok):
    req = {
        "map": {"obstacles": []},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
    }
    plan = _plan(_feature("a", [{"type": "line", "points": [[0, 0], [10, 0]]}], wave=wave))
    assert _kinds(req, plan) == ([] if ok else ["structure"])


@pytest.mark.parametrize("s", [1.0, 1.0 / 16])
def test_a_quadratic_doubling_back_is_fine_without_a_turning_radius(s):
    # With R = 0 a path is a polyline and may reverse; an arc driving out and back
    # along one line is such a reversal.  (At 1/16 its legs' dot product is 1/8.)
    req = {
        "map": {"obstacles": []},
        "robots": [{"id": "a", "source": [0, 0], "destination": [4 * s, 0]}],
        "turning_radius": 0.0,
    }
    plan = _plan(_feature("a", [_quad((0, 0), (8 * s, 0), (4 * s, 0))]))
    assert _kinds(req, plan) == []
    req["turning_radius"] = 1.0
    assert "kink" in _kinds(req, plan)


def test_a_first_round_doubt_just_above_the_floor_is_split_not_rejected():
    # A nearly straight arc (0, 0), (8, h), (16, 0) whose first chords have an error of
    # 2e-8, between the floor tol / 4 = 4e-9 and ten times it; a point robot stands
    # 1.5 tolerances outside it at t = 3/8, the end of a chord (the gap is one
    # tolerance).  The chords beside it are doubtful in the first round, and their
    # halves (error 5e-9) clear: a floor ten times too high would reject them unsplit.
    h = 2.56e-6
    ctrl = ((0.0, 0.0), (8.0, h), (16.0, 0.0))
    p0, p1, p2 = (np.array(p) for p in ctrl)
    t = 0.375
    at = (1 - t) ** 2 * p0 + 2 * t * (1 - t) * p1 + t**2 * p2
    d = 2 * (1 - t) * (p1 - p0) + 2 * t * (p2 - p1)
    out = np.array([-d[1], d[0]]) / np.hypot(*d)
    if out @ (p0 - 2 * p1 + p2) > 0:  # away from the bend
        out = -out
    tol = 1.6e-8

    def kinds(offset):
        req = {
            "map": {"obstacles": []},
            "robots": [
                {"id": "a", "source": [0, 0], "destination": [16, 0]},
                {"id": "s", "source": (at + offset * out).tolist(), "destination": [8.0, 8.0]},
            ],
        }
        assert nipath.load_problem(req).tolerance.separation == tol
        return _kinds(req, _plan(_feature("a", [_quad(*ctrl)]), _feature("s")))

    assert kinds(tol + 8e-9) == []
    assert kinds(tol - 4e-9) == ["standing"]


_COMMITTED_LINE = {"type": "line", "points": [[10.0, 0.5], [10.0, 9.5]]}


@pytest.mark.parametrize(
    ("radius", "spot", "safe"),
    [
        (0.3, [10.5, 7], False),
        (0.3, [10.7, 7], True),
        (0.0, [10, 7], False),
        (0.0, [10.01, 7], True),
    ],
)
def test_a_committed_robot_keeps_the_separation_from_a_parked_one(radius, spot, safe):
    # A committed robot waits for no one: it must keep the separation (0.6, or for
    # point robots the tolerance) from a robot parked beside its way, here 0.5 off it
    # (0.7: clear), or for point robots on it (0.01: clear).
    req = {
        "map": {"obstacles": [], "bounds": [0, 0, 20, 10]},
        "strategy": "timed",
        "robot_radius": radius,
        "robots": [{"id": "a", "source": [1, 1], "destination": [4, 1]}],
        "committed": [{"id": "c", "segments": [_COMMITTED_LINE], "distance": 0.0, "waits": []}],
        "parked": [{"id": "p", "position": spot}],
    }
    summary = nipath.plan_json(req)["summary"]
    assert summary["verified"] is safe
    if not safe:
        assert [(v["robot_id"], v["kind"]) for v in summary["violations"]] == [("c", "standing")]


@pytest.mark.parametrize(
    ("short", "kinds"), [(0.96, []), (0.98, ["time_collision"]), (0.995, ["time_collision"])]
)
def test_a_timing_doubt_finer_than_the_resolution_is_rejected(short, kinds):
    # tests/unit/test_verify_time.py's crossing: A holds at 8.5 until B is at 11 - short
    # tol, the closest approach 1 - short tol against the gap 1 - tol.  Keeping the
    # separation by 0.04 tol is resolved; by 0.02 tol or less the cells that would tell
    # reach the time check's resolution (tol.separation / 8 of arc length) first, and
    # the doubt is rejected, as when the split budget runs out: never "clear" unshown.
    from tests.unit.test_verify_time import _plan as _timed_plan
    from tests.unit.test_verify_time import _request as _timed_request

    problem = nipath.load_problem(_timed_request())
    tol = problem.tolerance.separation
    plan = _timed_plan(a_waits=({"at": 8.5, "robot_id": "B", "distance": 11.0 - short * tol},))
    assert _kinds(problem, plan) == kinds


@pytest.mark.parametrize("y", [1.249804704100825, 1.2498047043627594, 1.249804704610142])
def test_two_arcs_just_outside_the_gap_are_split_the_first_on_ties_and_certified(y):
    # Two point robots on arcs that bulge towards each other, 1.02 to 1.05 tolerances
    # apart (measured on a zooming grid of the curves: 1.0216, 1.0377, 1.0529), inside
    # the zone where the separation check may give up (errors below tol / 4).  a's
    # chords have four times b's error: once a's is halved they tie, exactly (dyadic
    # coordinates), and again every second round.  Halving the first chord of a pair on
    # a tie (a's), as the first round does, resolves these; halving b's leaves a doubt
    # (a false "crossing").  Both orders are sound (a pair is dropped only when its
    # chords' distance shows it clear); this pins the precision of the one in use.
    assert (y * 2.0**36).is_integer()
    req = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [16, 0]},
            {"id": "b", "source": [0.25, y], "destination": [16.25, y]},
        ],
    }
    plan = _plan(
        _feature("a", [_quad((0, 0), (8, 2), (16, 0))]),
        _feature("b", [_quad((0.25, y), (8.25, y - 0.5), (16.25, y))]),
    )
    assert _kinds(req, plan) == []
