"""Motion timing: closed-form lines, limits on random plans, waves, validation."""

import copy
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

import nipath
from nipath.cli import demo_request
from nipath.geometry import quad_length, quad_min_radius
from nipath.motion import (
    CAP_LOSS,
    Motion,
    add_timing,
    parse_motion,
    pieces_from_segments,
    speed_profile,
    timing,
)
from nipath.pieces import Piece
from tests.scenes import convex_scenes, request, square

# Gauss-Legendre nodes for the test's own arc lengths (|B'| is smooth on a sub-interval).
GL_X, GL_W = np.polynomial.legendre.leggauss(16)


def line(x0, y0, x1, y1):
    return Piece("line", np.array([[x0, y0], [x1, y1]], dtype=float))


def trapezoid_time(s, length, vmax, a, d):
    """Closed form: time to reach s on a line of ``length`` from rest to rest."""
    peak = min(vmax, math.sqrt(2 * a * d * length / (a + d)))
    s1 = peak * peak / (2 * a)
    s2 = length - peak * peak / (2 * d)
    if s <= s1:
        return math.sqrt(2 * s / a)
    t1 = peak / a
    if s <= s2:
        return t1 + (s - s1) / peak
    t2 = t1 + (s2 - s1) / peak
    return t2 + (peak - math.sqrt(max(0.0, 2 * d * (length - s)))) / d


@pytest.mark.parametrize(
    ("length", "vmax", "a", "d"),
    [
        (10.0, 2.0, 1.0, 1.0),  # trapezoid: 2 s up, 3 s cruise, 2 s down
        (10.0, 2.0, 0.5, 2.0),  # asymmetric trapezoid
        (1.0, 2.0, 1.0, 1.0),  # triangle: never reaches max_speed
        (3.0, 5.0, 0.3, 1.7),  # asymmetric triangle
    ],
)
def test_a_straight_line_gets_the_closed_form_profile(length, vmax, a, d):
    motion = Motion(vmax, a, d, 1.0)
    profile = speed_profile([line(0, 0, length, 0)], motion)
    peak = min(vmax, math.sqrt(2 * a * d * length / (a + d)))
    expected = peak / a + peak / d + (length - peak**2 / (2 * a) - peak**2 / (2 * d)) / peak
    assert profile.duration == pytest.approx(expected, rel=1e-12)
    s = np.linspace(0, length, 41)
    want = [trapezoid_time(x, length, vmax, a, d) for x in s]
    np.testing.assert_allclose(profile.time_at(s), want, rtol=1e-9, atol=1e-12)
    assert profile.speed_at([0.0, length]).tolist() == [0.0, 0.0]
    assert profile.speed_at(s).max() == pytest.approx(peak, rel=1e-12)


def test_a_line_split_in_pieces_and_scaled_units_gives_the_same_profile():
    one = speed_profile([line(0, 0, 10, 0)], Motion(2.0, 1.0, 1.0, 1.0))
    # The same 10 m in centimetres, cut into three collinear lines.
    parts = [line(0, 0, 300, 0), line(300, 0, 350, 0), line(350, 0, 1000, 0)]
    cm = speed_profile(parts, Motion(2.0, 1.0, 1.0, 1.0, units_per_meter=100.0))
    assert cm.duration == pytest.approx(one.duration, rel=1e-12)
    assert cm.length == pytest.approx(10.0, rel=1e-12)


def test_plan_json_times_a_straight_robot_in_closed_form():
    req = request([], [((0, 0), (30, 40))], motion={"max_speed": 2, "max_accel": 0.5})
    out = nipath.plan_json(req)
    props = out["features"][0]["properties"]
    t = trapezoid_time(50.0, 50.0, 2.0, 0.5, 0.5)
    assert props["times"] == [0.0, pytest.approx(t, rel=1e-12)]
    assert props["duration_s"] == pytest.approx(t, rel=1e-12)
    assert props["start_s"] == 0.0
    assert out["summary"]["makespan_s"] == pytest.approx(t, rel=1e-12)


def test_the_arc_limit_is_met_and_nearly_reached_at_the_tightest_point():
    # A slow corner between two long lines: the lateral limit binds on the arc.
    arc = Piece("quadratic", np.array([[20.0, 0.0], [22.0, 0.0], [22.0, 2.0]]))
    path = [line(0, 0, 20, 0), arc, line(22, 2, 22, 22)]
    motion = Motion(3.0, 1.0, 1.0, 0.5)
    profile = speed_profile(path, motion)
    rho_min = quad_min_radius(*arc.points)
    limit = math.sqrt(motion.max_lateral_accel * rho_min)
    s_apex = 20.0 + quad_length(arc.points[0], arc.points[1], arc.points[2]) / 2
    v_apex = float(profile.speed_at([s_apex])[0])
    assert limit * (1 - CAP_LOSS) <= v_apex <= limit * (1 + 1e-12)
    # Far from the corner it is free to run at max_speed.
    assert profile.speed_at([10.0])[0] == pytest.approx(3.0)


