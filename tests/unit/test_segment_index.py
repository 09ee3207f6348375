"""``SegmentIndex.within`` screens pairs with a compiled distance and leaves only the
pairs within rounding of the bound to GEOS: the answer must be GEOS's, pair for pair.
``near_segments`` (no index, runs of query segments at once) must give the same
segments as ``within``."""

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.geometry import SegmentIndex, distinct, near_segments, segment_lines
from nipath.kernels import segments_within


def _geos(a, b, c, d, distance):
    """Every pair (query, indexed) GEOS finds within ``distance``, sorted."""
    q = segment_lines(a, b)
    t = segment_lines(c, d)
    with np.errstate(invalid="ignore"):  # lines of subnormal length: GEOS says False
        hit = shapely.dwithin(q[:, None], t[None, :], distance)
    qi, ti = np.nonzero(hit)
    return qi.astype(np.int64), ti.astype(np.int64)


@st.composite
def segment_sets(draw):
    """Segments on a coarse lattice (shared lines, touching ends, crossings, zero
    lengths and distances exactly at the bound) and anywhere, at several scales."""
    scale = draw(st.sampled_from([1.0, 1e-3, 1e4]))
    lattice = draw(st.booleans())

    def coord():
        if lattice:
            return float(draw(st.integers(-6, 6)))
        # Multiples of 1e-6: GEOS itself fails on lines of subnormal length.
        return draw(st.integers(-6_000_000, 6_000_000)) / 1e6

    def segs(n):
        return np.array([[coord(), coord()] for _ in range(n)]) * scale, np.array(
            [[coord(), coord()] for _ in range(n)]
        ) * scale

    a, b = segs(draw(st.integers(1, 12)))
    c, d = segs(draw(st.integers(1, 30)))
    distance = draw(st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.7])) * scale
    return a, b, c, d, distance


@settings(max_examples=200, deadline=None)
@given(segment_sets())
def test_within_gives_the_pairs_geos_gives(case):
    a, b, c, d, distance = case
    qi, ti = SegmentIndex(c, d).within(a, b, distance)
    wi, wj = _geos(a, b, c, d, distance)
    assert np.array_equal(qi, wi)
    assert np.array_equal(ti, wj)
    # With the query lines given, the same answer.
    qi2, ti2 = SegmentIndex(c, d).within(a, b, distance, segment_lines(a, b))
    assert np.array_equal(qi2, wi)
    assert np.array_equal(ti2, wj)


@settings(max_examples=300, deadline=None)
@given(segment_sets(), st.integers(1, 4), st.data())
def test_near_segments_gives_the_segments_geos_gives(case, repeat, data):
    a, b, c, d, distance = case
    # Longer queries (a path's samples come by the hundred): several runs.
    a, b = np.tile(a, (repeat, 1)), np.tile(b, (repeat, 1))
    _wi, wj = _geos(a, b, c, d, distance)
    near = near_segments(a, b, c, d, distance)
    assert np.array_equal(near, np.unique(wj))
    assert np.array_equal(near, np.unique(SegmentIndex(c, d).within(a, b, distance)[1]))
    # Among some of them only: those of the answer.
    among = np.flatnonzero(data.draw(st.lists(st.booleans(), min_size=len(c), max_size=len(c))))
    assert np.array_equal(near_segments(a, b, c, d, distance, among), np.intersect1d(near, among))


def test_near_segments_on_a_long_query_along_many_segments():
    # 200 unit steps along y = 0 against 400 segments across it and beside it, some
    # exactly at the bound: the runs of 16 must not lose or add one.
    steps = np.arange(200, dtype=float)
    a = np.stack([steps, np.zeros(200)], axis=1)
    b = a + np.array([1.0, 0.0])
    x = np.arange(0, 200, 0.5)
    c = np.stack([x, np.full(400, 1.0)], axis=1)
    d = np.stack([x + 0.25, np.where(np.arange(400) % 3 == 0, 3.0, 1.0 + x % 2)], axis=1)
    for distance in (0.5, 1.0, 1.5):
        got = near_segments(a, b, c, d, distance)
        assert np.array_equal(got, np.unique(_geos(a, b, c, d, distance)[1]))


@settings(max_examples=200, deadline=None)
@given(segment_sets())
def test_screen_is_never_sure_and_wrong(case):
    a, b, c, d, _ = case
    qi = np.repeat(np.arange(len(a)), len(c))
    ti = np.tile(np.arange(len(c)), len(a))
    with np.errstate(invalid="ignore", divide="ignore"):
        truth = shapely.distance(segment_lines(a[qi], b[qi]), segment_lines(c[ti], d[ti]))
    ok = np.isfinite(truth)
    qi, ti, truth = qi[ok], ti[ok], truth[ok]
    # The bound exactly at a pair's distance: the screen must defer or agree.
    for distance in np.unique(truth)[:5]:
        flag = segments_within(a, b, c, d, qi, ti, float(distance), 1e-9 * (1 + 6e4))
        sure = flag != 2
        assert np.array_equal(flag[sure] == 1, truth[sure] <= distance)


def test_empty_index_and_empty_query():
    idx = SegmentIndex(np.zeros((0, 2)), np.zeros((0, 2)))
    q, t = idx.within(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]), 1.0)
    assert len(q) == len(t) == 0
    idx = SegmentIndex(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]))
    q, t = idx.within(np.zeros((0, 2)), np.zeros((0, 2)), 1.0)
    assert len(q) == len(t) == 0
    one = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
    assert len(near_segments(np.zeros((0, 2)), np.zeros((0, 2)), *one, 1.0)) == 0
    assert len(near_segments(*one, np.zeros((0, 2)), np.zeros((0, 2)), 1.0)) == 0


@given(st.lists(st.integers(-5, 40), max_size=60), st.booleans())
def test_distinct_is_numpys_unique(values, presort):
    x = np.array(sorted(values) if presort else values, dtype=np.int64)
    got = distinct(x)
    assert got.dtype == np.int64 and got.tolist() == np.unique(x).tolist()
