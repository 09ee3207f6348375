import math

import pytest

import nipath
from nipath import scenarios
from nipath.thesis import fit_power_law


def test_suite_size_and_geometry():
    cases = list(scenarios.suite())
    assert len(cases) == 3 * 8 * 2 * 4
    s = scenarios.scenario("square", 4, 1, 1)
    obs = s.request["map"]["obstacles"]
    assert len(obs) == 16
    c = 800 / 4
    # first square: centre (125, 125)... circumradius 0.35 c, first vertex at 45 degrees
    cx, cy = 100 + c / 2, 100 + c / 2
    r = 0.35 * c
    q = math.pi / 4
    assert obs[0][0] == pytest.approx([cx + r * math.cos(q), cy + r * math.sin(q)])


@pytest.mark.parametrize("formation", [1, 2, 3, 4])
def test_formations(formation):
    rs = scenarios.scenario("triangle", 2, 1, formation, robots=4).request["robots"]
    ys = [100 + 800 * (i + 0.5) / 4 for i in range(4)]
    if formation == 1:
        assert [r["source"] for r in rs] == [[20, y] for y in ys]
        assert [r["destination"] for r in rs] == [[980, y] for y in ys]
    if formation == 3:
        assert [r["destination"] for r in rs] == [[980, y] for y in reversed(ys)]
    if formation == 4:
        assert [r["source"] for r in rs] == [[y, 20] for y in ys]
        assert [r["destination"] for r in rs] == [[y, 980] for y in reversed(ys)]


def test_zigzag_pattern_alternates_lines_30_apart():
    rs = scenarios.scenario("hexagon", 3, 2, 1, robots=4).request["robots"]
    assert [r["source"][0] for r in rs] == [20, 50, 20, 50]
    assert [r["destination"][0] for r in rs] == [980, 950, 980, 950]


def test_every_case_is_a_valid_request():
    for case in scenarios.suite(robots=8):
        nipath.make_problem(case.request)


def test_power_law_fit_recovers_parameters():
    xs = [4, 9, 16, 25, 36]
    a, b, n = fit_power_law(xs, [80.98 * x**-0.399 for x in xs])
    assert (a, b, n) == (pytest.approx(80.98), pytest.approx(-0.399), 5)
    assert math.isnan(fit_power_law([4, 9], [0, 3])[0])


def test_aisles_never_hands_back_fewer_robots_than_asked():
    from nipath.scenarios import aisles

    with pytest.raises(ValueError, match=r"only \d+ destinations fit"):
        aisles(60, 500, seed=1)
    assert len(aisles(60, 200, seed=1).request["robots"]) == 200


@pytest.mark.parametrize("per_row", [1, 5, 8, 13])
def test_aisles_per_row_sets_the_width_of_the_rack_block(per_row):
    floor = scenarios.aisles(26, 10, seed=2, per_row=per_row)
    racks = floor.request["map"]["obstacles"]
    rows = {r[0][1] for r in racks}
    cols = {r[0][0] for r in racks}
    assert len(racks) == 26
    assert len(cols) == min(per_row, 26)
    assert len(rows) == math.ceil(26 / per_row)
    nipath.make_problem(floor.request)  # a valid request, docks and all


def test_aisles_rejects_an_empty_row():
    with pytest.raises(ValueError, match="per_row"):
        scenarios.aisles(20, 10, per_row=0)
    assert scenarios.aisles(20, 10).request == scenarios.aisles(20, 10, per_row=8).request
