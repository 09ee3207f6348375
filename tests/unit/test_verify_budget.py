"""The verifier's work cap bounds splitting, not the size of the plan it certifies.

A plan of 335 straight paths has more than 50 000 chords; the verifier used to reject
every robot unexamined once the plan's chords exceeded its cap on pending chords.
"""

import importlib

import pytest

import nipath

# ``nipath.verify`` is the function; the module holds the caps.
VERIFY = importlib.import_module("nipath.verify")


def _lanes_of(n: int) -> dict:
    # Parallel straight paths round one rack: many chords, most far from everything.
    return {
        "map": {"obstacles": [[[40, -5], [60, -5], [60, -2], [40, -2]]]},
        "robots": [
            {"id": f"r{i}", "source": [0, 2.0 * i], "destination": [100, 2.0 * i]} for i in range(n)
        ],
        "turning_radius": 1,
    }


@pytest.mark.parametrize("cap", [1, 5])
def test_a_plan_with_more_chords_than_the_cap_still_verifies(monkeypatch, cap):
    request = _lanes_of(20)
    plan = nipath.plan_json(request)
    assert plan["summary"]["planned"] == 20
    monkeypatch.setattr(VERIFY, "_MAX_PENDING", cap)
    verdict = nipath.verify(request, plan)
    assert verdict.ok, verdict.violations


def test_the_cap_still_rejects_a_plan_whose_doubts_grow_past_it(monkeypatch):
    # Arcs round the corners of a rack are doubtful to the chord: with no room to
    # split them, the verifier rejects rather than passes them unexamined.
    request = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": 1,
    }
    plan = nipath.plan_json(request)
    assert plan["summary"]["planned"] == 1
    assert nipath.verify(request, plan).ok
    monkeypatch.setattr(VERIFY, "_MAX_PENDING", 0)
    verdict = nipath.verify(request, plan)
    assert not verdict.ok
    assert {v.kind for v in verdict.violations} == {"obstacle"}
