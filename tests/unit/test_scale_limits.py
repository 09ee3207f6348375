"""Scale and position never change the answer; what floats cannot hold is refused (issue 7)."""

import copy
import json
from pathlib import Path

import pytest

import nipath

DEMO = json.loads((Path(__file__).resolve().parents[2] / "examples" / "demo.json").read_text())


def moved(body, scale, offset):
    b = copy.deepcopy(body)

    def f(p):
        return [p[0] * scale + offset, p[1] * scale + offset]

    b["map"]["obstacles"] = [[f(p) for p in ob] for ob in b["map"]["obstacles"]]
    if b["map"].get("bounds"):
        x0, y0, x1, y1 = b["map"]["bounds"]
        b["map"]["bounds"] = [*f([x0, y0]), *f([x1, y1])]
    for r in b["robots"]:
        r["source"], r["destination"] = f(r["source"]), f(r["destination"])
    for k in ("turning_radius", "robot_radius", "clearance"):
        if k in b:
            b[k] *= scale
    return b


def planned(body):
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    return [f["properties"]["status"] for f in out["features"]]


@pytest.mark.parametrize(
    ("scale", "offset"),
    # 1e80 and 1e-80: the verifier's closed-form radius of a quadratic arc (cubes and
    # squares of its legs) overflowed and underflowed there, a 500 from the service.
    [
        (1, 1e8),
        (1, 1e10),
        (1e-9, 0),
        (1e9, 0),
        (1e-9, 1e-3),
        (1e80, 0),
        (1e-80, 0),
        (1e95, 0),
        (1e-95, 0),
    ],
)
def test_the_demo_moved_or_scaled_plans_the_same_robots(scale, offset):
    assert planned(moved(DEMO, scale, offset)) == planned(DEMO)


@pytest.mark.parametrize("scale", [1e100, 1e154, 1e160])
def test_coordinates_too_large_for_float_geometry_are_an_input_error(scale):
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(moved(DEMO, scale, 0))
    assert err.value.location.startswith("map.")
    assert "too large" in err.value.message


def test_an_integer_too_large_for_a_float_is_an_input_error():
    body = copy.deepcopy(DEMO)
    body["robots"][0]["source"] = [10**400, 5]
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(body)
    assert err.value.location == "robots[0].source"


def test_a_map_too_far_from_the_origin_is_refused_with_advice():
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(moved(DEMO, 1, 1e12))
    assert err.value.location == "map" and "origin" in err.value.message


@pytest.mark.parametrize("field", ["turning_radius", "robot_radius", "clearance"])
def test_a_positive_length_too_small_to_matter_is_refused(field):
    with pytest.raises(nipath.InputError) as err:
        nipath.plan_json(dict(DEMO, **{field: 1e-12}))
    assert err.value.location == field


def test_a_robot_that_only_ever_misfits_is_turning_radius_unmet():
    # Bounded: on an open floor a loop of radius 1000 round the rack is a valid path
    # (6.3 km to go 10), and lanes plan it.
    body = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]], "bounds": [-50, -50, 60, 50]},
        "robots": [{"id": "r1", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": 1000,
    }
    props = nipath.plan_json(body)["features"][0]["properties"]
    assert props["status"] == "discarded"
    assert props["reason"] == "turning_radius_unmet"


@pytest.mark.parametrize("radius", [0.2, 1.0])
def test_a_footprint_and_a_turning_radius_together_plan_the_readme_example(radius):
    body = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
        "robots": [{"id": "r1", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": radius,
        "robot_radius": 0.1,
    }
    assert planned(body) == ["planned"]


def test_arcs_far_from_the_origin_keep_the_turning_radius():
    # A room floor 2e10 from the origin (5e8 extents; stress run 5): rounding of the
    # stored control points left an arc at 0.759998 for R = 0.76, and the certificate
    # refused that robot.  Arcs there now aim wider by the coordinates' noise.
    body = json.loads((Path(__file__).resolve().parents[1] / "data" / "far_arcs.json").read_text())
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    props = [f["properties"] for f in out["features"]]
    assert [p["status"] for p in props] == ["planned"] * 3
    radii = [p["min_turn_radius"] for p in props if p["min_turn_radius"] is not None]
    assert radii and min(radii) >= body["turning_radius"]


def test_flat_arcs_far_from_the_origin_keep_the_turning_radius():
    # The same kind of floor 2e10 out (stress run 6, case 103): the second of two close
    # corners got an arc of 0.003 rad whose control point lay about one unit in the last
    # place off its chord, so rounding set its radius (1.03 for R = 1.53).  Such an arc
    # is now merged into its neighbour's circle, as it is at the origin.
    body = json.loads(
        (Path(__file__).resolve().parents[1] / "data" / "flat_arc_far.json").read_text()
    )
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    (props,) = [f["properties"] for f in out["features"]]
    assert props["status"] == "planned", props["reason"]
    assert props["min_turn_radius"] >= body["turning_radius"]


def test_obstacles_far_from_the_origin_stay_in_the_collision_check():
    # A walled room 1e10 out (3e8 extents; stress run 6): GEOS shrank the walls' merged
    # obstacle by half the separation (7e-5) to nothing, the planner's collision check
    # lost it, and an arc ran 0.18 into an obstacle (the certificate refused the robot).
    import numpy as np

    from nipath.collision import CollisionChecker
    from nipath.geometry import MergedObstacle, erode
    from nipath.io import load_problem

    body = json.loads((Path(__file__).resolve().parents[1] / "data" / "far_walls.json").read_text())
    problem = load_problem(json.loads(json.dumps(body)))
    checker = CollisionChecker(problem, separation=problem.options.separation)
    # Every ring is kept but the walls' outer one, a floor's width outside the bounds,
    # where no path goes.
    rings = sum(
        len(r) for m in problem.merged for k, r in enumerate(m.rings) if not (m.walls and k == 0)
    )
    assert len(checker._oa) >= rings
    square = np.array(
        [
            [1.005e10 + 61.38, -1.005e10 + 66.28],
            [1.005e10 - 32.78, -1.005e10 + 66.28],
            [1.005e10 - 32.78, -1.005e10 - 32.78],
            [1.005e10 + 61.38, -1.005e10 - 32.78],
        ]
    )
    ob = MergedObstacle((square,), (0,))
    (shrunk,) = erode((ob,), 7.14095451471053e-05, tuple(square[0]))
    assert shrunk.area > 9327.0
    out = nipath.plan_json(body)
    assert out["summary"]["verified"], out["summary"]["violations"]
    assert [f["properties"]["status"] for f in out["features"]] == ["planned"] * 4


def test_an_arc_the_verifier_would_refuse_is_a_misfit_not_a_path(monkeypatch):
    # The last guard behind the two above: whatever leaves a stored arc tighter than R
    # sends the robot to its next route instead of to not_certified.
    import numpy as np

    from nipath import planner
    from nipath.pieces import Piece
    from nipath.problem import Options
    from nipath.smoothing import Misfit, Smoothed

    tight = Piece("quadratic", np.array([[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]]))  # radius 0.707
    line = Piece("line", np.array([[0.0, 0.0], [1.0, 0.0]]))
    made = Smoothed((line, tight), ((0, 0), (1, 2)), 0.7071)
    monkeypatch.setattr(planner, "round_corners", lambda *a, **k: made)
    reference = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    tol = nipath.geometry.Tolerance(2.0)
    for radius, expect in ((1.0, Misfit(1)), (0.7, made)):
        opts = Options(turning_radius=radius)
        assert planner.smooth_reference(reference, opts, tol) == expect
