"""The grid indexes (``grid=True``) must answer exactly as the STRtree ones did.

So must the compiled splitting and sampling of quadratics answer as numpy did.

The references below are the STRtree implementations as they were before the grid
(the envelope query, the compiled screen and GEOS for the doubtful pairs; GEOS's own
``dwithin`` query for points), kept here so that the grid is always checked against
them, array for array.
"""

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.collision import _blossom, sample_smoothed
from nipath.geometry import (
    PointIndex,
    SegmentIndex,
    point_segment_distance,
    segment_distance,
    segment_lines,
)
from nipath.geometry.grid import BoxGrid, points_within, screen_pairs, split_quadratics
from nipath.kernels import segments_within
from nipath.pieces import Piece
from nipath.smoothing import Smoothed


def _segments_reference(c, d, a, b, distance):
    """``SegmentIndex.within`` over an STRtree, as it was."""
    if len(c) == 0 or len(a) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    tl = segment_lines(c, d)
    tree = shapely.STRtree(tl)
    lo, hi = np.minimum(a, b) - distance, np.maximum(a, b) + distance
    qi, ti = tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    magnitude = max(float(np.abs(c).max()), float(np.abs(d).max()))
    magnitude = max(magnitude, float(np.abs(lo).max()), float(np.abs(hi).max()))
    slack = 1e-9 * (1.0 + magnitude)
    flag = segments_within(a, b, c, d, qi, ti, distance, slack)
    unsure = np.flatnonzero(flag == 2)
    if len(unsure):
        q = qi[unsure]
        with np.errstate(invalid="ignore"):
            flag[unsure] = shapely.dwithin(segment_lines(a[q], b[q]), tl[ti[unsure]], distance)
    keep = flag == 1
    qi, ti = qi[keep], ti[keep]
    order = np.lexsort((ti, qi))
    return qi[order].astype(np.int64), ti[order].astype(np.int64)


def _points_reference(p, a, b, distance):
    """``PointIndex.within`` over an STRtree, as it was: GEOS's own query."""
    if len(p) == 0 or len(a) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    tree = shapely.STRtree(shapely.points(p))
    pairs = tree.query(segment_lines(a, b), predicate="dwithin", distance=distance)
    order = np.lexsort((pairs[1], pairs[0]))
    return pairs[0][order].astype(np.int64), pairs[1][order].astype(np.int64)


#: Scales from tiny to huge (1e100: squared distances still do not overflow).
_SCALES = [1.0, 1e-3, 1e4, 1e-12, 1e12, 1e100]


@st.composite
def cases(draw):
    """Query segments, indexed segments and points, and a distance.

    Coordinates come from a small pool of lattice or free values, so segments share
    lines and ends, cross, touch and have zero length; some ends are offset by one
    subnormal or tiny step; the distance is sometimes exactly one of the distances
    between the items, so pairs sit exactly at the bound.
    """
    scale = draw(st.sampled_from(_SCALES))
    lattice = draw(st.booleans())
    if lattice:
        pool = [float(v) for v in range(-4, 5)]
    else:
        pool = [draw(st.integers(-6_000_000, 6_000_000)) / 1e6 for _ in range(6)]

    def coord():
        v = draw(st.sampled_from(pool)) * scale
        bump = draw(st.sampled_from([0.0, 0.0, 0.0, 5e-324, 1e-310, 1e-160, 1e-9 * scale]))
        return v + bump

    def points(n):
        return np.array([[coord(), coord()] for _ in range(n)], dtype=float).reshape(-1, 2)

    def segments(n):
        a = points(n)
        b = points(n)
        # Some zero-length segments.
        same = np.array([draw(st.booleans()) and draw(st.booleans()) for _ in range(n)])
        if n:
            b[same] = a[same]
        return a, b

    a, b = segments(draw(st.integers(0, 10)))
    c, d = segments(draw(st.integers(0, 25)))
    p = points(draw(st.integers(0, 25)))
    kind = draw(st.sampled_from(["fixed", "fixed", "exact", "zero"]))
    if kind == "zero":
        distance = 0.0
    elif kind == "exact" and len(a) and (len(c) or len(p)):
        # Exactly the GEOS distance of one pair: that pair sits on the bound.
        q = draw(st.integers(0, len(a) - 1))
        if len(c) and (not len(p) or draw(st.booleans())):
            t = draw(st.integers(0, len(c) - 1))
            other = shapely.linestrings([[c[t], d[t]]])[0]
        else:
            t = draw(st.integers(0, len(p) - 1))
            other = shapely.points(p[t])
        with np.errstate(invalid="ignore"):
            distance = float(shapely.distance(shapely.linestrings([[a[q], b[q]]])[0], other))
        if not np.isfinite(distance):
            distance = 1.0 * scale
    else:
        distance = draw(st.sampled_from([0.5, 1.0, 2.0, 3.7])) * scale
    return a, b, c, d, p, distance


