"""The map cache: warm plans are the cold plans byte for byte, bounded, counted, shared."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nipath
from nipath import api, mapcache
from nipath.mapcache import MapCache
from nipath.problem import make_problem
from nipath.scenarios import aisles, random_pairs

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(autouse=True)
def _own_cache() -> Any:
    """Each test starts with an empty cache of the default size, and leaves one."""
    size = mapcache.cache().max_bytes
    mapcache.configure(mapcache.DEFAULT_MAX_BYTES)
    mapcache.clear()
    yield
    mapcache.configure(size)
    mapcache.clear()


def _body(request: dict[str, Any]) -> bytes:
    """The response of a plan as bytes, outside ``summary.timings_ms``."""
    out = nipath.plan_json(copy.deepcopy(request))
    out["summary"].pop("timings_ms")
    return json.dumps(out, sort_keys=True).encode()


def _cold(request: dict[str, Any]) -> bytes:
    mapcache.clear()
    return _body(request)


def _svg_request(**extra: Any) -> dict[str, Any]:
    req = json.loads((EXAMPLES / "warehouse-robots.json").read_text())
    req["map"] = {"svg": (EXAMPLES / "warehouse.svg").read_text()}
    return {**req, **extra}


def _floor(**extra: Any) -> dict[str, Any]:
    return {**aisles(20, 12, seed=2).request, **extra}


def _others(request: dict[str, Any], k: int) -> dict[str, Any]:
    """The same map with another set of robots (every robot shifted by ``k``)."""
    robots = request["robots"]
    dests = [r["destination"] for r in robots]
    moved = [dict(r, destination=dests[(i + k) % len(dests)]) for i, r in enumerate(robots)]
    return {**request, "robots": moved}


CASES = {
    "aisles timed, robot_radius 0.3": _floor(strategy="timed"),
    "aisles lanes, motion": _floor(motion={"max_speed": 1.0, "max_accel": 0.5}),
    "aisles thesis": _floor(strategy="thesis"),
    "random lanes, robot_radius 0, waves": {
        **random_pairs(12, 8, seed=1).request,
        "robot_radius": 0.0,
        "clearance": 0.3,
        "waves": True,
    },
    "svg map": _svg_request(),
    "svg map, robot_radius 1, timed": _svg_request(robot_radius=1.0, strategy="timed"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_warm_plans_are_cold_plans_byte_for_byte(name: str) -> None:
    request = CASES[name]
    cold = _cold(request)
    other_cold = _cold(_others(request, 1))
    mapcache.clear()
    before = mapcache.stats()
    first = _body(request)
    warm = _body(request)
    other_warm = _body(_others(request, 1))
    again = _body(request)
    stats = mapcache.stats()
    assert (first, warm, again) == (cold, cold, cold)
    assert other_warm == other_cold
    # One entry for the map, found by every plan after the first.
    assert stats["misses"] - before["misses"] == 1
    assert stats["hits"] - before["hits"] == 3
    assert stats["entries"] == 1


def test_the_cache_off_plans_the_same() -> None:
    request = CASES["aisles timed, robot_radius 0.3"]
    warm = (_body(request), _body(request))
    mapcache.configure(0)
    off = _body(request)
    assert mapcache.stats()["entries"] == 0
    assert warm == (off, off)


def test_a_map_drawn_otherwise_hits_the_same_entry() -> None:
    # Integers for floats, the closing point repeated: the same parsed map.
    request = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]], "bounds": [-5, -5, 15, 5]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": 1,
    }
    same = copy.deepcopy(request)
    same["map"]["obstacles"] = [[[4.0, -1.0], [6.0, -1.0], [6.0, 1.0], [4.0, 1.0], [4.0, -1.0]]]
    before = mapcache.stats()
    a = _body(request)
    b = _body(same)
    after = mapcache.stats()
    assert a == b
    assert after["misses"] - before["misses"] == 1
    assert after["hits"] - before["hits"] == 1
    assert after["entries"] == 1


def test_other_tolerances_get_their_own_entry() -> None:
    # No bounds: the tolerances follow the robots too, and a robot far out changes them.
    near = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
        "turning_radius": 1,
    }
    far = copy.deepcopy(near)
    far["robots"][0]["destination"] = [100, 0]
    assert make_problem(near).tolerance != make_problem(far).tolerance
    mapcache.clear()
    warm = (_body(near), _body(far))
    assert mapcache.stats()["entries"] == 2
    assert warm == (_cold(near), _cold(far))


def test_an_endpoint_in_a_mitre_grows_its_own_obstacles() -> None:
    # The square's mitred corner reaches (3, 3); (2.8, 2.8) is 1.13 from the square,
    # outside the round sum, so grow_obstacles rounds that corner for this request.
    square = [[0, 0], [2, 0], [2, 2], [0, 2]]
    base = {
        "map": {"obstacles": [square], "bounds": [-6, -6, 8, 8]},
        "robot_radius": 1.0,
        "turning_radius": 0.5,
    }
    plain = {**base, "robots": [{"id": "a", "source": [-4, -4], "destination": [5, -4]}]}
    wedge = {**base, "robots": [{"id": "a", "source": [-4, -4], "destination": [2.8, 2.8]}]}
    p_plain = make_problem(plain)
    p_wedge = make_problem(wedge)
    assert p_plain.map_entry is not None
    # Its own obstacles: an entry of its own, in no cache.
    assert p_wedge.map_entry is not None and p_wedge.map_entry is not p_plain.map_entry
    assert p_wedge.map_entry not in mapcache.cache()._entries.values()
    assert len(p_wedge.grown[0]) > len(p_plain.grown[0])  # rounded, more vertices
    assert not any(
        np.array_equal(g, np.asarray(p_plain.grown[0]))
        for g in p_wedge.grown
        if isinstance(g, np.ndarray) and g.shape == np.asarray(p_plain.grown[0]).shape
    )
    warm = (_body(plain), _body(wedge), _body(plain))
    assert warm == (_cold(plain), _cold(wedge), _cold(plain))
    assert json.loads(warm[1])["summary"]["planned"] == 1


def test_nan_bounds_are_refused_after_null_bounds_were_cached() -> None:
    # orjson writes NaN as null: the raw key must not take NaN bounds for no bounds.
    ok = {
        "map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]], "bounds": None},
        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
    }
    make_problem(ok)
    make_problem(ok)
    bad = copy.deepcopy(ok)
    bad["map"]["bounds"] = [math.nan, 0, 1, 1]
    with pytest.raises(nipath.InputError, match=r"map\.bounds"):
        make_problem(bad)
    worse = copy.deepcopy(ok)
    worse["map"]["obstacles"][0][0] = [math.nan, -1]
    with pytest.raises(nipath.InputError, match=r"map\.obstacles\[0\]\[0\]"):
        make_problem(worse)


def _arrays(obj: Any, seen: set[int] | None = None) -> list[np.ndarray]:
    """Every array an object holds (as the cache's estimate walks them)."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return [obj] if obj.dtype != object else [a for v in obj for a in _arrays(v, seen)]
    if isinstance(obj, dict):
        return [a for v in obj.values() for a in _arrays(v, seen)]
    if isinstance(obj, list | tuple):
        return [a for v in obj for a in _arrays(v, seen)]
    found = []
    if hasattr(obj, "__dict__"):
        found += _arrays(vars(obj), seen)
    for cls in type(obj).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if hasattr(obj, name):
                found += _arrays(getattr(obj, name), seen)
    return found


@pytest.mark.parametrize("strategy", ["lanes", "timed", "thesis"])
def test_plans_never_change_the_cached_parts(strategy: str) -> None:
    request = _floor(strategy=strategy)
    _body(request)
    (entry,) = mapcache.cache()._entries.values()
    snapshot = [(a, a.copy()) for a in _arrays(entry._parts)]
    assert len(snapshot) > 20
    names = set(entry._parts)
    for k in range(3):
        _body(_others(request, k))
    # The lanes roadmap grows its own copy of the graph: every cached array as it was.
    changed = [a.shape for a, before in snapshot if not np.array_equal(a, before, equal_nan=True)]
    assert changed == []
    assert set(entry._parts) == names


def test_lru_eviction_by_bytes() -> None:
    c = MapCache(max_bytes=3000)
    for key in (b"a", b"b"):
        c.entry(key).part("x", lambda: np.zeros(100))  # 800 bytes of data each
    assert c.stats()["entries"] == 2
    c.entry(b"a")  # a is now the most recently used: b goes first
    c.entry(b"c").part("x", lambda: np.zeros(100))
    assert c.stats()["entries"] == 3
    c.entry(b"d").part("x", lambda: np.zeros(100))
    kept = set(c._entries)
    assert kept == {b"a", b"c", b"d"}
    assert c.stats()["evictions"] == 1
    assert c.stats()["bytes"] <= 3000
    # A part larger than the bound is still returned, for the plan that asked.
    big = c.entry(b"e").part("x", lambda: np.zeros(1000))
    assert big.shape == (1000,)
    assert b"e" not in c._entries
    assert c.stats()["bytes"] <= 3000


@given(st.lists(st.integers(0, 5), min_size=1, max_size=40), st.integers(1500, 6000))
def test_the_bound_holds_and_the_most_recent_fits(keys: list[int], bound: int) -> None:
    c = MapCache(max_bytes=bound)
    for k in keys:
        c.entry(bytes([k])).part("x", lambda k=k: np.zeros(50 + 10 * k))
        assert c.stats()["bytes"] <= bound
        # The most recent entry stays whenever it fits alone.
        assert bytes([k]) in c._entries
    assert c.stats()["hits"] + c.stats()["misses"] == len(keys)
    assert c.stats()["misses"] == len(keys) - c.stats()["hits"]


def test_a_small_bound_evicts_whole_maps() -> None:
    small = CASES["svg map"]
    large = _floor()
    _body(small)
    one = mapcache.stats()["bytes"]
    assert one > 0
    mapcache.configure(one + 1000)
    _body(large)  # too large to keep with the first: the first goes (or it does)
    stats = mapcache.stats()
    assert stats["bytes"] <= one + 1000
    assert stats["evictions"] >= 1
    assert _body(small) == _cold(small)


def test_cached_parts_are_read_only() -> None:
    request = _floor(strategy="timed")
    problem = make_problem(request)
    nipath.plan_json(request)
    (entry,) = mapcache.cache()._entries.values()
    assert problem.map_entry is entry
    with pytest.raises(ValueError, match="read-only"):
        problem.merged[0].rings[0][0, 0] = 1e9
    with pytest.raises(ValueError, match="read-only"):
        problem.obstacles[0][0, 0] = 1e9
    graph = entry._parts[("graph", False)]
    with pytest.raises(ValueError, match="read-only"):
        graph.cv[0, 0] = 1e9


def test_size_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(api, "_cache_sized", False)
    monkeypatch.setenv("NIPATH_MAP_CACHE_BYTES", "12345")
    nipath.plan_json(CASES["svg map"])
    assert mapcache.stats()["max_bytes"] == 12345
    monkeypatch.setattr(api, "_cache_sized", False)
    monkeypatch.setenv("NIPATH_MAP_CACHE_BYTES", "lots")
    with pytest.raises(ValueError, match="NIPATH_MAP_CACHE_BYTES"):
        nipath.plan_json(CASES["svg map"])
    with pytest.raises(ValueError, match=">= 0"):
        mapcache.configure(-1)


def test_a_pickled_problem_builds_its_own_parts_the_same() -> None:
    import pickle

    from nipath.planner import plan

    request = CASES["svg map, robot_radius 1, timed"]
    problem = nipath.load_problem(copy.deepcopy(request))
    again = pickle.loads(pickle.dumps(problem))
    assert again.map_entry is not None and again.map_entry is not problem.map_entry
    assert again.map_entry.key == problem.map_entry.key
    assert not again.map_entry.has(("graph", False))
    a, b = plan(problem), plan(again)
    pieces = [[(p.kind, p.points.tolist()) for p in r.pieces or ()] for r in a.robots]
    assert pieces == [[(p.kind, p.points.tolist()) for p in r.pieces or ()] for r in b.robots]
    assert any(pieces)
    assert copy.deepcopy(problem).map_entry is problem.map_entry


@settings(max_examples=8, deadline=None)
@given(
    st.integers(0, 10_000),
    st.sampled_from([0.0, 0.4]),
    st.sampled_from(["lanes", "timed", "thesis"]),
    st.booleans(),
)
def test_warm_equals_cold_on_random_floors(
    seed: int, radius: float, strategy: str, bounds: bool
) -> None:
    floor = random_pairs(10, 10, seed=seed, robot_radius=radius).request
    if not bounds:
        floor = {**floor, "map": {"obstacles": floor["map"]["obstacles"]}}
    first = {**floor, "strategy": strategy, "robots": floor["robots"][:5]}
    second = {**floor, "strategy": strategy, "robots": floor["robots"][5:]}
    cold = (_cold(first), _cold(second))
    mapcache.clear()
    assert (_body(second), _body(first), _body(second)) == (cold[1], cold[0], cold[1])
