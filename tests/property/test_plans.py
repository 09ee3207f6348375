"""Invariants of whole plans on random problems, with the verifier as the oracle."""

import copy

import numpy as np
import orjson
import pytest
from hypothesis import assume, given, settings
from shapely.geometry import Polygon

import nipath
from tests.scenes import brute_force_length, convex_scenes


def strip_timings(body):
    body = copy.deepcopy(body)
    body["summary"].pop("timings_ms")
    return body


@given(convex_scenes())
def test_every_plan_passes_the_verifier(body):
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    assert out["summary"]["planned"] + out["summary"]["discarded"] == len(body["robots"])
    for feat, robot in zip(out["features"], body["robots"], strict=True):
        props = feat["properties"]
        assert feat["id"] == robot["id"]
        if props["status"] == "planned":
            assert props["reason"] is None and feat["geometry"]["type"] == "LineString"
            assert props["attempts"] <= props["attempt_budget"]
            if body["smoothing"] == "curvature" and props["min_turn_radius"] is not None:
                assert props["min_turn_radius"] >= body["turning_radius"] * (1 - 1e-9)
        else:
            assert props["reason"] in {"no_path", "attempts_exhausted", "turning_radius_unmet"}
            assert feat["geometry"] is None


@given(convex_scenes())
def test_first_robot_gets_the_true_shortest_path_on_a_first_success(body):
    out = nipath.plan_json(body)
    first = next(f for f in out["features"] if f["properties"]["priority"] == 0)
    props = first["properties"]
    assume(props["status"] == "planned" and props["attempts"] == 1)
    i = [r["id"] for r in body["robots"]].index(first["id"])
    ref = np.array(props["reference_path"])
    got = float(np.sum(np.hypot(*np.diff(ref, axis=0).T)))
    assert got == pytest.approx(brute_force_length(body, i), rel=1e-9, abs=1e-9)
    if body["turning_radius"] == 0:
        assert props["length"] == pytest.approx(got, rel=1e-12)


@settings(max_examples=15)
@given(convex_scenes())
def test_same_request_same_bytes(body):
    a = orjson.dumps(strip_timings(nipath.plan_json(copy.deepcopy(body))))
    b = orjson.dumps(strip_timings(nipath.plan_json(copy.deepcopy(body))))
    assert a == b


def planned(out):
    return [i for i, f in enumerate(out["features"]) if f["properties"]["status"] == "planned"]


def kinds(body, out):
    return {v.kind for v in nipath.verify(body, out).violations}


@given(convex_scenes())
def test_verifier_rejects_a_missed_destination(body):
    out = nipath.plan_json(body)
    assume(planned(out))
    segs = out["features"][planned(out)[0]]["properties"]["segments"]
    segs[-1]["points"][-1][0] += 0.5
    assert "endpoint" in kinds(body, out)


@given(convex_scenes(radii=(0.5, 2.0)))
def test_verifier_rejects_a_kink(body):
    out = nipath.plan_json(body)
    assume(planned(out))
    props = out["features"][planned(out)[0]]["properties"]
    line = next(k for k, s in enumerate(props["segments"]) if s["type"] == "line")
    a, b = (np.array(p) for p in props["segments"][line]["points"])
    mid = (a + b) / 2 + 1e-3 * np.array([-(b - a)[1], (b - a)[0]])
    props["segments"][line : line + 1] = [
        {"type": "line", "points": [a.tolist(), mid.tolist()]},
        {"type": "line", "points": [mid.tolist(), b.tolist()]},
    ]
    assert "kink" in kinds(body, out)