@settings(max_examples=400, deadline=None)
@given(cases())
def test_grid_segment_index_answers_as_the_strtree(case):
    a, b, c, d, _, distance = case
    index = SegmentIndex(c, d, grid=True)
    want = _segments_reference(c, d, a, b, distance)
    got = index.within(a, b, distance)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert got[0].dtype == want[0].dtype == np.int64
    # With the query lines given, the same answer; and the tree flavour agrees too.
    if len(a):
        got = index.within(a, b, distance, segment_lines(a, b))
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    tree = SegmentIndex(c, d).within(a, b, distance)
    assert np.array_equal(tree[0], want[0]) and np.array_equal(tree[1], want[1])


@settings(max_examples=400, deadline=None)
@given(cases())
def test_grid_point_index_answers_as_geos(case):
    a, b, _, _, p, distance = case
    index = PointIndex(p, grid=True)
    want = _points_reference(p, a, b, distance)
    got = index.within(a, b, distance)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert got[0].dtype == want[0].dtype == np.int64
    if len(a):
        got = index.within(a, b, distance, segment_lines(a, b))
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    tree = PointIndex(p).within(a, b, distance)
    assert np.array_equal(tree[0], want[0]) and np.array_equal(tree[1], want[1])


@st.composite
def boxes(draw):
    """Boxes (some of zero size, some huge, some sharing sides exactly)."""
    scale = draw(st.sampled_from([*_SCALES, 1e300]))
    pool = [float(v) * scale for v in range(-5, 6)] + [0.5 * scale, 1e-310]

    def box_set(n):
        x = np.array([[draw(st.sampled_from(pool)) for _ in range(4)] for _ in range(n)])
        x = x.reshape(-1, 4)
        lo = np.minimum(x[:, :2], x[:, 2:])
        hi = np.maximum(x[:, :2], x[:, 2:])
        return lo, hi

    return box_set(draw(st.integers(0, 40))), box_set(draw(st.integers(0, 10)))


@settings(max_examples=300, deadline=None)
@given(boxes())
def test_grid_query_gives_the_strtree_envelope_pairs(case):
    (tlo, thi), (qlo, qhi) = case
    got = BoxGrid.build(tlo, thi).query(qlo, qhi)
    got_pairs = list(zip(got[0].tolist(), got[1].tolist(), strict=True))
    assert got_pairs == sorted(set(got_pairs))  # each pair once, sorted
    tree = shapely.STRtree(shapely.box(tlo[:, 0], tlo[:, 1], thi[:, 0], thi[:, 1]))
    qi, ti = tree.query(shapely.box(qlo[:, 0], qlo[:, 1], qhi[:, 0], qhi[:, 1]))
    assert got_pairs == sorted(zip(qi.tolist(), ti.tolist(), strict=True))


def test_long_items_keep_the_grid_small():
    # Many items spanning the whole floor: the grid coarsens instead of listing each
    # in every cell.
    n = 2000
    rng = np.random.default_rng(0)
    lo = np.column_stack([np.zeros(n), rng.uniform(0, 1000, n)])
    hi = np.column_stack([np.full(n, 1000.0), lo[:, 1] + 1.0])
    grid = BoxGrid.build(lo, hi)
    assert len(grid.items) <= 8 * n + 64
    qi, ti = grid.query(np.array([[500.0, 500.0]]), np.array([[500.0, 500.0]]))
    want = np.flatnonzero((lo[:, 1] <= 500.0) & (hi[:, 1] >= 500.0))
    assert sorted(ti.tolist()) == want.tolist() and set(qi.tolist()) <= {0}


