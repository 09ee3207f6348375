"""The capacity bench's crossing-free bound is an exact maximum (checked by brute force)."""

from __future__ import annotations

import itertools

import numpy as np
import shapely
from hypothesis import given
from hypothesis import strategies as st

from nipath.capacity import crossing_free_bound

coord = st.floats(0.0, 10.0, allow_nan=False)
segment = st.tuples(coord, coord, coord, coord).filter(
    lambda s: abs(s[0] - s[2]) + abs(s[1] - s[3]) > 1e-3
)


def _brute(paths: list[np.ndarray], spacing: float) -> int:
    lines = [shapely.linestrings(p) for p in paths]
    for size in range(len(paths), 0, -1):
        for pick in itertools.combinations(range(len(paths)), size):
            if all(
                shapely.distance(lines[a], lines[b]) > spacing
                for a, b in itertools.combinations(pick, 2)
            ):
                return size
    return 0


@given(st.lists(segment, min_size=1, max_size=7), st.floats(0.0, 2.0))
def test_bound_is_the_largest_set_of_paths_that_keep_apart(segments, spacing):
    paths = [np.array([[a, b], [c, d]]) for a, b, c, d in segments]
    assert crossing_free_bound(paths, spacing) == _brute(paths, spacing)


def test_no_paths_no_bound():
    assert crossing_free_bound([], 1.0) == 0
