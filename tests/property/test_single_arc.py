"""One robot, one rack, bounds close by: where one circular arc is a valid path, lanes plan.

A robot parked on each side of a rack, near it, with a turning radius about the room
beside the rack, has essentially one way round: a single arc from source to
destination over (or under) the rack.  The test builds that arc itself, checks it by
plain geometry (radius, clearance from the rack, inside the bounds), and asks only
that the planner then plans the robot, with a certified path.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import nipath

RACK = np.array([[4.0, -1.0], [6.0, -1.0], [6.0, 1.0], [4.0, 1.0]])


def single_arc(
    source: np.ndarray,
    destination: np.ndarray,
    radius: float,
    robot: float,
    bounds: tuple[float, float, float, float],
) -> bool:
    """Whether a circular arc from source to destination of radius >= 1.02 R is valid."""
    chord = destination - source
    half = float(np.hypot(*chord)) / 2.0
    mid = (source + destination) / 2.0
    d = chord / (2.0 * half)
    x0, y0, x1, y1 = bounds
    for side in (1.0, -1.0):
        n = side * np.array([-d[1], d[0]])
        for t in np.linspace(-30.0, 30.0, 1201):
            rho = math.hypot(half, t)
            if rho < 1.02 * radius:
                continue
            centre = mid - t * n
            # The rack grown by the robot's radius (square corners, as the planner
            # grows it) inside the disc with a margin: every point of the circle then
            # clears the rack.
            grown = RACK + robot * np.sign(RACK - RACK.mean(axis=0))
            if np.hypot(*(grown - centre).T).max() > rho - 0.05:
                continue
            # The arc on the rack's side of the chord, from source to destination.
            a0 = math.atan2(*(source - centre)[::-1])
            a1 = math.atan2(*(destination - centre)[::-1])
            sweep = (a1 - a0) % (2 * math.pi)
            probe = centre + rho * np.array([math.cos(a0 + sweep / 2), math.sin(a0 + sweep / 2)])
            if (probe - mid) @ n < 0:
                sweep -= 2 * math.pi  # the other way round
            angles = a0 + np.linspace(0.0, sweep, 200)
            pts = centre + rho * np.stack([np.cos(angles), np.sin(angles)], axis=1)
            inside = (pts[:, 0] >= x0 + robot + 0.05) & (pts[:, 0] <= x1 - robot - 0.05)
            inside &= (pts[:, 1] >= y0 + robot + 0.05) & (pts[:, 1] <= y1 - robot - 0.05)
            if inside.all():
                return True
    return False


@settings(max_examples=120, deadline=None)
@given(
    sx=st.floats(0.0, 3.0),
    dx=st.floats(7.0, 10.0),
    y=st.floats(-0.5, 0.5),
    radius=st.floats(1.0, 4.5),
    robot=st.sampled_from([0.0, 0.3, 0.5]),
    room=st.floats(3.0, 7.0),
)
def test_a_robot_with_a_single_arc_round_one_rack_is_planned(
    sx: float, dx: float, y: float, radius: float, robot: float, room: float
) -> None:
    source, destination = np.array([sx, y]), np.array([dx, y])
    bounds = (-5.0, -room, 15.0, room)
    # Endpoints off the rack by more than the robot's radius (else the request is bad).
    for p in (source, destination):
        if min(abs(p[0] - 4.0), abs(p[0] - 6.0)) <= robot + 0.05:
            return
    if not single_arc(source, destination, radius, robot, bounds):
        return
    req = {
        "map": {"obstacles": [RACK.tolist()], "bounds": list(bounds)},
        "robots": [{"id": "r", "source": source.tolist(), "destination": destination.tolist()}],
        "robot_radius": robot,
        "turning_radius": radius,
    }
    body = nipath.plan_json(req)
    props = body["features"][0]["properties"]
    assert props["status"] == "planned", (req, props.get("reason"))
    assert body["summary"]["verified"]
    assert props["min_turn_radius"] >= radius * (1 - 1e-9)


def test_the_reported_bounded_racks_plan() -> None:
    # A new user's first tries: a rack between the endpoints, bounds 4 from it.
    for source, destination, robot, radius in (
        ([2, 0], [7.5, 0], 0.3, 3),
        ([2, 0], [10, 0], 0.5, 4),
        ([0, 0], [8, 0], 0.5, 4),
        ([2.5, 0], [8, 0], 0.3, 3),
    ):
        req = {
            "map": {"obstacles": [RACK.tolist()], "bounds": [-5, -5, 15, 5]},
            "robots": [{"id": "r", "source": source, "destination": destination}],
            "robot_radius": robot,
            "turning_radius": radius,
        }
        body = nipath.plan_json(req)
        props = body["features"][0]["properties"]
        assert props["status"] == "planned", (source, destination, props.get("reason"))
        assert body["summary"]["verified"]


def test_a_turning_radius_far_over_the_trip_loops_round_on_an_open_floor() -> None:
    # 10 to go with R = 1000 and a rack in the way: no bounds, so the one valid path
    # is the loop of radius about R round both endpoints, and lanes plan it.
    req = {
        "map": {"obstacles": [RACK.tolist()]},
        "robots": [{"id": "r", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": 1000,
    }
    body = nipath.plan_json(req)
    props = body["features"][0]["properties"]
    assert props["status"] == "planned"
    assert body["summary"]["verified"]
    assert props["min_turn_radius"] >= 1000 * (1 - 1e-9)
    assert props["length"] > 2 * math.pi * 1000 * 0.9
