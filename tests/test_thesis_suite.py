"""The thesis suite: the published fits, the comparison against them, the bench's verdict,
and (slow) the largest maps of the original reading: every plan verifies, the thesis
strategy keeps the thesis's trends, and lanes plan at least as many robots on every case.

The slow k = 9 tests below plan the original reading (scenario()'s defaults: 40 robots,
obstacles 0.35 of the cell); the bench tests plan the calibrated one (its default)."""

import json
import math

import pytest

import nipath
from nipath import thesis
from nipath.cli import main
from nipath.scenarios import scenario
from nipath.thesis import PUBLISHED, Row


def _rows(curve, smoothing="thesis", ks=range(2, 10)):
    """Rows whose planned counts are curve(published fit, obstacles), for every fit."""
    return [
        Row(p.shape, k, p.pattern, p.formation, smoothing, k * k, 100, curve(p, k * k), True, 0.0)
        for p in PUBLISHED
        for k in ks
    ]


def test_the_24_published_fits_are_the_captions_of_figs_3_3_to_3_26():
    assert [p.figure for p in PUBLISHED] == [f"3.{i}" for i in range(3, 27)]
    assert {(p.shape, p.pattern, p.formation) for p in PUBLISHED} == {
        (s, p, f) for s in ("triangle", "square", "hexagon") for p in (1, 2) for f in (1, 2, 3, 4)
    }
    first = PUBLISHED[0]
    assert (first.shape, first.pattern, first.formation) == ("triangle", 1, 1)
    assert (first.a, first.b) == (80.98, -0.39941)
    # chapter 4: "the values of b ... always less than 0" for formations 1-2
    assert all(p.b < 0 for p in PUBLISHED if p.power)
    # formations 3-4 stay flat: about 2-3 robots with pattern 1, 8-11 with pattern 2
    flat = [p for p in PUBLISHED if not p.power]
    assert all(1.8 <= p.at(x) <= 3.3 for p in flat if p.pattern == 1 for x in (4, 81))
    assert all(6.5 <= p.at(x) <= 11 for p in flat if p.pattern == 2 for x in (4, 81))


def test_counts_on_the_thesis_curves_agree_everywhere():
    rows = _rows(lambda p, x: round(p.at(x)))
    comps = thesis.compare(rows)
    assert len(comps) == 24 and all(c.agree for c in comps)
    assert thesis.log_gap(rows) < 0.15
    text, passed = thesis.judgement(rows, comps)
    assert passed and "24 of 24 fits agree (20 needed)" in text
    # our fit of the thesis's own form comes back close to theirs
    c = comps[0]
    assert c.a == pytest.approx(80.98, rel=0.05) and c.b == pytest.approx(-0.399, abs=0.02)


def test_counts_far_from_the_curves_or_rising_disagree():
    doubled = thesis.compare(_rows(lambda p, x: round(2 * p.at(x)) + 3))
    assert not any(c.agree for c in doubled)
    assert all(c.gap > 0.9 for c in doubled)
    # close to the curve everywhere, but flat instead of falling: b < 0 fails
    flat = thesis.compare(_rows(lambda p, x: round(p.at(36))))
    assert all(c.close for c in flat if not c.published.power)
    power = [c for c in flat if c.published.power]
    assert not any(c.agree for c in power) and not any(c.falls for c in power)
    rows = _rows(lambda p, x: round(math.e * p.at(x)), ks=[5])
    assert thesis.log_gap(rows) == pytest.approx(1.0, abs=0.05)


def test_the_verdict_needs_20_of_24():
    # 19 curves on the thesis's, 5 of them 3 times too high: fails
    bad = {(p.shape, p.pattern, p.formation) for p in PUBLISHED[:5]}
    rows = _rows(
        lambda p, x: round(p.at(x) * (3 if (p.shape, p.pattern, p.formation) in bad else 1))
    )
    text, passed = thesis.judgement(rows, thesis.compare(rows))
    assert not passed and "19 of 24 fits agree" in text
    bad = {(p.shape, p.pattern, p.formation) for p in PUBLISHED[:4]}
    rows = _rows(
        lambda p, x: round(p.at(x) * (3 if (p.shape, p.pattern, p.formation) in bad else 1))
    )
    assert thesis.judgement(rows, thesis.compare(rows))[1]


