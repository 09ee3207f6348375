"""A per-process cache of everything that depends only on the map and the footprint.

A dispatcher sends the same floor with every request; what follows from the floor
alone (the obstacles as parsed, merged and grown, the corner pairs of the visibility
graph, the obstacle grids of the planner, the collision checker and the verifier) is
built once and kept here, and each request adds only its robots.

Why it is built this way:

* Keys are canonical: the parsed obstacles and bounds as float64 bytes (so a client
  sending the same map again hits, whatever its JSON looks like), with the options
  that shape the geometry (``robot_radius``, ``clearance``) and the problem's
  tolerances, which follow the extent of everything a request mentions (robots
  included; with bounds, the bounds' extent).  A request whose tolerances differ gets
  an entry of its own, so a cached part is always the part a cold plan would build.
* An entry holds parts by name, each built on first use; a part is a pure function of
  the entry's key, so warm and cold plans are the same byte for byte.  Parts are
  shared between plans and never changed by one: the planner copies what it grows.
* The cache is bounded in bytes (an estimate of the arrays and geometries each entry
  holds) and evicts the least recently used entries; hits, misses and evictions are
  counted for the service's ``/metrics``.

This module reads no environment: :func:`nipath.api.plan_json` sizes the default
cache from ``NIPATH_MAP_CACHE_BYTES`` on first use (:func:`configure` sets it).
"""

from __future__ import annotations

import hashlib
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable
from typing import Any, TypeVar

import numpy as np
import orjson
import shapely

__all__ = [
    "DEFAULT_MAX_BYTES",
    "MapCache",
    "MapEntry",
    "cache",
    "clear",
    "configure",
    "map_key",
    "part",
    "stats",
]

#: The default bound: a 1000-rack floor's entry is about 10 MB, so a few dozen floors.
DEFAULT_MAX_BYTES = 256 * 1024 * 1024

_T = TypeVar("_T")


def map_key(obstacles: Iterable[np.ndarray[Any, Any]], bounds: Iterable[float] | None) -> bytes:
    """Return the canonical key of a parsed map: its vertices and bounds as float64 bytes.

    Parameters
    ----------
    obstacles : iterable of (k, 2) ndarray
        The obstacles as :func:`nipath.problem.check_map` returns them.
    bounds : four floats or None

    Returns
    -------
    bytes
        A 20-byte digest; equal maps (the same polygons in the same order, the same
        bounds) give equal keys.

    Examples
    --------
    >>> sq = np.array([[0, 0], [1, 0], [1, 1]], dtype=float)
    >>> map_key([sq], None) == map_key([sq.copy()], None), map_key([sq], None) == map_key([], None)
    (True, False)
    """
    h = hashlib.blake2b(digest_size=20)
    for ob in obstacles:
        arr = np.ascontiguousarray(ob, dtype=np.float64)
        h.update(np.int64(len(arr)).tobytes())
        h.update(arr.tobytes())
    h.update(b"|bounds|")
    if bounds is not None:
        h.update(np.asarray(tuple(bounds), dtype=np.float64).tobytes())
    return h.digest()


#: Maps larger than this (vertices, SVG characters or GeoJSON features) get no key
#: from their text (:func:`raw_key`).
_RAW_KEY_MAX = 200_000


def _too_big_to_key(raw_map: Any) -> bool:
    if not isinstance(raw_map, dict):
        return False
    svg = raw_map.get("svg")
    if isinstance(svg, str):
        return len(svg) > 20 * _RAW_KEY_MAX
    features = raw_map.get("features")
    if isinstance(features, list):
        return len(features) > _RAW_KEY_MAX // 10
    obstacles = raw_map.get("obstacles")
    if isinstance(obstacles, list):
        if len(obstacles) > _RAW_KEY_MAX // 3:
            return True
        return sum(len(o) if isinstance(o, list) else 1 for o in obstacles) > _RAW_KEY_MAX
    return False


def raw_key(raw_map: Any) -> bytes | None:
    """Return a key of a map as sent (its JSON text, keys sorted), or None if it has none.

    ``orjson`` writes NaN and infinities as ``null``; a map that shows ``null`` anywhere
    gets no key (``"bounds": null`` is valid and would collide with NaN bounds), and is
    simply parsed.
    """
    if _too_big_to_key(raw_map):
        # Its text would be megabytes: near a worker's memory cap orjson does not fail
        # cleanly (a 160 000-square map crashed the worker with a segmentation fault
        # instead of raising MemoryError).  Such a map is parsed, then keyed.
        return None
    try:
        text = orjson.dumps(raw_map, option=orjson.OPT_SORT_KEYS)
    except (TypeError, orjson.JSONEncodeError):
        return None
    if b"null" in text:
        return None
    return hashlib.blake2b(text, digest_size=20).digest()