def quad_speed(p, t):
    # |B'(t)| with B' = 2 ((1 - t) (p1 - p0) + t (p2 - p1))
    d = 2 * ((1 - t)[:, None] * (p[1] - p[0]) + t[:, None] * (p[2] - p[1]))
    return np.hypot(d[:, 0], d[:, 1])


def quad_radius(p, t):
    d1 = 2 * ((1 - t)[:, None] * (p[1] - p[0]) + t[:, None] * (p[2] - p[1]))
    d2 = 2 * (p[2] - 2 * p[1] + p[0])
    cross = np.abs(d1[:, 0] * d2[1] - d1[:, 1] * d2[0])
    speed = np.hypot(d1[:, 0], d1[:, 1])
    with np.errstate(divide="ignore"):
        return np.where(cross > 0, speed**3 / cross, np.inf)


def dense_samples(pieces, per_piece=200):
    """Arc lengths (by Gauss-Legendre, independent of nipath) and radii at the samples."""
    s, rho, offset = [0.0], [np.inf], 0.0
    for piece in pieces:
        t = np.linspace(0, 1, per_piece + 1)
        p = piece.points
        if piece.kind == "line":
            seg = np.full(per_piece, math.dist(p[0], p[1]) / per_piece)
            r = np.full(per_piece, np.inf)
        else:
            a, b = t[:-1], t[1:]
            nodes = (a[:, None] + b[:, None]) / 2 + (b - a)[:, None] / 2 * GL_X[None, :]
            vals = quad_speed(p, nodes.ravel()).reshape(nodes.shape)
            seg = (vals * GL_W[None, :]).sum(axis=1) * (b - a) / 2
            r = quad_radius(p, t[1:])
            rho[-1] = min(rho[-1], float(quad_radius(p, t[:1])[0]))
        s.extend(offset + np.cumsum(seg))
        rho.extend(r)
        offset = s[-1]
    return np.array(s), np.array(rho)


def dense_points(pieces, per_piece):
    """The points of :func:`dense_samples`, in the same order."""
    out = [pieces[0].points[0][None, :]]
    t = np.linspace(0, 1, per_piece + 1)[1:, None]
    for piece in pieces:
        p = piece.points
        if piece.kind == "line":
            out.append(p[0] + t * (p[1] - p[0]))
        else:
            out.append((1 - t) ** 2 * p[0] + 2 * (1 - t) * t * p[1] + t * t * p[2])
    return np.concatenate(out)


def check_limits(pieces, motion, times_from_response=None, coords=None):
    profile = speed_profile(pieces, motion)
    upm = motion.units_per_meter
    s_map, rho_map = dense_samples(pieces)
    s, rho = s_map / upm, rho_map / upm
    t = profile.time_at(s)
    dt, ds = np.diff(t), np.diff(s)
    assert np.all(dt > 0), "times must increase"
    mean = ds / dt
    # Sample intervals can be microseconds long, where a few ulps of the clock (about
    # 1e-14 s at t = 30 s) are a part in 1e8 of dt: each check allows that much, no more.
    eps_t = 8 * np.spacing(max(float(t.max()), 1.0))
    assert np.all(ds <= motion.max_speed * (dt + 2 * eps_t) * (1 + 1e-9))
    # A mean over an interval is at most the largest speed in it, and the speed is at
    # most sqrt(a_lat * rho) pointwise; rho is largest at an end of a parameter interval.
    rho_hi = np.maximum(rho[:-1], rho[1:])
    lateral = mean**2 / rho_hi
    assert lateral.max() <= motion.max_lateral_accel * (1 + 1e-6)
    # Twice the second divided difference of s(t) is a weighted mean of s'' over the
    # three samples: it lies within [-max_decel, max_accel].
    acc = 2 * np.diff(mean) / (t[2:] - t[:-2])
    # The clock's ulps put an error of about 2 * mean * eps_t / dt into each mean speed.
    noise = 8 * mean.max() * eps_t / np.minimum(dt[:-1], dt[1:]) / (t[2:] - t[:-2])
    assert np.all(acc <= motion.max_accel * (1 + 1e-4) + 1e-9 + noise)
    assert np.all(acc >= -motion.max_decel * (1 + 1e-4) - 1e-9 - noise)
    assert profile.speed_at([0.0, profile.length]).tolist() == [0.0, 0.0]
    if times_from_response is not None:
        tr = np.array(times_from_response)
        xy = np.array(coords)
        chord = np.hypot(*np.diff(xy, axis=0).T) / upm
        assert tr[0] == 0.0 and np.all(np.diff(tr) > 0)
        assert tr[-1] == pytest.approx(profile.duration, rel=1e-12)
        # A chord is no longer than its arc: the mean speed along it cannot exceed the top.
        # Coordinates are rounded to 6 decimals of a map unit, so a chord is off by up to
        # sqrt(2) * 1e-6 units, which is 1.5e-6 / units_per_meter metres.
        slack = 1.5e-6 / upm
        assert np.all(chord <= motion.max_speed * np.diff(tr) * (1 + 1e-9) + slack)


