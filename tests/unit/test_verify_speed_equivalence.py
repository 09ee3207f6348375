"""The verifier's array-based chords agree with cutting each arc alone, and still catch faults."""

from __future__ import annotations

import copy
import itertools

import numpy as np
import shapely

import nipath
from nipath.scenarios import scenario
from nipath.verify import _CHORDS, _ChordSet
from nipath.verify import verify as verify_fn


def _at(c: np.ndarray, a: float, b: float) -> np.ndarray:
    p0, p1, p2 = c
    return (1 - a) * (1 - b) * p0 + ((1 - a) * b + a * (1 - b)) * p1 + a * b * p2  # type: ignore[no-any-return]


def _reference(paths: dict[int, list[np.ndarray]]) -> list[tuple[int, np.ndarray, float]]:
    """Chords one arc at a time: (robot, ends, error), in path order."""
    out = []
    ts = np.linspace(0.0, 1.0, _CHORDS + 1)
    for i, pieces in paths.items():
        for c in pieces:
            if len(c) == 2:
                out.append((i, np.array([c[0], c[1]]), 0.0))
                continue
            for u, v in itertools.pairwise(ts):
                sub = np.array([_at(c, u, u), _at(c, u, v), _at(c, v, v)])
                bend = sub[0] - 2 * sub[1] + sub[2]
                out.append((i, sub[[0, 2]], float(np.hypot(bend[0], bend[1])) / 4.0))
    return out


def test_chord_set_matches_arc_by_arc() -> None:
    rng = np.random.default_rng(0)
    paths: dict[int, list[np.ndarray]] = {}
    for i in (0, 2, 5):
        pieces = []
        for _ in range(int(rng.integers(1, 6))):
            pieces.append(rng.normal(size=(int(rng.choice([2, 3])), 2)) * 100)
        paths[i] = pieces
    cs = _ChordSet(paths)
    ref = _reference(paths)
    assert len(cs.err) == len(ref)
    for k, (robot, ends, err) in enumerate(ref):
        assert cs.robot[k] == robot
        assert np.array_equal(cs.ctrl[k, [0, -1]], ends)
        assert np.array_equal(shapely.get_coordinates(cs.table[k]), ends)
        assert cs.err[k] == err


def test_empty_chord_set() -> None:
    cs = _ChordSet({})
    assert len(cs.err) == 0 and len(cs.table) == 0


def test_corruptions_still_caught() -> None:
    req = scenario("hexagon", 9, 1, 3, robots=12, turning_radius=10, max_attempts=10).request
    body = nipath.plan_json(req)
    assert verify_fn(req, body).ok
    planned = [i for i, f in enumerate(body["features"]) if f["properties"]["status"] == "planned"]
    if len(planned) < 2:
        return
    i, j = planned[:2]
    # Two paths made to cross: i drives through an end of j's path.
    crossed = copy.deepcopy(body)
    segs = crossed["features"][i]["properties"]["segments"]
    m = crossed["features"][j]["properties"]["segments"][0]["points"][0]
    segs[:] = [
        {"type": "line", "points": [segs[0]["points"][0], m]},
        {"type": "line", "points": [m, segs[-1]["points"][-1]]},
    ]
    kinds = {v.kind for v in verify_fn(req, crossed).violations}
    assert "crossing" in kinds or "standing" in kinds