def _nbytes(obj: Any, seen: set[int]) -> int:
    """Estimate the memory an object holds: its arrays, geometries and containers."""
    if id(obj) in seen:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        base = 0 if obj.base is None else _nbytes(obj.base, seen)
        return int(obj.nbytes) + 112 + base
    if isinstance(obj, shapely.Geometry):
        # GEOS's own objects and coordinate sequences (measured: the process grows by
        # about this much per cached floor).
        return 200 + 32 * int(shapely.get_num_coordinates(obj))
    if isinstance(obj, shapely.STRtree):
        return 200 + 64 * len(obj) + _nbytes(obj.geometries, seen)
    if isinstance(obj, str | bytes | int | float | bool | type(None)):
        return sys.getsizeof(obj)
    if isinstance(obj, dict):
        return sys.getsizeof(obj) + sum(_nbytes(k, seen) + _nbytes(v, seen) for k, v in obj.items())
    if isinstance(obj, list | tuple | set | frozenset):
        return sys.getsizeof(obj) + sum(_nbytes(v, seen) for v in obj)
    size = sys.getsizeof(obj)
    fields = getattr(obj, "__dict__", None)
    if fields is not None:
        size += _nbytes(fields, seen)
    for cls in type(obj).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if hasattr(obj, name):
                size += _nbytes(getattr(obj, name), seen)
    return size


class MapEntry:
    """The parts of one map (and footprint and tolerances), each built on first use.

    Parameters
    ----------
    key : bytes
    owner : MapCache, optional
        The cache that holds the entry (None: a cold entry, kept by nobody).
    """

    def __init__(self, key: bytes, owner: MapCache | None = None) -> None:
        self.key = key
        self._owner = owner
        self._parts: dict[Hashable, Any] = {}
        self._lock = threading.Lock()
        #: The estimated size of the parts, in bytes, each measured when it is made
        #: (an object that two parts share counted once).
        self.nbytes = 0
        self._seen: set[int] = set()

    def __reduce__(self) -> tuple[type[MapEntry], tuple[bytes]]:
        # A pickled problem (another process) comes back with an empty entry of its
        # own: its parts are built again there, the same parts.
        return (MapEntry, (self.key,))

    def __deepcopy__(self, memo: dict[int, Any]) -> MapEntry:
        return self  # shared, never changed: a copy of a problem shares it too

    def part(self, name: Hashable, build: Callable[[], _T]) -> _T:
        """Return the part ``name``, building it with ``build()`` the first time.

        Parameters
        ----------
        name : hashable
            Which part; it must say everything the part depends on beyond the
            entry's key (for example which graph variant).
        build : callable
            Makes the part from the map alone.

        Returns
        -------
        object
            Shared by every plan on this map: read it, never change it.
        """
        with self._lock:
            if name in self._parts:
                return self._parts[name]  # type: ignore[no-any-return]
        value = build()
        with self._lock:
            if name in self._parts:
                return self._parts[name]  # type: ignore[no-any-return]
            self._parts[name] = value
            # The parts keep what they hold alive, so the ids seen stay theirs.
            self.nbytes += _nbytes(value, self._seen)
        owner = self._owner
        if owner is not None:
            owner.settle()
        return value

    def has(self, name: Hashable) -> bool:
        """Tell whether the part ``name`` is built."""
        return name in self._parts

    def measure(self) -> int:
        """Estimate the bytes the parts hold now, afresh (objects built lazily included)."""
        with self._lock:
            parts = list(self._parts.values())
        seen: set[int] = set()
        return sum(_nbytes(p, seen) for p in parts)


