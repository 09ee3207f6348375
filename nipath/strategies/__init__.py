"""The planning strategies, each a module behind one small protocol (:class:`Strategy`).

* ``thesis`` (:mod:`nipath.strategies.thesis`): the thesis's Stage I, edge deletion;
* ``lanes`` (:mod:`nipath.strategies.lanes`): corridors, the graph grown round them;
* ``timed`` (:mod:`nipath.strategies.timed`): every robot on its own shortest path,
  ordered in time by waits (:mod:`nipath.schedule`).

Each plans a whole :class:`~nipath.problem.Problem` and returns a
:class:`~nipath.planner.Plan`; :func:`nipath.planner.plan` picks one by the problem's
``strategy`` option.  All three plan each robot with the same attempt loop
(:func:`nipath.planner.plan_robot`), in a :class:`~nipath.planner.Space` of their own.
"""

from __future__ import annotations

from typing import ClassVar, Protocol

from nipath.motion import Motion
from nipath.planner import Plan, Timer
from nipath.problem import Problem
from nipath.problem import Strategy as StrategyName

__all__ = ["Strategy", "strategy_for"]


class Strategy(Protocol):
    """A planning strategy: plans every robot of a problem.

    ``name`` is the request's ``strategy`` value.  ``plan`` starts every stage with
    ``timer.start`` (which asks the caller's ``should_stop``), stops the timer at the
    end, and returns the plan with ``timer``'s totals.
    """

    name: ClassVar[str]

    def plan(self, problem: Problem, timer: Timer, *, motion: Motion | None = None) -> Plan:
        """Plan every robot of ``problem``."""
        ...


def strategy_for(name: StrategyName) -> Strategy:
    """Return the strategy called ``name``.

    Parameters
    ----------
    name : nipath.problem.Strategy

    Returns
    -------
    Strategy

    Examples
    --------
    >>> from nipath.problem import Strategy as Name
    >>> strategy_for(Name.TIMED).name
    'timed'
    """
    from nipath.strategies.lanes import Lanes
    from nipath.strategies.thesis import Thesis
    from nipath.strategies.timed import Timed

    table: dict[StrategyName, Strategy] = {
        StrategyName.THESIS: Thesis(),
        StrategyName.LANES: Lanes(),
        StrategyName.TIMED: Timed(),
    }
    return table[name]
