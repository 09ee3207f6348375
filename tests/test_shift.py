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


def test_the_gantt_chart_draws_a_timed_plan(tmp_path):
    import nipath
    from nipath.makespan import gantt
    from nipath.scenarios import aisles

    req = {**aisles(8, 6, seed=2).request, "strategy": "timed",
           "motion": {"max_speed": 1.0, "max_accel": 0.5}}  # fmt: skip
    body = nipath.plan_json(req)
    out = gantt(body, tmp_path / "g.png", title="aisles")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