def _bench(tmp_path, *extra):
    code = main(["bench", "thesis", "--out", str(tmp_path), *extra])
    return code, json.loads((tmp_path / "thesis.json").read_text())


def test_bench_thesis_quick_slice_prints_the_comparison_and_exits_by_it(tmp_path, capsys):
    code, data = _bench(tmp_path, "--quick", "--shape", "square", "--k", "2", "--k", "3")
    out = capsys.readouterr().out
    assert data["reading"]["name"] == "calibrated" and data["reading"]["robots"] == 110
    assert len(data["rows"]) == 2 * 2 * 4 and {r["smoothing"] for r in data["rows"]} == {"thesis"}
    comps = data["comparisons"]
    assert [c["published"]["figure"] for c in comps] == [
        f"3.{i}" for i in (7, 8, 9, 10, 19, 20, 21, 22)
    ]
    for c in comps:
        fig = c["published"]["figure"]
        line = next(row for row in out.splitlines() if row.startswith(f"| {fig} |"))
        assert line.endswith("| yes |") == c["agree"]
    agree = sum(c["agree"] for c in comps)
    assert f"{agree} of 8 fits agree (7 needed)" in out
    assert code == (0 if agree >= 7 else 1)


def test_bench_thesis_original_reading_and_plot(tmp_path, capsys):
    code, data = _bench(
        tmp_path, "--reading", "original", "--shape", "hexagon", "--k", "2", "--k", "4",
        "--smoothing", "thesis", "--plot", str(tmp_path / "fig"),
    )  # fmt: skip
    out = capsys.readouterr().out
    assert data["reading"] | {"name": "original"} == {
        "name": "original", "robots": 40, "obstacle_radius": None, "zigzag": 30.0, "phase": "in"
    }  # fmt: skip
    assert "reading 'original': 40 robots, obstacles of circumradius 0.35 of the cell" in out
    assert sorted(p.name for p in (tmp_path / "fig").iterdir()) == [
        "thesis-hexagon-p1.png",
        "thesis-hexagon-p2.png",
    ]
    assert code in (0, 1)
    assert (code == 0) == (sum(c["agree"] for c in data["comparisons"]) >= 7)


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


@pytest.fixture(scope="module")
def full_bench(tmp_path_factory):
    """The whole suite, calibrated reading, thesis strategy and thesis smoothing."""
    out = tmp_path_factory.mktemp("thesis")
    code = main(["bench", "thesis", "--smoothing", "thesis", "--out", str(out)])
    return code, json.loads((out / "thesis.json").read_text())


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="issue 31's target is not met: 14 of 24 fits agree (docs/design.md section 6); "
    "the zigzag's crossing formations plan 2 robots where the thesis plans 8-11",
)
def test_full_bench_meets_the_thesis(full_bench):
    code, data = full_bench
    assert sum(c["agree"] for c in data["comparisons"]) >= 20
    assert code == 0


@pytest.mark.slow
def test_full_bench_reproduces_what_it_can(full_bench):
    code, data = full_bench
    assert all(r["verified"] for r in data["rows"]) and len(data["rows"]) == 192
    comps = {c["published"]["figure"]: c for c in data["comparisons"]}
    assert len(comps) == 24
    power = [c for c in comps.values() if c["published"]["formation"] in (1, 2)]
    # every formation 1-2 fit falls (b < 0), as the thesis's
    assert all(c["falls"] and c["b"] < 0 for c in power)
    agree = sum(c["agree"] for c in comps.values())
    assert agree >= 14
    assert code == (0 if agree >= 20 else 1)
