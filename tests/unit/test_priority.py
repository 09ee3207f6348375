import numpy as np
import shapely

from nipath.geometry import hull_hits
from nipath.priority import SuccessClass, attempt_budget, priority_order, success_classes
from nipath.problem import Robot

HULL = shapely.box(0, 0, 100, 60)


def test_hull_hits():
    cases = {
        ((-10, 30), (110, 30)): 2,  # crosses the hull
        ((-10, 30), (50, 30)): 1,  # ends inside
        ((20, 20), (80, 40)): 0,  # wholly inside
        ((-10, -10), (110, -10)): 0,  # misses
        ((-10, 70), (10, 50)): 1,  # enters through the corner (0, 60), ends inside
        ((0, -10), (0, 70)): 2,  # runs along a side: both ends of the shared piece
    }
    for (s, d), want in cases.items():
        assert hull_hits(HULL, np.array(s, float), np.array(d, float)) == want, (s, d)


def test_priority_is_by_length_then_input_order():
    robots = (
        Robot("a", (0, 0), (3, 4)),
        Robot("b", (0, 0.5), (5, 0.5)),
        Robot("c", (0, 1), (1, 1)),
        Robot("d", (9, 9), (9, 4)),
    )
    assert priority_order(robots) == [2, 0, 1, 3]


def test_figure_2_2_of_the_thesis():
    """Reconstruction of the thesis's Figure 2.2 (hull = the box 0..100 x 0..60).

    s1-d1 crosses the hull left to right; s2-d2 lies on one side of it and ends
    inside (1 hit); s3-d3 lies across s1-d1 (its ends in different regions); s4-d4
    crosses s2-d2 only; s5-d5 crosses nothing.  The priority order is taken from the
    figure (s1 first), not recomputed from the lengths.
    """
    r1 = Robot("s1", (-5, 30), (105, 31))  # 110 long, 2 hits
    r2 = Robot("s2", (-20, 50), (95, 50))  # partially divides: ends inside
    r3 = Robot("s3", (40, -6), (40, 110))  # crosses s1-d1 and s2-d2
    r4 = Robot("s4", (60, 55), (75, 44))  # crosses s2-d2 only
    r5 = Robot("s5", (10, 10), (20, 10))  # crosses nothing
    robots = (r5, r4, r3, r2, r1)  # any input order; priority sorts
    order = [4, 3, 2, 1, 0]
    hits = [hull_hits(HULL, np.array(r.source), np.array(r.destination)) for r in robots]
    assert hits == [0, 0, 2, 1, 2]
    classes = dict(zip([r.id for r in robots], success_classes(robots, order, hits), strict=False))
    assert classes == {
        "s1": SuccessClass.HIGH,
        "s2": SuccessClass.HIGH,
        "s3": SuccessClass.LOW,
        "s4": SuccessClass.MEDIUM,
        "s5": SuccessClass.HIGH,
    }


def test_budgets():
    assert attempt_budget(SuccessClass.HIGH, 40) == 40
    assert attempt_budget(SuccessClass.MEDIUM, 40) == 20
    assert attempt_budget(SuccessClass.LOW, 40) == 10
    assert attempt_budget(SuccessClass.MEDIUM, 1) == 1
    assert attempt_budget(SuccessClass.LOW, 7) == 1
