import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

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


@given(
    k=st.integers(2, 9),
    radius=st.floats(1.0, 44.0),
    shape=st.sampled_from(sorted(scenarios.SHAPES)),
)
def test_a_fixed_obstacle_radius_is_every_obstacles_circumradius(k, radius, shape):
    obs = scenarios.scenario(shape, k, 1, 1, robots=4, obstacle_radius=radius).request["map"]
    c = 800 / k
    for i, poly in enumerate(obs["obstacles"]):
        row, col = divmod(i, k)
        centre = (100 + c * (col + 0.5), 100 + c * (row + 0.5))
        for x, y in poly:
            assert math.hypot(x - centre[0], y - centre[1]) == pytest.approx(radius)


def test_obstacle_radius_none_keeps_the_cell_sized_obstacles():
    base = scenarios.scenario("hexagon", 5, 2, 3)
    assert scenarios.scenario("hexagon", 5, 2, 3, obstacle_radius=None) == base
    assert base == scenarios.scenario("hexagon", 5, 2, 3, **scenarios.READINGS["original"].kwargs())


@pytest.mark.parametrize(
    ("phase", "sources", "destinations"),
    [
        ("in", [20, 80, 20, 80], [980, 920, 980, 920]),
        ("counter", [20, 80, 20, 80], [920, 980, 920, 980]),
    ],
)
def test_zigzag_amplitude_and_phase(phase, sources, destinations):
    rs = scenarios.scenario("square", 3, 2, 1, robots=4, zigzag=60, phase=phase).request["robots"]
    assert [r["source"][0] for r in rs] == sources
    assert [r["destination"][0] for r in rs] == destinations
    # formation 2 zigzags in y, the same way
    rs = scenarios.scenario("square", 3, 2, 2, robots=4, zigzag=60, phase=phase).request["robots"]
    assert [r["source"][1] for r in rs] == sources
    assert [r["destination"][1] for r in rs] == destinations


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"phase": "sideways"}, "phase"),
        ({"zigzag": 0.0}, "zigzag"),
        ({"zigzag": 80.0}, "zigzag"),
        ({"obstacle_radius": 0.0}, "obstacle_radius"),
        ({"obstacle_radius": 400 / 3}, "obstacle_radius"),
    ],
)
def test_bad_readings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        scenarios.scenario("triangle", 3, 2, 1, **kwargs)


def test_every_case_of_the_calibrated_reading_is_a_valid_request():
    # (the original reading is scenario()'s defaults: test_every_case_is_a_valid_request)
    reading = scenarios.READINGS["calibrated"]
    for case in scenarios.suite(**reading.kwargs()):
        assert len(case.request["robots"]) == reading.robots
        nipath.make_problem(case.request)
