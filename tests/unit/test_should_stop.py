"""The planner's termination condition (``should_stop``, as OMPL's PlannerTerminationCondition)."""

from __future__ import annotations

import pytest

import nipath
from nipath.scenarios import aisles, random_pairs


def _same(a: dict, b: dict) -> bool:
    for body in (a, b):
        body["summary"].pop("timings_ms")
    return a == b


@pytest.mark.parametrize("strategy", ["thesis", "lanes", "timed"])
def test_a_condition_that_never_fires_changes_nothing(strategy):
    req = {**random_pairs(9, 8, seed=2).request, "strategy": strategy, "waves": True}
    asked = []

    def never() -> bool:
        asked.append(1)
        return False

    assert _same(nipath.plan_json(req, should_stop=never), nipath.plan_json(req))
    assert len(asked) > len(req["robots"])  # asked between robots and attempts, not once


@pytest.mark.parametrize("strategy", ["lanes", "timed"])
@pytest.mark.parametrize("after", [1, 5, 40])
def test_the_planner_stops_at_the_next_check_once_it_fires(strategy, after):
    req = {**aisles(20, 24, seed=0).request, "strategy": strategy, "waves": True}
    asked = []

    def soon() -> bool:
        asked.append(1)
        return len(asked) > after

    with pytest.raises(nipath.Stopped):
        nipath.plan_json(req, should_stop=soon)
    assert len(asked) == after + 1  # raised at the first check that fired


def test_a_stop_is_an_error_of_nipath_and_not_of_the_input():
    assert issubclass(nipath.Stopped, nipath.NipathError)
    assert not issubclass(nipath.Stopped, nipath.InputError)
