"""Exceptions raised by nipath.

The tree::

    NipathError                 base class; never raised itself
    └── InputError (ValueError) the request is malformed or describes an impossible problem

A robot that cannot be planned is not an error: it is reported in the plan with
``status == "discarded"`` and a ``reason``.  Programming errors (a wrong Python type
passed to a library function) stay builtin ``TypeError``.
"""

from __future__ import annotations

__all__ = ["InputError", "NipathError"]


class NipathError(Exception):
    """Base class of every error nipath raises on purpose."""


class InputError(NipathError, ValueError):
    """The request is invalid; ``location`` says where, ``message`` what is wrong.

    Parameters
    ----------
    location : str
        Where in the request the problem is, e.g. ``"robots[3].source"`` or
        ``"map.obstacles[7]"``; ``""`` for the request as a whole.
    message : str
        What is wrong, phrased so that a person can fix it.

    Examples
    --------
    >>> err = InputError("robots[0].source", "must be a pair of numbers")
    >>> str(err)
    'robots[0].source: must be a pair of numbers'
    >>> isinstance(err, ValueError)
    True
    """

    def __init__(self, location: str, message: str) -> None:
        self.location = location
        self.message = message
        super().__init__(f"{location}: {message}" if location else message)
