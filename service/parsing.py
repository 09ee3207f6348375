"""Parse and validate request bodies off the event loop, without stalling it.

A 6 MB body becomes millions of Python objects; creating them in a thread frees the
event loop, but the cyclic garbage collector, triggered by those allocations, would
scan every live object while holding the GIL, stalling ``/healthz`` for half a second.
JSON trees hold no reference cycles, so collection is paused while a body is parsed
(counted, so that concurrent parses keep it paused until the last one ends).
"""

from __future__ import annotations

import gc
import threading
from collections.abc import Callable
from typing import TypeVar

from starlette.concurrency import run_in_threadpool

__all__ = ["off_loop"]

T = TypeVar("T")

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
                gc.enable()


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
