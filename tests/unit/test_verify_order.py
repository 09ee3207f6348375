"""The verifier lists each robot's violations in robot order.

Every path's arcs are measured in one batch after the features are read (issue 9); a
robot's path violations must still come where they did, between the structure errors
of the robots before and after it.
"""

import copy

import nipath


def test_violations_come_in_robot_order():
    body = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]], "bounds": [-5, -10, 15, 10]},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [10, 0]},
            {"id": "b", "source": [0, 5], "destination": [10, 5]},
            {"id": "c", "source": [0, -5], "destination": [10, -5]},
        ],
        "turning_radius": 1,
    }
    out = nipath.plan_json(copy.deepcopy(body))
    assert out["summary"]["verified"] and out["summary"]["planned"] == 3
    feats = out["features"]
    feats[0]["properties"]["length"] = 1.0  # a: a false length
    feats[1]["properties"]["wave"] = 0  # b: a structure error
    feats[2]["properties"]["length"] = 2.0  # c: a false length, after b's error
    got = [(v.robot_id, v.kind) for v in nipath.verify(body, out).violations]
    assert got == [("a", "report"), ("b", "structure"), ("c", "report")]
