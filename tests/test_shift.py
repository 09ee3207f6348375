"""The dispatch shift simulation (nipath.shift) on a small floor: every plan certified,
tasks completed, and the figures consistent with each other."""

from __future__ import annotations

from nipath.shift import markdown, shift


def test_a_short_shift_plans_every_task_and_certifies_every_plan():
    r = shift(8, racks=16, minutes=4, seed=3, per_row=8)
    assert r.all_verified
    assert r.plans >= 1 and r.tasks >= r.plans
    assert 0 < r.completed <= r.tasks
    assert r.tasks_per_hour == r.completed * 60.0 / 4
    # A task takes at least its robot's trip alone (waits and detours only add).
    assert r.ratio_mean >= 1.0 - 1e-6 and r.ratio_p95 >= r.ratio_mean - 1e-9
    assert r.latency_p99_ms >= r.latency_p50_ms > 0
    assert "| 8 | 16 |" in markdown([r])


def test_the_same_seed_gives_the_same_shift():
    a = shift(6, racks=16, minutes=2, seed=5, per_row=8)
    b = shift(6, racks=16, minutes=2, seed=5, per_row=8)
    same = ("tasks", "completed", "ratio_mean", "ratio_p95", "plans", "never_planned")
    assert [getattr(a, k) for k in same] == [getattr(b, k) for k in same]