motions = st.builds(
    Motion,
    max_speed=st.floats(0.2, 5.0),
    max_accel=st.floats(0.05, 3.0),
    max_decel=st.floats(0.05, 3.0),
    max_lateral_accel=st.floats(0.05, 3.0),
    units_per_meter=st.sampled_from([1.0, 10.0, 0.5]),
)


@settings(max_examples=25, deadline=None)
@given(convex_scenes(radii=(0.5, 2.0, 5.0)), motions)
def test_random_plans_keep_every_limit(body, motion):
    body["motion"] = {
        "max_speed": motion.max_speed,
        "max_accel": motion.max_accel,
        "max_decel": motion.max_decel,
        "max_lateral_accel": motion.max_lateral_accel,
        "units_per_meter": motion.units_per_meter,
    }
    out = nipath.plan_json(body)
    planned = [f for f in out["features"] if f["properties"]["status"] == "planned"]
    assume(planned)
    for feat in planned:
        props = feat["properties"]
        pieces = pieces_from_segments(props["segments"])
        check_limits(pieces, motion, props["times"], feat["geometry"]["coordinates"])
        assert len(props["times"]) == len(feat["geometry"]["coordinates"])
        # Aligned: each time is when the robot passes that coordinate.  Where it is along
        # the path is found here by matching it to the nearest of dense exact samples.
        s_dense, _ = dense_samples(pieces, per_piece=2000)
        xy_dense = dense_points(pieces, per_piece=2000)
        _, match = cKDTree(xy_dense).query(np.array(feat["geometry"]["coordinates"]))
        assert np.all(np.diff(match) > 0)
        profile = speed_profile(pieces, motion)
        np.testing.assert_allclose(
            props["times"],
            profile.time_at(s_dense[match] / motion.units_per_meter),
            rtol=1e-3,
            atol=1e-3 * profile.duration,
        )
    for feat in out["features"]:
        if feat["properties"]["status"] != "planned":
            assert feat["properties"]["times"] is None
            assert feat["properties"]["duration_s"] is None


def test_a_tight_corner_keeps_every_limit():
    arc = Piece("quadratic", np.array([[5.0, 0.0], [6.0, 0.0], [6.0, 0.3]]))
    check_limits([line(0, 0, 5, 0), arc, line(6, 0.3, 6, 9)], Motion(4.0, 2.0, 0.7, 0.2))


def demo_with(**motion):
    req = demo_request()
    req["motion"] = {"max_speed": 1.5, "max_accel": 0.5, **motion}
    return req


def test_without_waits_waves_start_when_the_previous_wave_has_arrived():
    out = nipath.plan_json(demo_with())
    planned = [f for f in out["features"] if f["properties"]["status"] == "planned"]
    assert len(planned) >= 3
    # Put the planned robots into three waves by hand (whatever the planner does), in a
    # body without waits (as an older client's).
    for k, feat in enumerate(planned):
        feat["properties"]["wave"] = 1 + k % 3
        del feat["properties"]["waits"]
    add_timing(out, parse_motion({"max_speed": 1.5, "max_accel": 0.5}))
    props = [f["properties"] for f in planned]
    end = {
        w: max(p["start_s"] + p["duration_s"] for p in props if p["wave"] == w) for w in (1, 2, 3)
    }
    for p in props:
        assert p["start_s"] == {1: 0.0, 2: end[1], 3: end[2]}[p["wave"]]
    assert end[1] < end[2] < end[3]
    assert out["summary"]["makespan_s"] == end[3]


