"""The batched arc kernels give the bits of the one-arc functions they replace.

Plans are byte-for-byte deterministic and the planner's and verifier's verdicts
hang on these numbers (radius >= R, chord errors, sample points), so the batched
versions must not differ in the last bit, on ordinary arcs, degenerate ones
(collinear, coincident points) and arcs far from the origin.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nipath.geometry import quad_chord_error, quad_min_radius, quad_points
from nipath.geometry.bezier import quad_min_radii
from nipath.geometry.grid import pieces_as_quadratics, sample_quadratics
from nipath.pieces import Piece, sample_path, steps_for
from nipath.verify import _del_min_radii, _del_min_radius

coordinate = st.floats(-1e3, 1e3, allow_nan=False).map(lambda v: round(v, 3))
offset = st.sampled_from([0.0, 1e6, -3e8])


@st.composite
def arcs(draw: st.DrawFn) -> np.ndarray:
    """Control points of quadratic arcs, some collinear or with coincident points."""
    n = draw(st.integers(1, 12))
    shift = draw(offset)
    out = []
    for _ in range(n):
        p = [[draw(coordinate), draw(coordinate)] for _ in range(3)]
        kind = draw(st.sampled_from(["free", "collinear", "repeat"]))
        if kind == "collinear":
            p[1] = [(p[0][0] + p[2][0]) / 2.0, (p[0][1] + p[2][1]) / 2.0]
        elif kind == "repeat":
            p[1] = list(p[0])
        out.append(p)
    return np.array(out) + shift


@settings(max_examples=300, deadline=None)
@given(arcs())
def test_min_radii_of_many_arcs_are_those_of_each(ctrl: np.ndarray) -> None:
    batched = quad_min_radii(ctrl)
    each = [quad_min_radius(*c) for c in ctrl]
    assert [math.copysign(1, r) for r in batched] == [math.copysign(1, r) for r in each]
    assert batched == each


@settings(max_examples=300, deadline=None)
@given(arcs())
def test_verifier_radii_of_many_arcs_are_those_of_each(ctrl: np.ndarray) -> None:
    assert _del_min_radii(list(ctrl)) == [_del_min_radius(*c) for c in ctrl]


@st.composite
def paths(draw: st.DrawFn) -> tuple[tuple[Piece, ...], float]:
    """A chain of lines and arcs (joined end to end) and a chord error."""
    ctrl = draw(arcs())
    line = draw(st.lists(st.booleans(), min_size=len(ctrl), max_size=len(ctrl)))
    pieces = []
    at = ctrl[0, 0]
    for c, is_line in zip(ctrl, line, strict=True):
        pts = np.array([at, c[2]]) if is_line else np.array([at, c[1], c[2]])
        pieces.append(Piece("line" if is_line else "quadratic", pts))
        at = c[2]
    return tuple(pieces), draw(st.sampled_from([1e-3, 0.01, 0.5]))


@settings(max_examples=300, deadline=None)
@given(paths())
def test_pieces_as_quadratics_match_steps_for_and_the_chord_error(
    case: tuple[tuple[Piece, ...], float],
) -> None:
    pieces, chord = case
    line = np.array([p.kind == "line" for p in pieces])
    quads, steps, first, err = pieces_as_quadratics(
        np.concatenate([p.points for p in pieces]), line, chord, midpoint=True
    )
    assert steps.tolist() == [steps_for(p, chord) for p in pieces]
    assert first.tolist() == np.concatenate([[0], np.cumsum(steps)[:-1]]).tolist()
    for p, q, n, e in zip(pieces, quads, steps.tolist(), err.tolist(), strict=True):
        if p.kind == "line":
            assert e == 0.0
            mid = (p.points[0] + p.points[1]) / 2.0
            assert q.tolist() == [p.points[0].tolist(), mid.tolist(), p.points[1].tolist()]
        else:
            assert q.tolist() == p.points.tolist()
            assert e == quad_chord_error(*p.points, n)


@settings(max_examples=300, deadline=None)
@given(paths())
def test_sampled_paths_are_the_points_of_each_piece(case: tuple[tuple[Piece, ...], float]) -> None:
    pieces, chord = case
    pts = sample_path(pieces, chord)
    want = [pieces[0].points[0].tolist()]
    for p in pieces:
        if p.kind == "line":
            want.append(p.points[1].tolist())
        else:
            n = steps_for(p, chord)
            want += quad_points(*p.points, np.arange(1, n + 1) / n).tolist()
    assert pts.tolist() == want
    line = np.array([p.kind == "line" for p in pieces])
    quads, steps, first, _ = pieces_as_quadratics(
        np.concatenate([p.points for p in pieces]), line, chord, midpoint=False
    )
    assert sample_quadratics(quads, line, steps, first).tolist() == want
