"""The workers' map cache in ``/metrics``: a map sent again is a hit."""

import copy
import re

import pytest

from nipath.cli import demo_request
from tests.service.conftest import make_client


def _count(text: str, event: str) -> float:
    found = re.search(rf'^nipath_map_cache_total\{{event="{event}"\}} (\S+)$', text, re.M)
    assert found is not None, f"no {event} count in /metrics"
    return float(found.group(1))


@pytest.mark.parametrize(("size", "hits"), [(64 * 1024 * 1024, 2.0), (0, 0.0)])
def test_a_map_sent_again_is_counted_a_hit(monkeypatch, size, hits):
    # The service hands the size to its workers through the environment; restored here.
    monkeypatch.setenv("NIPATH_MAP_CACHE_BYTES", "1")
    demo = demo_request()
    other = copy.deepcopy(demo)
    other["robots"] = other["robots"][:2]
    with make_client(map_cache_bytes=size) as c:
        assert _count(c.get("/metrics").text, "miss") == 0.0
        for body in (demo, demo, other):
            assert c.post("/plan", json=body).status_code == 200
        text = c.get("/metrics").text
    # One map: built by the first plan, found by the next two (the cache off: never).
    assert _count(text, "hit") == hits
    assert _count(text, "miss") == 3.0 - hits
    assert _count(text, "eviction") == 0.0