def test_without_waves_every_robot_starts_at_zero():
    out = nipath.plan_json(demo_with())
    planned = [f["properties"] for f in out["features"] if f["properties"]["status"] == "planned"]
    if all(p.get("wave") in (None, 1) for p in planned):
        assert {p["start_s"] for p in planned} == {0.0}
        assert out["summary"]["makespan_s"] == max(p["duration_s"] for p in planned)
    else:  # the planner made waves itself: the waits order them
        check_starts_follow_the_waits(out)


MOTION_OF_TEST = Motion(1.5, 0.5, 0.5, 1.0)


def check_starts_follow_the_waits(out):
    feats = {f["id"]: f["properties"] for f in out["features"]}
    planned = {k: p for k, p in feats.items() if p["status"] == "planned"}
    for p in planned.values():
        at_start = [w for w in p["waits"] if w["at"] == 0.0]
        if not at_start:
            assert p["start_s"] == 0.0  # a robot that may leave does
            continue
        reached = []
        for w in at_start:
            o = planned[w["robot_id"]]
            if w["distance"] >= o["length"]:
                reached.append(o["start_s"] + o["duration_s"])
            else:  # part way: while it drives
                reached.append(None)
                assert o["start_s"] <= p["start_s"]
        known = [t for t in reached if t is not None]
        assert p["start_s"] >= max(known, default=0.0) - 1e-9
        if all(t is not None for t in reached):
            assert p["start_s"] == pytest.approx(max(known))
        # holds part way or not, it takes at least as long as its profile alone
        alone = speed_profile(pieces_from_segments(p["segments"]), MOTION_OF_TEST).duration
        assert p["duration_s"] >= alone * (1 - 1e-12)
    ends = [p["start_s"] + p["duration_s"] for p in planned.values()]
    assert out["summary"]["makespan_s"] == pytest.approx(max(ends))


@pytest.mark.parametrize("strategy", ["thesis", "lanes"])
def test_wave_robots_start_when_the_robots_they_wait_for_arrive(strategy):
    from nipath.scenarios import aisles

    req = {
        **aisles(20, 24, seed=0).request,
        "waves": True,
        "strategy": strategy,
        "motion": {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.5, "max_lateral_accel": 1.0},
    }
    out = nipath.plan_json(req)
    assert out["summary"]["waves"] > 1 and out["summary"]["verified"]
    assert any(w["at"] > 0 for f in out["features"] for w in f["properties"]["waits"])
    check_starts_follow_the_waits(out)
    # Robots that wait for nobody start at once, whatever their wave.
    props = [f["properties"] for f in out["features"] if f["properties"]["status"] == "planned"]
    assert any(p["wave"] > 1 and p["start_s"] == 0.0 for p in props) or all(
        p["waits"] for p in props if p["wave"] > 1
    )
    # and the waits' schedule is never later than the wave rule's
    old = copy.deepcopy(out)
    for f in old["features"]:
        del f["properties"]["waits"]
    rule = timing(old, parse_motion(req["motion"])).makespan_s
    assert out["summary"]["makespan_s"] <= rule + 1e-9


def test_a_wait_part_way_starts_the_robot_when_the_other_is_there():
    body = {
        "summary": {"chord_error": 0.01},
        "features": [
            {
                "geometry": {"coordinates": [[0, 0], [10, 0]]},
                "properties": {
                    "robot_id": rid,
                    "status": "planned",
                    "segments": [{"type": "line", "points": [[0, y], [10, y]]}],
                    "waits": waits,
                },
            }
            for rid, y, waits in (
                ("a", 0, []),
                ("b", 5, [{"at": 0.0, "robot_id": "a", "distance": 5.0}]),
            )
        ],
    }
    got = timing(body, Motion(1.0, 1.0, 1.0, 1.0))
    a, b = got.robots["a"], got.robots["b"]
    # a reaches 5 (half way) at its half time, by symmetry of its profile
    assert b.start_s == pytest.approx(a.duration_s / 2)
    assert got.makespan_s == pytest.approx(b.start_s + b.duration_s)


def test_timing_does_not_change_its_input_and_is_deterministic():
    out = nipath.plan_json(demo_with())
    before = copy.deepcopy(out)
    a = timing(out, parse_motion({"max_speed": 1.5, "max_accel": 0.5}))
    assert out == before
    b = timing(copy.deepcopy(out), parse_motion({"max_speed": 1.5, "max_accel": 0.5}))
    assert a == b


def test_slower_robots_take_longer():
    fast = nipath.plan_json(demo_with())["summary"]["makespan_s"]
    slow = nipath.plan_json(demo_with(max_lateral_accel=0.05))["summary"]["makespan_s"]
    assert slow > fast


