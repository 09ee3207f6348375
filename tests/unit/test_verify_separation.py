"""The verifier certifies two paths farther apart than the separation, however close.

Found by a stress run: the separation check gave up on a chord pair once the chords'
errors fell below a quarter of the separation itself (the other checks stop at a
quarter of the tolerance), so it rejected paths up to 1.25 times the separation apart,
and the planner lost robots it had placed correctly as ``not_certified``.
"""

import importlib

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import nipath

VERIFY = importlib.import_module("nipath.verify")


def _line_and_dip(radius: float, apex: float, height: float) -> tuple[dict, dict]:
    """Robot a drives y = 0; robot b one quadratic arc from height down to ``apex``."""
    req = {
        "map": {"obstacles": [], "bounds": [-5, -10, 25, 10 + height]},
        "robots": [
            {"id": "a", "source": [0, 0], "destination": [20, 0]},
            {"id": "b", "source": [0, height], "destination": [20, height]},
        ],
        "robot_radius": radius,
    }
    resp = nipath.plan_json(req)
    assert resp["summary"]["planned"] == 2
    pts = np.array([[0.0, height], [10.0, 2.0 * apex - height], [20.0, height]])
    f = resp["features"][1]
    f["properties"]["segments"] = [{"type": "quadratic", "points": pts.tolist()}]
    f["properties"]["length"] = float(VERIFY._quad_length(pts[0], pts[1], pts[2]))
    f["properties"]["min_turn_radius"] = float(VERIFY._del_min_radius(pts[0], pts[1], pts[2])[0])
    t = np.linspace(0, 1, 2001)[:, None]
    f["geometry"]["coordinates"] = (
        (1 - t) ** 2 * pts[0] + 2 * t * (1 - t) * pts[1] + t**2 * pts[2]
    ).tolist()
    resp["features"][0]["geometry"]["coordinates"] = [[0, 0], [20, 0]]
    return req, resp


@settings(max_examples=40, deadline=None)
@given(
    st.floats(0.05, 1.5),
    st.floats(1e-3, 0.4),
    st.booleans(),
    st.floats(1.5, 6.0),
)
def test_separation_is_certified_on_the_right_side_of_the_bound(radius, margin, apart, height):
    sep = 2 * radius
    apex = sep * (1 + margin) if apart else sep * (1 - margin)
    req, resp = _line_and_dip(radius, apex, max(height, 2 * apex))
    verdict = nipath.verify(req, resp)
    kinds = {v.kind for v in verdict.violations}
    if apart:
        assert verdict.ok, (apex, sep, verdict.violations)
    else:
        assert "crossing" in kinds, (apex, sep)


def test_the_stress_run_case_plans_every_robot():
    req = {
        "map": {"obstacles": [[[92.0, 26.0], [102.0, 26.0], [102.0, 28.0], [92.0, 28.0]]],
                "bounds": [0, 0, 150, 40]},
        "robots": [
            {"id": "r5", "source": [2.0, 12.6], "destination": [50.25, 30.5]},
            {"id": "r11", "source": [2.0, 25.3], "destination": [111.75, 30.5]},
            {"id": "r13", "source": [2.0, 29.5], "destination": [52.75, 30.5]},
        ],
        "turning_radius": 1.0,
        "robot_radius": 0.3,
        "smoothing": "thesis",
    }  # fmt: skip
    out = nipath.plan_json(req)
    assert out["summary"]["verified"]
    assert [f["properties"]["status"] for f in out["features"]] == ["planned"] * 3
