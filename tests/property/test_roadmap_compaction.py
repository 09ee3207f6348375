"""Dropping dead roadmap edges (issue 9: 800 robots on a small floor) changes no plan.

The lanes roadmap drops its dead edges once they are the majority; the live ones keep
their order, so every search must expand the same rows in the same order.  A plan with
the roadmap compacted after every corridor must equal one never compacted, byte for
byte outside the timings.
"""

import orjson
import pytest
from hypothesis import given, settings

import nipath
import nipath.lanes
from nipath.scenarios import aisles, random_pairs
from tests.scenes import convex_scenes


def _plan(request, limit):
    calls = []
    original = nipath.lanes.Roadmap._compact

    def counted(self):
        before = len(self.edges)
        original(self)
        calls.append(before - len(self.edges))

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(nipath.lanes, "_COMPACT_MIN", limit)
        mp.setattr(nipath.lanes.Roadmap, "_compact", counted)
        body = nipath.plan_json(request)
    body["summary"].pop("timings_ms")
    return orjson.dumps(body, option=orjson.OPT_SORT_KEYS), sum(calls)


def _same_either_way(request):
    always, dropped = _plan(request, 0)
    never, none = _plan(request, 10**12)
    assert none == 0
    assert always == never
    return dropped


@settings(max_examples=25, deadline=None)
@given(convex_scenes(max_robots=6))
def test_compacting_after_every_corridor_changes_no_plan(scene):
    _same_either_way(dict(scene, waves=True))


@pytest.mark.parametrize(
    "request_",
    [aisles(40, 50, seed=1).request, random_pairs(60, 30, seed=4).request],
    ids=["aisles", "random"],
)
def test_compacting_changes_no_plan_on_busy_floors(request_):
    # Many corridors, most edges killed: compaction does happen, and changes nothing.
    assert _same_either_way(request_) > 0