class MapCache:
    """An LRU cache of :class:`MapEntry`, bounded in (estimated) bytes.

    Parameters
    ----------
    max_bytes : int
        The bound; 0 keeps nothing (every plan is cold).

    Examples
    --------
    >>> c = MapCache(1 << 20)
    >>> e = c.entry(b"k")
    >>> e.part("n", lambda: np.zeros(10)).shape, c.entry(b"k") is e
    ((10,), True)
    >>> c.stats()["hits"], c.stats()["misses"]
    (1, 1)
    """

    def __init__(self, max_bytes: int = DEFAULT_MAX_BYTES) -> None:
        self.max_bytes = int(max_bytes)
        self._entries: OrderedDict[bytes, MapEntry] = OrderedDict()
        self._raw: OrderedDict[bytes, Any] = OrderedDict()
        self._lock = threading.RLock()
        self.hits = 0
        self.misses = 0
        self.evictions = 0

    def entry(self, key: bytes) -> MapEntry:
        """Return the entry of ``key`` (a hit), or a new one (a miss), as most recent.

        Parameters
        ----------
        key : bytes

        Returns
        -------
        MapEntry
            Kept while it fits in the bound; a new entry that would not fit alone is
            still returned, for this plan, but not kept.
        """
        with self._lock:
            found = self._entries.get(key)
            if found is not None:
                self.hits += 1
                self._entries.move_to_end(key)
                return found
            self.misses += 1
            made = MapEntry(key, self if self.max_bytes > 0 else None)
            if self.max_bytes > 0:
                self._entries[key] = made
            return made

    def settle(self) -> None:
        """Evict least recently used entries while the cache holds more than its bound."""
        with self._lock:
            self._evict()

    def _evict(self) -> None:
        while self._entries and self.held > self.max_bytes:
            _, gone = self._entries.popitem(last=False)
            gone._owner = None
            self.evictions += 1
        while self._raw and self.held > self.max_bytes:
            self._raw.popitem(last=False)

    @property
    def held(self) -> int:
        """The estimated bytes held (entries and parsed maps)."""
        with self._lock:
            held = sum(e.nbytes for e in self._entries.values())
            return held + sum(size for _, size in self._raw.values())

    def parsed(self, key: bytes | None) -> Any:
        """Return the parsed map stored under a raw key (None when unknown)."""
        if key is None:
            return None
        with self._lock:
            hit = self._raw.get(key)
            if hit is None:
                return None
            self._raw.move_to_end(key)
            return hit[0]

    def keep_parsed(self, key: bytes | None, value: Any) -> None:
        """Store a parsed map under its raw key (with its estimated size)."""
        if key is None or self.max_bytes <= 0:
            return
        size = _nbytes(value, set())
        with self._lock:
            self._raw[key] = (value, size)
            self._evict()

    def clear(self) -> None:
        """Drop every entry and parsed map (the counters stay)."""
        with self._lock:
            for e in self._entries.values():
                e._owner = None
            self._entries.clear()
            self._raw.clear()

    def stats(self) -> dict[str, int]:
        """Return the counters and the current size.

        Returns
        -------
        dict
            ``hits``, ``misses``, ``evictions`` (since the process started), and
            ``entries``, ``bytes``, ``max_bytes`` now.
        """
        with self._lock:
            return {
                "hits": self.hits,
                "misses": self.misses,
                "evictions": self.evictions,
                "entries": len(self._entries),
                "bytes": self.held,
                "max_bytes": self.max_bytes,
            }


_CACHE = MapCache()


def cache() -> MapCache:
    """Return this process's cache."""
    return _CACHE


def configure(max_bytes: int) -> None:
    """Set this process's bound in bytes (0 turns the cache off), evicting past it.

    Parameters
    ----------
    max_bytes : int
        At least 0.

    Raises
    ------
    ValueError
        If ``max_bytes`` is negative.
    """
    if max_bytes < 0:
        raise ValueError(f"the map cache's size must be >= 0 bytes, got {max_bytes}")
    with _CACHE._lock:
        _CACHE.max_bytes = int(max_bytes)
        if max_bytes == 0:
            _CACHE.clear()
        _CACHE._evict()


def clear() -> None:
    """Empty this process's cache (the next plan of every map is cold)."""
    _CACHE.clear()


def stats() -> dict[str, int]:
    """Return this process's counters (see :meth:`MapCache.stats`)."""
    return _CACHE.stats()


def part(entry: MapEntry | None, name: Hashable, build: Callable[[], _T]) -> _T:
    """Return ``entry``'s part ``name``, or ``build()`` when there is no entry (cold).

    Parameters
    ----------
    entry : MapEntry or None
        A problem's entry (:attr:`nipath.problem.Problem.map_entry`).
    name : hashable
    build : callable

    Returns
    -------
    object
    """
    if entry is None:
        return build()
    return entry.part(name, build)