def test_point_screen_leaves_degenerate_queries_to_geos():
    a = np.array([[0.0, 0.0], [0.0, 0.0]])
    b = np.array([[0.0, 0.0], [1e-310, 0.0]])
    p = np.array([[0.0, 0.5]])
    flag = points_within(a, b, p, np.array([0, 1]), np.array([0, 0]), 1.0, 1e-9)
    assert flag.tolist() == [2, 2]


def _decided_as_numpy(flag, d, bound):
    """Every pair the screen decides (1 or 0) is decided as numpy's distance decides it."""
    sure = flag != 2
    assert np.array_equal(flag[sure] == 1, d[sure] <= bound[sure])


@settings(max_examples=400, deadline=None)
@given(cases(), st.sampled_from([0.0, 1e-9, -1e-9, 0.5, -0.5]))
def test_distance_screen_agrees_with_numpy(case, offset):
    a, b, c, d, p, distance = case
    if len(a) == 0:
        return
    # Every pair, bounds at the numpy distance itself (ties), or a little off it.
    qi, ti = np.meshgrid(np.arange(len(a)), np.arange(len(c)), indexing="ij")
    qi, ti = qi.ravel(), ti.ravel()
    with np.errstate(all="ignore"):
        dist = segment_distance(a[qi], b[qi], c[ti], d[ti])
    for bound in (dist + offset * dist, np.full(len(qi), distance)):
        _decided_as_numpy(screen_pairs(a, b, c, d, qi, ti, bound, 1e-9), dist, bound)
    qi, ti = np.meshgrid(np.arange(len(a)), np.arange(len(p)), indexing="ij")
    qi, ti = qi.ravel(), ti.ravel()
    with np.errstate(all="ignore"):
        dist = point_segment_distance(p[ti], a[qi], b[qi])
    for bound in (dist + offset * dist, np.full(len(qi), distance)):
        _decided_as_numpy(screen_pairs(a, b, p, None, qi, ti, bound, 1e-9), dist, bound)


def _split_reference(sub, parts):
    """The checker's numpy split of sub-arcs, as it was."""
    k = len(sub)
    c = np.repeat(sub, parts, axis=0)
    j = np.tile(np.arange(parts, dtype=float), k)
    u0, u1 = j / parts, (j + 1) / parts
    return np.stack([_blossom(c, u0, u0), _blossom(c, u0, u1), _blossom(c, u1, u1)], axis=1)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 6),
    st.sampled_from([1, 2, 4, 7]),
    st.sampled_from([1.0, 1e-3, 1e5, 1e-200, 1e100]),
    st.integers(0, 2**32 - 1),
)
def test_split_is_numpys_to_the_bit(k, parts, scale, seed):
    rng = np.random.default_rng(seed)
    sub = rng.normal(size=(k, 3, 2)) * scale * 10 ** rng.uniform(-3, 3)
    want = _split_reference(sub, parts)
    got = split_quadratics(sub, parts)
    assert got.shape == want.shape and got.tobytes() == want.tobytes()