@given(convex_scenes(radii=(0.5, 2.0), smoothings=("curvature",)))
def test_verifier_rejects_an_arc_tighter_than_r(body):
    out = nipath.plan_json(body)
    arcs = [
        (i, k)
        for i in planned(out)
        for k, s in enumerate(out["features"][i]["properties"]["segments"])
        if s["type"] == "quadratic"
    ]
    assume(arcs)
    i, k = arcs[0]
    segs = out["features"][i]["properties"]["segments"]
    p0, p1, p2 = (np.array(p) for p in segs[k]["points"])
    # Shrinking both legs by f about p1 scales the arc, and every radius on it, by f:
    # pick f so that the arc turns at half the turning radius at its tightest (an arc
    # of a shared circle can be far wider than R, so halving the legs is not enough).
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    d1 = 2 * ((1 - t) * (p1 - p0) + t * (p2 - p1))
    d2 = 2 * (p2 - 2 * p1 + p0)
    radius = np.min(np.hypot(*d1.T) ** 3 / abs(d1[:, 0] * d2[1] - d1[:, 1] * d2[0]))
    f = min(0.5, 0.5 * body["turning_radius"] / radius)
    q0, q2 = p1 + f * (p0 - p1), p1 + f * (p2 - p1)  # same tangents, shorter legs
    segs[k : k + 1] = [
        {"type": "line", "points": [p0.tolist(), q0.tolist()]},
        {"type": "quadratic", "points": [q0.tolist(), p1.tolist(), q2.tolist()]},
        {"type": "line", "points": [q2.tolist(), p2.tolist()]},
    ]
    assert "curvature" in kinds(body, out)


@given(convex_scenes())
def test_verifier_rejects_an_incursion(body):
    assume(body["map"]["obstacles"])
    out = nipath.plan_json(body)
    assume(planned(out))
    i = planned(out)[0]
    robot = body["robots"][i]
    c = list(Polygon(body["map"]["obstacles"][0]).representative_point().coords[0])
    out["features"][i]["properties"]["segments"] = [
        {"type": "line", "points": [robot["source"], c]},
        {"type": "line", "points": [c, robot["destination"]]},
    ]
    assert "obstacle" in kinds(body, out)


@given(convex_scenes(max_robots=4))
def test_verifier_rejects_a_crossing(body):
    out = nipath.plan_json(body)
    assume(len(planned(out)) >= 2)
    i, j = planned(out)[:2]
    other = out["features"][i]["properties"]["segments"][0]["points"]
    meet = ((np.array(other[0]) + np.array(other[-1])) / 2).tolist()
    robot = body["robots"][j]
    out["features"][j]["properties"]["segments"] = [
        {"type": "line", "points": [robot["source"], meet]},
        {"type": "line", "points": [meet, robot["destination"]]},
    ]
    assert "crossing" in kinds(body, out)


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_a_robot_goes_around_one_square(radius):
    body = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": radius,
    }
    out = nipath.plan_json(body)
    props = out["features"][0]["properties"]
    assert props["status"] == "planned" and props["attempts"] == 1
    assert out["summary"]["verified"]
    assert props["length"] >= 2 * np.hypot(4, 1) + 2 - 1e-9


@given(convex_scenes(footprints=True))
def test_footprints_keep_their_distances(body):
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    # an independent look at the separations the verifier certified
    import shapely

    sep = 2 * body["robot_radius"] + body["clearance"]
    lines = {
        f["id"]: shapely.LineString(f["geometry"]["coordinates"])
        for f in out["features"]
        if f["geometry"]
    }
    union = shapely.unary_union([Polygon(o) for o in body["map"]["obstacles"]])
    chord = out["summary"]["chord_error"]
    for rid, line in lines.items():
        if not union.is_empty:
            assert line.distance(union) >= body["robot_radius"] - chord - 1e-6, rid
    ids = sorted(lines)
    for a in range(len(ids)):
        for b in range(a + 1, len(ids)):
            assert lines[ids[a]].distance(lines[ids[b]]) >= sep - 2 * chord - 1e-6


def test_verifier_rejects_paths_closer_than_the_footprints_allow():
    body = {
        "map": {"obstacles": []},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [10, 0]},
            {"id": "b", "source": [0, 4], "destination": [10, 4]},
        ],
        "robot_radius": 1.0,
        "clearance": 0.5,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["verified"] and out["summary"]["planned"] == 2
    # bend b to within 2.2 of a: less than 2 * 1.0 + 0.5
    out["features"][1]["properties"]["segments"] = [
        {"type": "line", "points": [[0, 4], [5, 2.2]]},
        {"type": "line", "points": [[5, 2.2], [10, 4]]},
    ]
    assert "crossing" in {v.kind for v in nipath.verify(body, out).violations}
    with pytest.raises(nipath.InputError, match="2 \\* robot_radius \\+ clearance"):
        nipath.plan_json({**body, "clearance": 2.5})
