"""Faster paths give the same answers as the straightforward ones they replace."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import shapely

from nipath.geometry import obstacles_from_geometry

verify_module = importlib.import_module("nipath.verify")


def _rings(pieces):  # type: ignore[no-untyped-def]
    return [[r.tolist() for r in p.rings] for p in pieces]


@pytest.mark.parametrize("seed", range(4))
def test_cleaned_rings_from_the_memo_are_the_fresh_ones(seed: int) -> None:
    rng = np.random.default_rng(seed)
    memo: dict[bytes, np.ndarray] = {}
    union = None
    for _ in range(12):
        # Corridor-like shapes that overlap, enclose holes and stand apart.
        a, b = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        shape = shapely.LineString([a, (a + b) / 2 + rng.normal(0, 10, 2), b]).buffer(
            rng.uniform(1, 6), quad_segs=2
        )
        union = shape if union is None else union.union(shape)
        fresh = obstacles_from_geometry(union, tolerance=1e-9)
        cached = obstacles_from_geometry(union, tolerance=1e-9, memo=memo)
        assert _rings(cached) == _rings(fresh)
        assert [p.sources for p in cached] == [p.sources for p in fresh]
    assert memo


def test_arc_lengths_agree_with_adaptive_quadrature() -> None:
    rng = np.random.default_rng(0)
    arcs = rng.uniform(-100, 100, (300, 3, 2))
    # Degenerate ones too: a straight arc, a fold back, a cusp, a zero leg.
    odd = np.array(
        [
            [[0, 0], [1, 0], [2, 0]],
            [[0, 0], [5, 0], [4, 0]],
            [[0, 0], [1, 1e-12], [0, 0]],
            [[0, 0], [0, 0], [1, 1]],
            [[0, 0], [1, 0], [0.5, 1e-9]],
        ],
        dtype=float,
    )
    arcs = np.concatenate([arcs, odd])
    fast = verify_module._quad_lengths(arcs)
    slow = np.array([verify_module._quad_length(*c) for c in arcs])
    assert np.allclose(fast, slow, rtol=1e-10, atol=0.0)


def test_indexed_distance_is_the_distance_to_the_union_where_it_matters() -> None:
    rng = np.random.default_rng(2)
    polys = [shapely.Point(rng.uniform(0, 100, 2)).buffer(rng.uniform(1, 5), 2) for _ in range(30)]
    region = shapely.unary_union(polys)
    parts = shapely.get_parts(region)
    tree = shapely.STRtree(parts)
    a, b = rng.uniform(0, 100, (500, 2)), rng.uniform(0, 100, (500, 2))
    b = a + (b - a) * rng.uniform(0, 0.2, (500, 1))
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    reach = rng.uniform(0, 3, 500)
    got = verify_module._distance_within(tree, parts, lines, reach, 1e-9)
    want = shapely.distance(region, lines)
    near = want <= reach
    assert near.any() and (~near).any()
    assert np.array_equal(got[near], want[near])
    assert np.all(got[~near] > reach[~near])


def _samples_piece_by_piece(smoothed, chord_error):  # type: ignore[no-untyped-def]
    """The per-piece sampling that sample_smoothed vectorises (its former code)."""
    from nipath.geometry import quad_chord_error, quad_points
    from nipath.pieces import steps_for

    pts, errs, edges, t0s, t1s = [], [], [], [], []
    for piece, (first, second) in zip(smoothed.pieces, smoothed.edges, strict=True):
        n = steps_for(piece, chord_error)
        grid = np.linspace(0.0, 1.0, n + 1)
        t0s.append(grid[:-1])
        t1s.append(grid[1:])
        if piece.kind == "line":
            pts.append(piece.points)
            errs.append(np.zeros(1))
            edges.append(np.array([first]))
            continue
        c = piece.points
        pts.append(quad_points(c[0], c[1], c[2], grid))
        errs.append(np.full(n, quad_chord_error(c[0], c[1], c[2], n)))
        edges.append(np.where(np.arange(n) < n // 2, first, second))
    return {
        "a": np.concatenate([p[:-1] for p in pts]),
        "b": np.concatenate([p[1:] for p in pts]),
        "err": np.concatenate(errs),
        "edge": np.concatenate(edges),
        "t0": np.concatenate(t0s),
        "t1": np.concatenate(t1s),
    }


def _random_smoothed(seed: int):  # type: ignore[no-untyped-def]
    """A random five-leg reference path with its corners rounded (skip if none fits)."""
    from nipath.geometry import Tolerance
    from nipath.rounding import round_corners
    from nipath.smoothing import Smoothed

    rng = np.random.default_rng(seed)
    ref = np.cumsum(rng.uniform(-40, 40, (6, 2)), axis=0)
    smoothed = round_corners(ref, turning_radius=3.0, tolerance=Tolerance(400.0))
    if not isinstance(smoothed, Smoothed):
        pytest.skip("no fit")
    return smoothed


@pytest.mark.parametrize("seed", range(6))
def test_vectorised_sampling_is_the_piece_by_piece_sampling(seed: int) -> None:
    from nipath.collision import sample_smoothed

    smoothed = _random_smoothed(seed)
    for chord in (1e-3, 0.05, 2.0):
        got = sample_smoothed(smoothed, chord)
        want = _samples_piece_by_piece(smoothed, chord)
        for name, value in want.items():
            assert np.array_equal(getattr(got, name), value), name


@pytest.mark.parametrize("seed", range(6))
def test_vectorised_path_sampling_is_the_piece_by_piece_one(seed: int) -> None:
    from nipath.geometry import quad_points
    from nipath.pieces import sample_path, steps_for

    smoothed = _random_smoothed(seed)
    for chord in (1e-3, 0.05, 2.0):
        want = [smoothed.pieces[0].start[None, :]]
        for p in smoothed.pieces:
            n = steps_for(p, chord)
            if p.kind == "line":
                want.append(p.points[1:])
            else:
                c = p.points
                want.append(quad_points(c[0], c[1], c[2], np.arange(1, n + 1) / n))
        assert np.array_equal(sample_path(smoothed.pieces, chord), np.concatenate(want))
