"""Waves ordered by waits from the timeline (nipath.schedule), and its fallback."""

from __future__ import annotations

import pytest

import nipath
import nipath.schedule as schedule
from nipath.scenarios import aisles


def _plan(strategy: str) -> tuple[dict, dict]:
    req = {**aisles(20, 24, seed=0).request, "strategy": strategy, "waves": True}
    return req, nipath.plan_json(req)


def _directions(body: dict) -> tuple[int, int]:
    wave = {f["id"]: f["properties"]["wave"] for f in body["features"]}
    earlier = later = 0
    for f in body["features"]:
        for w in f["properties"]["waits"]:
            assert wave[w["robot_id"]] != wave[f["id"]]  # one wave never meets itself
            if wave[w["robot_id"]] < wave[f["id"]]:
                earlier += 1
            else:
                later += 1
    return earlier, later


@pytest.mark.parametrize("strategy", ["thesis", "lanes"])
def test_a_later_wave_may_go_first_where_it_gets_there_first(strategy):
    _, body = _plan(strategy)
    assert body["summary"]["verified"] and body["summary"]["waves"] > 1
    earlier, later = _directions(body)
    # Most waits are on earlier waves, but not all: the wave rule is gone.
    assert earlier > 0 and later > 0


def test_without_a_timeline_the_earlier_wave_goes_first_at_every_meeting(monkeypatch):
    def leaves_one_home(sequence, *args, **kwargs):
        return {}, {sequence[0]: [sequence[1]]}

    monkeypatch.setattr(schedule, "schedule_meetings", leaves_one_home)
    req, body = _plan("thesis")
    assert body["summary"]["verified"]
    earlier, later = _directions(body)
    assert earlier > 0 and later == 0
    assert nipath.verify(req, body).ok