def _sample_reference(pieces, edges, chord_error):
    """``sample_smoothed`` as it was in numpy: (a, b, err, edge, piece, t0, t1)."""

    def quad_at(c, t):
        t = t[:, None]
        s = 1.0 - t
        return s * s * c[:, 0] + 2.0 * s * t * c[:, 1] + t * t * c[:, 2]

    line = np.array([p.kind == "line" for p in pieces])
    quads = np.array(
        [
            p.points
            if p.kind == "quadratic"
            else np.array([p.points[0], p.points.mean(axis=0), p.points[1]])
            for p in pieces
        ]
    )
    bend = quads[:, 0] - 2.0 * quads[:, 1] + quads[:, 2]
    size = np.hypot(bend[:, 0], bend[:, 1])
    steps = np.maximum(2, np.ceil(np.sqrt(size / 4.0 / chord_error))).astype(np.int64)
    steps = np.where(line, 1, steps + steps % 2)
    first = np.concatenate([[0], np.cumsum(steps)[:-1]])
    owner = np.repeat(np.arange(len(pieces)), steps)
    j = np.arange(len(owner)) - first[owner]
    n = steps[owner]
    step = 1.0 / n.astype(float)
    t0 = j.astype(float) * step
    t1 = np.where(j + 1 == n, 1.0, (j + 1).astype(float) * step)
    c = quads[owner]
    a, b = quad_at(c, t0), quad_at(c, t1)
    on_line = line[owner]
    a[on_line] = c[on_line, 0]
    b[on_line] = c[on_line, 2]
    nf = steps.astype(float)
    errs = np.where(line, 0.0, size / (4.0 * nf * nf))[owner]
    edge_of = np.array(edges, dtype=np.int64).reshape(-1, 2)
    edge = np.where(on_line | (j < n // 2), edge_of[owner, 0], edge_of[owner, 1])
    return a, b, errs, edge, c, t0, t1


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 12),
    st.sampled_from([1.0, 1e-3, 1e5, 1e-100, 1e100]),
    st.floats(1e-4, 1.0),
    st.integers(0, 2**32 - 1),
)
def test_sampling_is_numpys_to_the_bit(k, scale, chord, seed):
    rng = np.random.default_rng(seed)
    off = rng.uniform(-1e4, 1e4, 2) * scale
    pieces = tuple(
        Piece("line", rng.normal(size=(2, 2)) * scale + off)
        if rng.random() < 0.4
        else Piece("quadratic", rng.normal(size=(3, 2)) * scale + off)
        for _ in range(k)
    )
    edges = tuple((int(e), int(e) + int(rng.integers(0, 2))) for e in rng.integers(0, 9, k))
    got = sample_smoothed(Smoothed(pieces, edges, None), chord * scale)
    want = _sample_reference(pieces, edges, chord * scale)
    for name, w in zip(("a", "b", "err", "edge", "piece", "t0", "t1"), want, strict=True):
        g = getattr(got, name)
        assert g.dtype == w.dtype and g.shape == w.shape and g.tobytes() == w.tobytes(), name


@st.composite
def _near_case(draw):
    n = draw(st.integers(1, 60))
    m = draw(st.integers(1, 40))
    scale = draw(st.sampled_from([1.0, 100.0, 1e-3]))
    shift = draw(st.sampled_from([0.0, 1e6]))
    rng = np.random.default_rng(draw(st.integers(0, 10_000)))
    c = rng.uniform(0, 20, (n, 2))
    d = c + rng.normal(0, 2, (n, 2)) * draw(st.sampled_from([0.0, 1.0]))
    a = rng.uniform(-5, 25, (m, 2))
    # Long diagonals, horizontal and vertical runs, points.
    kind = rng.integers(0, 4, m)
    run = rng.uniform(-30, 30, (m, 2))
    run[kind == 1, 1] = 0.0  # horizontal
    run[kind == 2, 0] = 0.0  # vertical
    run[kind == 3] = 0.0  # a point
    b = a + run
    pad = draw(st.sampled_from([0.0, 0.3, 2.0]))
    return c * scale + shift, d * scale + shift, a * scale + shift, b * scale + shift, pad * scale


@settings(max_examples=200, deadline=None)
@given(_near_case())
def test_query_near_keeps_every_near_pair_of_the_box_query(case):
    c, d, a, b, pad = case
    grid = BoxGrid.build(np.minimum(c, d), np.maximum(c, d))
    near_q, near_t = grid.query_near(a, b, pad)
    box_q, box_t = grid.query(np.minimum(a, b) - pad, np.maximum(a, b) + pad)
    near = set(zip(near_q.tolist(), near_t.tolist(), strict=True))
    boxed = set(zip(box_q.tolist(), box_t.tolist(), strict=True))
    # A subset of the box query's pairs, sorted by query then item, each once.
    assert near <= boxed and len(near) == len(near_q)
    order = np.lexsort((near_t, near_q))
    assert np.array_equal(order, np.arange(len(near_q)))
    # Every pair within the pad (GEOS distance, with a margin for its rounding) is kept.
    dist = shapely.distance(segment_lines(a[box_q], b[box_q]), segment_lines(c[box_t], d[box_t]))
    slack = 1e-9 * (1.0 + float(np.abs(np.concatenate([a, b, c, d])).max()))
    must = {
        (q, t)
        for q, t, r in zip(box_q.tolist(), box_t.tolist(), dist.tolist(), strict=True)
        if r <= pad + slack
    }
    assert must <= near, sorted(must - near)[:5]
