"""Parse and validate request bodies off the event loop, without stalling it.

A 6 MB body becomes millions of Python objects; creating them in a thread frees the
event loop, but the cyclic garbage collector, triggered by those allocations, would
scan every live object while holding the GIL, stalling ``/healthz`` for half a second.
JSON trees hold no reference cycles, so collection is paused while a body is parsed
(counted, so that concurrent parses keep it paused until the last one ends).

:func:`loads` refuses an object with a key twice (RFC 8259 leaves it open; the last
one silently won), as strict JSON APIs do.
"""

from __future__ import annotations

import gc
import json
import threading
from collections.abc import Callable
from typing import Any, TypeVar

from starlette.concurrency import run_in_threadpool

__all__ = ["DuplicateKey", "NotJson", "dispose", "loads", "off_loop", "thaw"]

T = TypeVar("T")


class DuplicateKey(ValueError):
    """A JSON object has the same key twice."""

    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise DuplicateKey(key)
            seen.add(key)
    return out


class NotJson(ValueError):
    """Text the strict parser refuses: NaN or Infinity, or nesting too deep to parse."""


def _constant(name: str) -> Any:
    raise NotJson(f"{name} is not JSON")


def _float(text: str) -> float:
    # A Python step per number: the parser of a large array of coordinates lets the
    # event loop run every few milliseconds instead of holding the GIL for its whole
    # parse (a 200 000-vertex ring held it 0.7 s).
    return float(text)


def _int(text: str) -> int:
    return int(text)


def loads(raw: bytes | str) -> Any:
    """Parse JSON, refusing an object that has a key twice.

    The standard library's parser with a hook per object and per number (orjson
    cannot report duplicates): slower than orjson, but the hooks' Python steps let the
    interpreter switch threads every few milliseconds, so that the event loop is not
    held for the whole parse of a large body.

    Raises
    ------
    DuplicateKey
        Naming the key.
    ValueError
        For text that is not JSON (``json.JSONDecodeError``, :class:`NotJson`).

    Examples
    --------
    >>> loads(b'{"a": [1, {"b": 2}]}')
    {'a': [1, {'b': 2}]}
    >>> loads('{"robots": [], "robots": [1]}')
    Traceback (most recent call last):
    ...
    service.parsing.DuplicateKey: robots
    """
    try:
        return json.loads(
            raw,
            object_pairs_hook=_object,
            parse_constant=_constant,
            parse_float=_float,
            parse_int=_int,
        )
    except RecursionError:
        raise NotJson("nested too deep") from None


_lock = threading.Lock()
_active = 0
_was_enabled = True


def _paused(fn: Callable[..., T], *args: object) -> T:
    global _active, _was_enabled
    with _lock:
        if _active == 0:
            _was_enabled = gc.isenabled()
            gc.disable()
        _active += 1
    try:
        return fn(*args)
    finally:
        with _lock:
            _active -= 1
            if _active == 0 and _was_enabled:
                # Made while collection was paused, a body's objects would all be young
                # when it resumes: the next collection would scan the whole body with
                # the GIL held (three large GeoJSON maps: /healthz stalled 0.8 s).
                # Frozen, they are never scanned; refcounting still frees them, and
                # thaw() hands whatever else was frozen back to the collector.
                gc.freeze()
                gc.enable()


def dispose(tree: Any) -> None:
    """Empty a parsed JSON tree container by container, so that freeing it is in steps.

    Freed by its last reference, a body of a million objects is one deallocation
    cascade in C that holds the GIL for a third of a second; emptied here, each
    container is freed on its own, with Python steps between that let other threads
    (the event loop) run.  Safe to call more than once.
    """
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            stack.extend(v for v in node.values() if isinstance(v, dict | list))
            node.clear()
        elif isinstance(node, list):
            stack.extend(v for v in node if isinstance(v, dict | list))
            node.clear()


def thaw() -> None:
    """Give the objects frozen after parses back to the garbage collector.

    Called once no request body is held: any cyclic garbage frozen with a body (not
    the body itself, which refcounting frees) is then collected as usual.
    """
    with _lock:
        if _active == 0:
            gc.unfreeze()


async def off_loop(fn: Callable[..., T], *args: object) -> T:
    """Return ``fn(*args)``, run in a worker thread with garbage collection paused.

    Parameters
    ----------
    fn : callable
        A parser or validator (``orjson.loads``, ``Model.model_validate``).
    *args
        Its arguments.

    Returns
    -------
    object
        What ``fn`` returns; what it raises propagates.
    """
    return await run_in_threadpool(_paused, fn, *args)
