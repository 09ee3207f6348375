"""The largest thesis maps: every plan verifies, the thesis strategy keeps the thesis's
trends, and lanes plan at least as many robots on every case."""

import pytest

import nipath
from nipath.scenarios import scenario


def planned(request, **options):
    out = nipath.plan_json(dict(request, **options))
    s = out["summary"]
    assert s["verified"], s["violations"]
    return s["planned"], out


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["triangle", "square", "hexagon"])
@pytest.mark.parametrize("formation", [1, 2, 3, 4])
def test_k9_cases_verify(shape, formation):
    request = scenario(shape, 9, 1, formation).request
    thesis, _ = planned(request, strategy="thesis")
    lanes, _ = planned(request)
    assert thesis >= 1
    if formation in (3, 4):
        # every straight line crosses every other: the thesis sees y ~ 2-3
        assert thesis <= 5
    else:
        assert lanes == 40
    assert lanes >= thesis


@pytest.mark.slow
@pytest.mark.parametrize("formation", [3, 4])
def test_waves_plan_every_robot_of_a_crossing_formation(formation):
    n, out = planned(scenario("square", 4, 1, formation).request, waves=True)
    assert n == 40
    waves = out["summary"]["waves"]
    assert waves >= 2
    assert sorted({f["properties"]["wave"] for f in out["features"]}) == list(range(1, waves + 1))


@pytest.mark.slow
def test_parallel_formation_plans_more_than_crossing_one():
    request = scenario("hexagon", 4, 1, 1).request
    parallel, _ = planned(request, strategy="thesis")
    crossing, _ = planned(scenario("hexagon", 4, 1, 3).request, strategy="thesis")
    assert parallel > crossing
