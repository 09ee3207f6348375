"""The largest thesis maps: every plan verifies, and the trends of the thesis hold."""

import pytest

import nipath
from nipath.scenarios import scenario


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["triangle", "square", "hexagon"])
@pytest.mark.parametrize("formation", [1, 2, 3, 4])
def test_k9_cases_verify(shape, formation):
    out = nipath.plan_json(scenario(shape, 9, 1, formation).request)
    s = out["summary"]
    assert s["verified"], s["violations"]
    assert s["planned"] >= 1
    if formation in (3, 4):
        # every straight line crosses every other: the thesis sees y ~ 2-3
        assert s["planned"] <= 5


@pytest.mark.slow
def test_parallel_formation_plans_more_than_crossing_one():
    parallel = nipath.plan_json(scenario("hexagon", 4, 1, 1).request)["summary"]["planned"]
    crossing = nipath.plan_json(scenario("hexagon", 4, 1, 3).request)["summary"]["planned"]
    assert parallel > crossing
