"""Exceptions raised by nipath.

The tree::

    NipathError                 base class; never raised itself
    ├── InputError (ValueError) the request is malformed or describes an impossible problem
    └── Stopped                 the caller's ``should_stop`` said stop; no plan is returned

A robot that cannot be planned is not an error: it is reported in the plan with
``status == "discarded"`` and a ``reason``.  Programming errors (a wrong Python type
passed to a library function) stay builtin ``TypeError``.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["MESSAGE_LIMIT", "InputError", "NipathError", "Stopped", "nearest_parts", "short_name"]


class NipathError(Exception):
    """Base class of every error nipath raises on purpose."""


class Stopped(NipathError):
    """Planning stopped because the caller's ``should_stop`` returned true.

    The planner asks between robots, attempts, searches and rounds (as OMPL asks its
    ``PlannerTerminationCondition``); it keeps no clock of its own.

    Examples
    --------
    >>> import nipath
    >>> req = {"map": {"obstacles": []},
    ...        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}]}
    >>> nipath.plan_json(req, should_stop=lambda: True)
    Traceback (most recent call last):
    ...
    nipath.errors.Stopped: planning stopped: should_stop returned true
    """


class InputError(NipathError, ValueError):
    """The request is invalid; ``location`` says where, ``message`` what is wrong.

    Parameters
    ----------
    location : str
        Where in the request the problem is, e.g. ``"robots[3].source"`` or
        ``"map.obstacles[7]"``; ``""`` for the request as a whole.
    message : str
        What is wrong, phrased so that a person can fix it, in at most a sentence or
        two (:data:`MESSAGE_LIMIT` characters): it names the nearest one or two parts
        of the map, and the rest go to ``merged``.
    merged : sequence of str, optional
        Every part of the map the problem concerns, when there are more than the
        message names: the obstacles merged into the one an endpoint is inside.

    Examples
    --------
    >>> err = InputError("robots[0].source", "must be a pair of numbers")
    >>> str(err)
    'robots[0].source: must be a pair of numbers'
    >>> isinstance(err, ValueError), err.merged
    (True, ())
    """

    def __init__(self, location: str, message: str, *, merged: Sequence[str] = ()) -> None:
        self.location = location
        self.message = message
        self.merged = tuple(merged)
        super().__init__(f"{location}: {message}" if location else message)


#: The longest ``InputError.message`` that names parts of a map (characters).
MESSAGE_LIMIT = 200


def short_name(name: str, width: int = 48) -> str:
    """Shorten a part's name (``map.svg <rect id='...'>``) to ``width`` characters.

    The end of the name is kept (the element and its id say which part it is), and the
    middle of a long id gives way to an ellipsis.

    Parameters
    ----------
    name : str
        An obstacle's name.
    width : int, default 48
        The longest result.

    Returns
    -------
    str

    Examples
    --------
    >>> short_name("map.svg <rect id='wall-w'>")
    "map.svg <rect id='wall-w'>"
    >>> len(short_name("map.svg <rect id='" + "x" * 200 + "'>"))
    48
    """
    if len(name) <= width:
        return name
    head = (width - 1) * 2 // 3
    return name[:head] + "\u2026" + name[len(name) - (width - 1 - head) :]


def nearest_parts(parts: Sequence[tuple[str, float]], count: int = 2) -> str:
    """Name the ``count`` nearest of ``(name, distance)`` pairs, with their distances.

    Parameters
    ----------
    parts : sequence of (str, float)
        Each part's name and its distance (map units) from the point in question.
    count : int, default 2
        How many to name.

    Returns
    -------
    str
        ``"<rect id='wall-w'> and <rect id='rack-1'> (0.15 and 1.8 away; ...)"``: the
        names, nearest first, their distances, and how many parts there are in all
        when that is more.

    Examples
    --------
    >>> nearest_parts([("b", 2.0), ("a", 0.15), ("c", 7.0)])
    'a and b (0.15 and 2 away; 3 merged parts in all)'
    >>> nearest_parts([("a", 0.15)])
    'a (0.15 away)'
    """
    ranked = sorted(parts, key=lambda p: p[1])[:count]
    names = " and ".join(short_name(n) for n, _ in ranked)
    away = " and ".join(f"{max(d, 0.0):.3g}" for _, d in ranked) + " away"
    more = f"; {len(parts)} merged parts in all" if len(parts) > count else ""
    return f"{names} ({away}{more})"