def test_no_motion_no_timing_fields():
    req = demo_with()
    del req["motion"]
    out = nipath.plan_json(req)
    assert "makespan_s" not in out["summary"]
    assert all("times" not in f["properties"] for f in out["features"])


@pytest.mark.parametrize(
    ("motion", "location"),
    [
        ({"max_accel": 1}, "motion.max_speed"),
        ({"max_speed": 1}, "motion.max_accel"),
        ({"max_speed": -1, "max_accel": 1}, "motion.max_speed"),
        ({"max_speed": 1, "max_accel": float("inf")}, "motion.max_accel"),
        ({"max_speed": 1, "max_accel": 1, "max_decel": 0}, "motion.max_decel"),
        ({"max_speed": 1, "max_accel": 1, "max_lateral_accel": "2"}, "motion.max_lateral_accel"),
        ({"max_speed": 1, "max_accel": 1, "units_per_meter": True}, "motion.units_per_meter"),
        ({"max_speed": 1, "max_accel": 1, "max_sped": 1}, "motion.max_sped"),
        ([1, 2], "motion"),
    ],
)
def test_invalid_motion_is_refused_before_planning(monkeypatch, motion, location):
    def no_planning(*args, **kwargs):
        raise AssertionError("planned an invalid request")

    monkeypatch.setattr("nipath.api.plan", no_planning)
    req = request([square(4, -1, 2)], [((0, 0), (10, 0))], motion=motion)
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(req)
    assert err.value.location == location


def test_defaults_of_motion():
    m = parse_motion({"max_speed": 2, "max_accel": 0.5})
    assert (m.max_decel, m.max_lateral_accel, m.units_per_meter) == (0.5, 0.5, 1.0)
    assert parse_motion(None) is None


def _two_lines(wait):
    return {
        "summary": {"chord_error": 0.01},
        "features": [
            {
                "geometry": {"coordinates": [[0, y], [10, y]]},
                "properties": {
                    "robot_id": rid,
                    "status": "planned",
                    "segments": [{"type": "line", "points": [[0, y], [10, y]]}],
                    "waits": waits,
                },
            }
            for rid, y, waits in (("a", 0, []), ("b", 5, [wait]))
        ],
    }


def test_a_hold_part_way_stops_the_robot_there_until_it_is_released():
    # 1 m/s, 1 m/s^2: a reaches 8 m at 1 + 7.5 = 8.5 s.  b drives 3 m and stops (4 s),
    # waits until 8.5 s, then drives the last 7 m (8 s): home at 16.5 s.
    got = timing(_two_lines({"at": 3.0, "robot_id": "a", "distance": 8.0}), Motion(1, 1, 1, 1))
    b = got.robots["b"]
    assert b.start_s == 0.0
    assert b.duration_s == pytest.approx(16.5)
    assert b.times == pytest.approx((0.0, 16.5))
    assert got.makespan_s == pytest.approx(16.5)


def test_a_hold_released_before_the_robot_gets_there_does_not_stop_it():
    # a reaches 1 m at 1.5 s; b would pass 3 m at 3.5 s: no stop, 11 s for 10 m.
    got = timing(_two_lines({"at": 3.0, "robot_id": "a", "distance": 1.0}), Motion(1, 1, 1, 1))
    assert got.robots["b"].duration_s == pytest.approx(11.0)


def test_two_holds_on_one_path_each_stop_the_robot():
    # a reaches 5 m at 5.5 s and 10 m at 11 s.  b: 0-2 m in 3 s, held to 5.5 s; 2-6 m
    # in 5 s, at 6 m at 10.5 s, held to 11 s; 6-10 m in 5 s: home at 16 s.
    body = _two_lines({"at": 2.0, "robot_id": "a", "distance": 5.0})
    body["features"][1]["properties"]["waits"].append(
        {"at": 6.0, "robot_id": "a", "distance": 10.0}
    )
    got = timing(body, Motion(1, 1, 1, 1))
    assert got.robots["b"].duration_s == pytest.approx(16.0)


def test_a_binding_hold_is_reported_with_when_the_robot_stands_there():
    # As above: b stops at 3 m at 4 s and leaves at 8.5 s.
    got = timing(_two_lines({"at": 3.0, "robot_id": "a", "distance": 8.0}), Motion(1, 1, 1, 1))
    ((at, t0, t1),) = got.robots["b"].holds
    assert at == 3.0 and t0 == pytest.approx(4.0) and t1 == pytest.approx(8.5)
    # released before it gets there: no hold
    got = timing(_two_lines({"at": 3.0, "robot_id": "a", "distance": 1.0}), Motion(1, 1, 1, 1))
    assert got.robots["b"].holds == ()
