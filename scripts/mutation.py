"""Mutation testing of the certifiers with cosmic-ray (run it as ``scripts/mutation``).

Each module is mutated one small change at a time and the tests that exercise it are run
against every mutant; a mutant the tests still pass on has *survived*: a change to the
certifier that no test notices.  The modules and their tests are in ``TARGETS``.

The operators are four families, chosen with ``--ops`` (all four by default):

- ``comparison``: ``<``/``<=``/``>``/``>=`` to their boundary and their negation
  (``<`` to ``<=`` and to ``>=``), ``==``/``!=`` and ``is``/``is not`` swapped
  (cosmic-ray's own ``ReplaceComparisonOperator`` operators);
- ``boolean``: a ``not`` added to an ``if``/``while``/``assert``/ternary condition or
  a ``not`` removed, ``and``/``or`` swapped, ``True``/``False`` swapped (cosmic-ray's);
- ``constant``: a numeric literal in an expression changed, an integer by one either
  way, a float tenfold either way (a tolerance loosened or tightened by ten); literals in
  subscripts, shapes and ``axis=`` arguments are left alone (their mutants only crash),
  and so are those in f-strings;
- ``statement``: a statement replaced by ``pass``: a bare call (``out.append(v)``), an
  augmented assignment, ``return``, ``raise``, ``continue`` and ``break``.

The last two are operators of this file, given to cosmic-ray as an operator provider.
Nothing mutates a string literal or a docstring, and a line with ``# pragma: no mutate``
is left alone.  ``--ops`` also takes ``arithmetic`` (``+``/``-`` and ``*``/``/``
swapped), which is off by default.

Nothing in the work tree is touched: the mutants are made in a temporary clone
(``git clone`` of HEAD, or with ``--worktree`` a copy of the work tree's files, committed
or not) that is removed afterwards, so a crash cannot leave a mutated source behind.
The tests run one mutant at a time, ``pytest -x`` with the ``ci`` Hypothesis profile
(derandomised), each in a fresh interpreter.  A first run of the unmutated tests under
coverage records which tests run each line; a mutant then runs only the tests that run
its line (all of them for a line run only at import, a module constant say, and none
for a line that no test runs: that mutant survives without a run).  ``--all-tests``
runs every test on every mutant instead, about three times slower.

Each mutant's result is appended to ``bench/out/mutation-<module>.progress.jsonl`` as it
comes, and ``--resume`` goes on with a stopped run where it stopped (the module's source
and the options must be the same).

``--sample N --seed S`` runs a seeded random sample of N mutants of each module (the
same seed and source give the same sample).  For each module it writes
``bench/out/mutation-<module>.txt`` (the score and every survivor: location, function,
operator and the changed line), ``.json`` (the same, for tests) and ``.sqlite`` (the
cosmic-ray session: ``cr-report bench/out/mutation-verify.sqlite`` reads it), and
prints a table.  The score is the share of the mutants run that a test killed; the
report gives it net of the survivors shown equivalent (``EQUIVALENT``, each with its
reason) too.  Exit status 0 unless the tool itself failed (an unmutated module fails
its tests, say: ``--deselect`` leaves such a test out); ``--min-score`` makes a score
below it fail too.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import hashlib
import json
import os
import random
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import parso.python.tree as pt
import parso.tree
from cosmic_ray import plugins
from cosmic_ray.ast import ast_nodes, get_ast_from_path
from cosmic_ray.ast.ast_query import ASTQuery
from cosmic_ray.mutating import mutate_and_test
from cosmic_ray.operators.operator import Example, Operator
from cosmic_ray.work_db import WorkDB, use_db
from cosmic_ray.work_item import MutationSpec, TestOutcome, WorkerOutcome, WorkItem, WorkResult

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Target:
    """A module to mutate and the tests that exercise it."""

    path: str
    tests: tuple[str, ...]
    # Also run every test file that imports the module (found with a grep).
    importers: bool = False
    doctests: tuple[str, ...] = field(default_factory=tuple)


_VERIFY_TESTS = (
    "tests/unit/test_verify*.py",
    "tests/unit/test_coordination*.py",
    "tests/unit/test_speed_equivalence.py",
    "tests/property/test_batched_arcs.py",
    "tests/property/test_verify_footprint.py",
    "tests/property/test_execution.py",
)
TARGETS = {
    # The verifier and the time certifier it calls: the same tests, and both modules'
    # doctests.
    "verify": Target(
        "nipath/verify.py", _VERIFY_TESTS, doctests=("nipath/verify.py", "nipath/coordination.py")
    ),
    "coordination": Target(
        "nipath/coordination.py",
        _VERIFY_TESTS,
        doctests=("nipath/verify.py", "nipath/coordination.py"),
    ),
    "collision": Target(
        "nipath/collision.py",
        (
            "tests/property/test_collision_head.py",
            "tests/unit/test_collision*.py",
            "tests/unit/test_scale_limits.py",
        ),
        importers=True,
        doctests=("nipath/collision.py",),
    ),
}


# -- the operators this file adds ---------------------------------------------------------


_SHAPE_CALLS = ("reshape", "empty", "zeros", "ones", "full")


def _left_alone(leaf: parso.tree.NodeOrLeaf) -> bool:
    """Whether a literal is one the constant operator leaves alone.

    That is one in a subscript, a shape (``reshape``, ``np.empty`` and the like) or an
    ``axis=`` argument, whose mutants only crash, or in an f-string (a message).
    """
    node = leaf.parent
    child: parso.tree.NodeOrLeaf = leaf
    while node is not None and node.type not in ("simple_stmt", "suite", "file_input"):
        if node.type == "fstring":
            return True
        if node.type == "trailer" and node.children[0].type == "operator":
            bracket = node.children[0].value  # type: ignore[attr-defined]
            if bracket == "[":
                return True
            before = node.get_previous_sibling()
            if bracket == "(" and before is not None and before.type == "trailer":
                before = before.children[-1]  # type: ignore[attr-defined]
            if bracket == "(" and getattr(before, "value", None) in _SHAPE_CALLS:
                return True
        if node.type == "argument" and node.children[0].type == "name":
            name = node.children[0].value  # type: ignore[attr-defined]
            if name in ("axis", "dtype", "ndmin", "maxsplit") and child is node.children[-1]:
                return True
        child, node = node, node.parent
    return False


def _constant_mutants(value: str) -> list[str]:
    """Return the replacements of a numeric literal: an int by one, a float tenfold."""
    try:
        number = ast.literal_eval(value)
    except (SyntaxError, ValueError):
        return []
    if isinstance(number, bool) or not isinstance(number, int | float):
        return []
    if isinstance(number, int):
        return [repr(number + 1), repr(number - 1)]
    if number == 0.0:
        return ["1.0"]
    return [repr(number * 10.0), repr(number / 10.0)]


class ScaleConstant(Operator):
    """An integer literal by one either way, a float literal tenfold either way."""

    def mutation_positions(self, node: Any) -> Iterator[tuple[Any, Any]]:
        """Yield a position for each replacement of a numeric literal."""
        if isinstance(node, pt.Number) and not _left_alone(node):
            for _ in _constant_mutants(node.value):
                yield (node.start_pos, node.end_pos)

    def mutate(self, node: Any, index: int) -> Any:
        """Return the literal's ``index``-th replacement."""
        new = _constant_mutants(node.value)[index]
        return pt.Number(new, node.start_pos, prefix=node.prefix)

    @classmethod
    def examples(cls) -> tuple[Example, ...]:
        """Show what the operator does."""
        return (
            Example("x = y * 2", "x = y * 3"),
            Example("x = y * 2", "x = y * 1", occurrence=1),
            Example("x = y < 1e-09", "x = y < 1e-08"),
            Example("x = y < 1e-09", "x = y < 1e-10", occurrence=1),
        )


_REMOVABLE = {"return_stmt", "raise_stmt"}


def _removable(stmt: parso.tree.NodeOrLeaf) -> bool:
    """Whether a simple statement is one that statement removal takes out."""
    if stmt.type in _REMOVABLE:
        return True
    if stmt.type == "keyword":
        return stmt.value in ("continue", "break")  # type: ignore[attr-defined]
    if stmt.type == "expr_stmt":
        op = stmt.children[1]  # type: ignore[attr-defined]
        return op.type == "operator" and op.value not in ("=", ":") and op.value.endswith("=")
    if stmt.type == "atom_expr":  # a bare call: out.append(v)
        last = stmt.children[-1]  # type: ignore[attr-defined]
        return last.type == "trailer" and last.children[0].value == "("
    return False


class RemoveStatement(Operator):
    """A bare call, augmented assignment, return, raise, continue or break made ``pass``."""

    def mutation_positions(self, node: Any) -> Iterator[tuple[Any, Any]]:
        """Yield the position of a removable statement."""
        if node.type == "simple_stmt" and len(node.children) == 2 and _removable(node.children[0]):
            stmt = node.children[0]
            yield (stmt.start_pos, stmt.end_pos)

    def mutate(self, node: Any, index: int) -> Any:
        """Replace the statement by ``pass``, keeping its indentation and comments."""
        stmt = node.children[0]
        prefix = stmt.get_first_leaf().prefix
        node.children[0] = pt.Keyword("pass", stmt.start_pos, prefix=prefix)
        node.children[0].parent = node
        return node

    @classmethod
    def examples(cls) -> tuple[Example, ...]:
        """Show what the operator does."""
        return (
            Example("out.append(v)\n", "pass\n"),
            Example("def f():\n    return 1\n", "def f():\n    pass\n"),
            Example("n += 1\n", "pass\n"),
        )


class _Provider:
    """The operators of this file, as a cosmic-ray operator provider (``nipath/...``)."""

    _OPERATORS: ClassVar[dict[str, type[Operator]]] = {
        "ScaleConstant": ScaleConstant,
        "RemoveStatement": RemoveStatement,
    }

    def __iter__(self) -> Iterator[str]:
        return iter(self._OPERATORS)

    def __getitem__(self, name: str) -> type[Operator]:
        return self._OPERATORS[name]


# cosmic-ray finds its providers through entry points; this one is registered here, in the
# process that enumerates and applies the mutants (the local distributor runs in-process).
plugins.OPERATOR_PROVIDERS["nipath"] = _Provider()

_CMP = ("Lt_LtE", "Lt_GtE", "LtE_Lt", "LtE_Gt", "Gt_GtE", "Gt_LtE", "GtE_Gt", "GtE_Lt")
FAMILIES: dict[str, tuple[str, ...]] = {
    "comparison": tuple(f"core/ReplaceComparisonOperator_{p}" for p in _CMP)
    + tuple(
        f"core/ReplaceComparisonOperator_{p}"
        for p in ("Eq_NotEq", "NotEq_Eq", "Is_IsNot", "IsNot_Is")
    ),
    "boolean": (
        "core/AddNot",
        "core/ReplaceUnaryOperator_Delete_Not",
        "core/ReplaceAndWithOr",
        "core/ReplaceOrWithAnd",
        "core/ReplaceTrueWithFalse",
        "core/ReplaceFalseWithTrue",
    ),
    "constant": ("nipath/ScaleConstant",),
    "statement": ("nipath/RemoveStatement",),
    "arithmetic": tuple(
        f"core/ReplaceBinaryOperator_{p}" for p in ("Add_Sub", "Sub_Add", "Mul_Div", "Div_Mul")
    ),
}
DEFAULT_FAMILIES = ("comparison", "boolean", "constant", "statement")

# Survivors shown to be equivalent, each with the reason, which the report prints beside
# it.  The key is the module and the changed line before and after (stripped), so that
# it survives edits elsewhere:
#   ("nipath/verify.py", "if b > a:", "if b >= a:"): "b == a is an empty interval",
# "Equivalent" means no input gives a different answer (a verdict, a first collision,
# a set of rejected pairs); where the changed bits are those of a measured length, the
# reason says how far they can move it against the tolerance that reads it.
_V, _C, _K = "nipath/verify.py", "nipath/coordination.py", "nipath/collision.py"
_GRID = (
    "grid= only changes how an index finds its candidates: SegmentIndex and PointIndex "
    "give the same answers either way (nipath/geometry/index.py)"
)
_QUERY = (
    "the index query only selects candidates, each of which is then measured against its "
    "own bound: a wider query (a larger initial, a larger factor) finds a superset, and "
    "the answer is the same"
)
_ROUNDING = (
    "a quadrature rule of another order or grading: the lengths it gives agree to 1e-14 "
    "(relative) with this one's (tests/unit/test_*_mutants.py measure both against a "
    "graded reference to 1e-12), while the checks that read them allow 1e-6 (reports) "
    "or tol.linear (waits)"
)
_HEAD_SAME = (
    "the head shortcut returns the whole path's answer or None (then the whole path is "
    "checked): calling it more or less often, or making it give up more often, changes "
    "the cost only (tests/property/test_collision_head.py)"
)
_FIRST = "an empty candidate list goes on to _close, which returns the same empty array"
EQUIVALENT: dict[tuple[str, str, str], str] = {
    # -- verify.py
    (_V, "return math.inf, 0.0", "pass"): (
        "size 0 means p0 = p1 = p2: the unit is then 1.0, the area 0, and the next return "
        "gives the same (inf, 0.0)"
    ),
    (_V, "if b > a:", "if b >= a:"): "b == a is an empty interval, which quad integrates to 0",
    (
        _V,
        "_split_err(_Chord(ch.robot, _sub(ch.ctrl, 0.0, 0.5), 0.0)),",
        "_split_err(_Chord(ch.robot, _sub(ch.ctrl, 0.0, 0.5), 1.0)),",
    ): "the new chord's error is overwritten at once by _split_err",
    (
        _V,
        "_split_err(_Chord(ch.robot, _sub(ch.ctrl, 0.5, 1.0), 0.0)),",
        "_split_err(_Chord(ch.robot, _sub(ch.ctrl, 0.5, 1.0), 1.0)),",
    ): "the new chord's error is overwritten at once by _split_err",
    (_V, "have = idx >= 0", "have = idx > 0"): (
        "chord 0's line is then built again from its two ends: the same line as the table's"
    ),
    (_V, "line: int = -1", "line: int = -2"): "any negative index means 'not in the table'",
    (
        _V,
        "if want is None or pts is None or pts.shape != (want, 2) or not np.isfinite(pts).all():",
        "if want is None and pts is None or pts.shape != (want, 2) or not np.isfinite(pts).all():",
    ): (
        "pts is None only when the segment is not a dict, and then want is None too; a "
        "known type with a bad shape, or an unknown one with points, fails the shape test"
    ),
    (
        _V,
        "units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 0.0 else 1.0 for size in sizes]",
        "units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 0.0 else 10.0 for size in sizes]",
    ): "size 0 is a point arc, whose area is 0: (inf, 0.0) whatever the unit",
    (
        _V,
        "units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 0.0 else 1.0 for size in sizes]",
        "units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 0.0 else 0.1 for size in sizes]",
    ): "size 0 is a point arc, whose area is 0: (inf, 0.0) whatever the unit",
    (
        _V,
        "units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 0.0 else 1.0 for size in sizes]",
        "units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 1.0 else 1.0 for size in sizes]",
    ): (
        "for size 1.0 the unit becomes 1.0 instead of 2.0, and for size 0 ldexp(1, 0) is "
        "1.0 as well: powers of two, so every step scales exactly and the bits are the same"
    ),
    (
        _V,
        'raw = -np.einsum("ij,ij->i", d0, dd) / np.where(den > 0, den, 1.0)',
        'raw = -np.einsum("ij,ij->i", d0, dd) / np.where(den > 0, den, 10.0)',
    ): "den = 0 means dd = 0, so the numerator is 0 whatever it is divided by",
    (
        _V,
        'raw = -np.einsum("ij,ij->i", d0, dd) / np.where(den > 0, den, 1.0)',
        'raw = -np.einsum("ij,ij->i", d0, dd) / np.where(den > 0, den, 0.1)',
    ): "den = 0 means dd = 0, so the numerator is 0 whatever it is divided by",
    (
        _V,
        "cut = np.where(den > 0, np.clip(raw, 0.0, 1.0), 0.0)",
        "cut = np.where(den >= 0, np.clip(raw, 0.0, 1.0), 0.0)",
    ): "den >= 0 always (a sum of squares), and at den = 0 raw is 0: cut 0 either way",
    (
        _V,
        "cut = np.where(den > 0, np.clip(raw, 0.0, 1.0), 0.0)",
        "cut = np.where(den > -1, np.clip(raw, 0.0, 1.0), 0.0)",
    ): "den >= 0 always (a sum of squares), and at den = 0 raw is 0: cut 0 either way",
    (
        _V,
        "cut = np.where(den > 0, np.clip(raw, 0.0, 1.0), 0.0)",
        "cut = np.where(den > 0, np.clip(raw, 0.0, 1.0), 1.0)",
    ): (
        "den = 0 is a straight arc of constant speed: [0, 1] integrated as [0, 0] + [0, 1] "
        "or [0, 1] + [1, 1], the same sum"
    ),
    (
        _V,
        "doubt = ~(np.abs(fine - coarse) <= _GAUSS_AGREE * np.abs(fine))",
        "doubt = ~(np.abs(fine - coarse) < _GAUSS_AGREE * np.abs(fine))",
    ): (
        "differs only where the two rules differ by exactly the bound (a zero-length arc: "
        "0 = 0), which the adaptive rule then measures again, the same"
    ),
    (_V, "_GAUSS_NODES = 24", "_GAUSS_NODES = 25"): _ROUNDING,
    (_V, "_GAUSS_NODES = 24", "_GAUSS_NODES = 23"): _ROUNDING,
    (
        _V,
        "_GAUSS = (_gauss(_GAUSS_NODES), _gauss(2 * _GAUSS_NODES))",
        "_GAUSS = (_gauss(_GAUSS_NODES), _gauss(3 * _GAUSS_NODES))",
    ): _ROUNDING,
    (_V, "_GAUSS_AGREE = 1e-11", "_GAUSS_AGREE = 9.999999999999999e-11"): (
        "arcs whose two Gauss rules differ by 1e-11 to 1e-10 keep the finer rule's length, "
        "within 1e-10 of the adaptive one; reports are read to 1e-6"
    ),
    (_V, "_GAUSS_AGREE = 1e-11", "_GAUSS_AGREE = 1e-12"): (
        "more arcs are measured again by the adaptive rule, which agrees with the Gauss "
        "rule to 1e-11: the cost changes, not the answer to 1e-6"
    ),
    (_V, "epsrel=1e-12,", "epsrel=1e-11,"): (
        "QUADPACK's error on |B'| split at its minimum is far below either request (the "
        "tests measure it to 1e-12 against a graded reference); reports are read to 1e-6"
    ),
    (_V, "epsrel=1e-12,", "epsrel=1e-13,"): _ROUNDING,
    (_V, "limit=200,", "limit=201,"): (
        "|B'| split at its minimum is smooth on each side: QUADPACK needs a few "
        "subintervals, never 200"
    ),
    (_V, "limit=200,", "limit=199,"): (
        "|B'| split at its minimum is smooth on each side: QUADPACK needs a few "
        "subintervals, never 199"
    ),
    (
        _V,
        "grow = reach * (1.0 + 1e-6) + slack",
        "grow = reach * (1.0 + 1e-07) + slack",
    ): (
        "the boxes must cover the reach only up to the rounding of their corners, which "
        "the slack (tol.separation) alone exceeds: the same candidates"
    ),
    (
        _V,
        "grow = reach * (1.0 + 1e-6) + slack",
        "grow = reach * (10.0 + 1e-6) + slack",
    ): _QUERY,
    (
        _V,
        "noise = 8.0 * tol.rounding / np.minimum(tail_len[:-1], head_len[1:])",
        "noise = 0.8 * tol.rounding / np.minimum(tail_len[:-1], head_len[1:])",
    ): (
        "the vectorised test only spares the exact test (_check_joint, with its own noise) "
        "joints it would pass by a factor two: a smaller noise spares fewer, which the "
        "exact test then passes"
    ),
    (_V, "if len(group) < 2:", "if len(group) < 1:"): "a group of one has no pair i < j",
    (_V, "within = gap + 2 * emax", "within = gap + 3 * emax"): _QUERY,
    # -- coordination.py
    (_C, "_MAX_SPLITS = 160", "_MAX_SPLITS = 159"): (
        "never reached: each round halves the longer chord of a cell, from at most "
        "max(2 gap, scale / 64) down to the resolution tol.separation / 8, so a cell is "
        "decided within 2 log2(16 gap / tol.separation) rounds, under 90 for any gap up "
        "to 1000 times the problem's extent (a larger gap rejects every related pair at "
        "its first corner, the start)"
    ),
    (_C, "for _round in range(_MAX_SPLITS + 1):", "for _round in range(_MAX_SPLITS + 0):"): (
        "never reached: see _MAX_SPLITS = 159"
    ),
    (_C, "_GAUSS_NODES = 24", "_GAUSS_NODES = 25"): _ROUNDING,
    (_C, "_GAUSS_NODES = 24", "_GAUSS_NODES = 23"): _ROUNDING,
    (
        _C,
        "marks = [near + f * (far - near) for f in (0.0, 1 / 64, 1 / 8, 1.0)]",
        "marks = [near + f * (far - near) for f in (0.0, 1 / 63, 1 / 8, 1.0)]",
    ): _ROUNDING,
    (
        _C,
        "marks = [near + f * (far - near) for f in (0.0, 1 / 64, 1 / 8, 1.0)]",
        "marks = [near + f * (far - near) for f in (0.0, 1 / 64, 1 / 7, 1.0)]",
    ): _ROUNDING,
    (_C, "keep = (qi < ti) & (ri != rj)", "keep = (qi >= ti) & (ri != rj)"): (
        "the index returns every pair both ways round; qi == ti is one chord, one robot, "
        "dropped by ri != rj: the same cells, with a and b swapped, and the checks of a "
        "cell are symmetric in the two robots"
    ),
    (
        _C,
        "emax = float(err.max()) if len(err) else 0.0",
        "emax = float(err.max()) if len(err) else 1.0",
    ): "no chords: no pairs, whatever the box",
    (
        _C,
        "grow = (gap + 2 * emax) * (1.0 + 1e-6) + 1e-9 * (1.0 + float(np.abs(a).max()))",
        "grow = (gap + 3 * emax) * (1.0 + 1e-6) + 1e-9 * (1.0 + float(np.abs(a).max()))",
    ): _QUERY,
    (
        _C,
        "grow = (gap + 2 * emax) * (1.0 + 1e-6) + 1e-9 * (1.0 + float(np.abs(a).max()))",
        "grow = (gap + 2 * emax) * (10.0 + 1e-6) + 1e-9 * (1.0 + float(np.abs(a).max()))",
    ): _QUERY,
    (
        _C,
        "grow = (gap + 2 * emax) * (1.0 + 1e-6) + 1e-9 * (1.0 + float(np.abs(a).max()))",
        "grow = (gap + 2 * emax) * (1.0 + 9.999999999999999e-06) + 1e-9 * (1.0 + float("
        "np.abs(a).max()))",
    ): _QUERY,
    (
        _C,
        "n = max(1, math.ceil(total / step)) if step > 0 else 1",
        "n = max(0, math.ceil(total / step)) if step > 0 else 1",
    ): (
        "differs only for a piece of length 0, which then has no chord: its one point is "
        "the end of the piece before it (or the path has a gap, rejected by the path "
        "checks), and a path of length 0 can take part in no wait, so no pair changes"
    ),
    (
        _C,
        't = np.einsum("ij,ij->i", p - s0, d) / np.where(ll > 0, ll, 1.0)',
        't = np.einsum("ij,ij->i", p - s0, d) / np.where(ll > 0, ll, 0.1)',
    ): "ll = 0 is a segment of one point: t is then set to 0 on the next line anyway",
    (
        _C,
        "cross = (o1 * o2 < 0) & (o3 * o4 < 0)",
        "cross = (o1 * o2 <= 0) & (o3 * o4 < 0)",
    ): (
        "o1 o2 = 0 puts an end of b on a's line, and o3 o4 < 0 the lines' meeting point "
        "inside a: that end is the meeting point, on a, and the point-segment distance "
        "already gives 0 (to rounding)"
    ),
    (
        _C,
        "cross = (o1 * o2 < 0) & (o3 * o4 < 0)",
        "cross = (o1 * o2 < 0) & (o3 * o4 <= 0)",
    ): (
        "o3 o4 = 0 puts an end of a on b's line, and o1 o2 < 0 the lines' meeting point "
        "inside b: that end is the meeting point, on b, and the point-segment distance "
        "already gives 0 (to rounding)"
    ),
    (_C, "break", "pass"): (
        "every break of coordination.py leaves a loop whose remaining rounds change "
        "nothing: in incomplete(), nothing moves again; in check_pairs() there are no "
        "cells left (the empty arrays go through the round unchanged, and the next "
        "round's test stops it) or the pair is already rejected (another corner adds it "
        "to the set again)"
    ),
    (_C, "if len(ca.robot) == 0:", "if len(ca.robot) == -1:"): (
        "with no cell left the empty arrays go through the round unchanged, and the loop "
        "ends with the same set"
    ),
    # -- collision.py
    (
        _K,
        "self._obstacles = SegmentIndex(ea, eb, grid=True)",
        "self._obstacles = SegmentIndex(ea, eb, grid=False)",
    ): _GRID,
    (
        _K,
        "self._standing = PointIndex(pts, grid=True) if len(pts) else None",
        "self._standing = PointIndex(pts, grid=False) if len(pts) else None",
    ): _GRID,
    (
        _K,
        "self._accepted = SegmentIndex(np.zeros((0, 2)), np.zeros((0, 2)), grid=True)",
        "self._accepted = SegmentIndex(np.zeros((0, 2)), np.zeros((0, 2)), grid=False)",
    ): _GRID,
    (
        _K,
        "self._accepted = SegmentIndex(self._aa, self._ab, grid=True)",
        "self._accepted = SegmentIndex(self._aa, self._ab, grid=False)",
    ): _GRID,
    (_K, "_HEAD = 16", "_HEAD = 17"): _HEAD_SAME,
    (_K, "_HEAD = 16", "_HEAD = 15"): _HEAD_SAME,
    (_K, "_SPLIT_ROUNDS = 12", "_SPLIT_ROUNDS = 13"): (
        "never reached: a sample's error is at most the chord error tol.sample (1e-5 of "
        "the scale), and four 16-fold cuts bring it below slack / 8 (2.5e-10 of it), "
        "where the sample is decided"
    ),
    (_K, "_SPLIT_ROUNDS = 12", "_SPLIT_ROUNDS = 11"): (
        "never reached: a sample's error is at most the chord error tol.sample (1e-5 of "
        "the scale), and four 16-fold cuts bring it below slack / 8 (2.5e-10 of it), "
        "where the sample is decided"
    ),
    (_K, "return int(parent.min())", "pass"): "never reached: see _SPLIT_ROUNDS = 11",
}
for _before, _after in [
    (
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD < len(samples.a):",
        "if recent is not None and recent[0] != robot and recent[1] < _HEAD < len(samples.a):",
    ),
    (
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD < len(samples.a):",
        "if recent is not None and recent[0] == robot and recent[1] >= _HEAD < len(samples.a):",
    ),
    (
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD < len(samples.a):",
        "if recent is not None and recent[0] == robot and recent[1] <= _HEAD < len(samples.a):",
    ),
    (
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD < len(samples.a):",
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD >= len(samples.a):",
    ),
    (
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD < len(samples.a):",
        "if recent is not None and recent[0] == robot and recent[1] < _HEAD <= len(samples.a):",
    ),
    (
        "self._recent = None if hit is None else (robot, hit)",
        "self._recent = None if not hit is None else (robot, hit)",
    ),
    (
        "self._recent = None if hit is None else (robot, hit)",
        "self._recent = None if hit is not None else (robot, hit)",
    ),
    ("if not len(flagged):", "if not not len(flagged):"),
    ("if not len(flagged):", "if  len(flagged):"),
    ("return best if out is None else min(best, out)", "pass"),
]:
    EQUIVALENT[(_K, _before, _after)] = _HEAD_SAME
EQUIVALENT[(_K, "continue", "pass")] = (
    "in _head_hit: a check with no flags then has no sure hit either, and the shortcut "
    "gives up (returns None): the whole path is checked, the same answer"
)
for _before in ("return q", "return q  # type: ignore[no-any-return]"):
    EQUIVALENT[(_K, _before, "pass" + _before[len("return q") :])] = _FIRST
for _before, _after in [
    (
        "q, t = self._obstacles.within(a, b, float(err.max(initial=0.0)))",
        "q, t = self._obstacles.within(a, b, float(err.max(initial=1.0)))",
    ),
    (
        "reach = self._gap + float(err.max(initial=0.0)) + float(self._ae.max(initial=0.0))",
        "reach = self._gap + float(err.max(initial=1.0)) + float(self._ae.max(initial=0.0))",
    ),
    (
        "reach = self._gap + float(err.max(initial=0.0)) + float(self._ae.max(initial=0.0))",
        "reach = self._gap + float(err.max(initial=0.0)) + float(self._ae.max(initial=1.0))",
    ),
    (
        "reach = self._gap + float(err.max(initial=0.0)) + self._slack",
        "reach = self._gap + float(err.max(initial=1.0)) + self._slack",
    ),
]:
    EQUIVALENT[(_K, _before, _after)] = _QUERY
EQUIVALENT[(_K, "_SCREEN_SLACK = 1e-9", "_SCREEN_SLACK = 1e-08")] = (
    "a wider slack leaves more pairs to numpy, whose answer the screen only anticipates "
    "(screen_pairs decides a pair only when it is clear by more than the slack)"
)
EQUIVALENT[(_K, "_SCREEN_SLACK = 1e-9", "_SCREEN_SLACK = 1e-10")] = (
    "the screen's distances are numpy's to the bit (tests/unit/test_collision_mutants.py: "
    "at slack 0 every pair it decides, with the bound at numpy's distance or an ulp "
    "below, is decided as numpy decides it), so any slack >= 0 gives numpy's answer: a "
    "narrower one only leaves fewer pairs to numpy"
)
_KEEP = (
    "the walls' outer ring is filtered by a box m outside the inner bounds: a segment "
    "there is only near a path whose piece has a control point outside the bounds, "
    "which _outside reports at that piece's first sample, no later than any hit on the "
    "segment; keeping more or fewer such segments cannot change the first collision"
)
for _before, _after in [
    ("m = 0.25 * max(x1 - x0, y1 - y0)", "m = 2.5 * max(x1 - x0, y1 - y0)"),
    ("m = 0.25 * max(x1 - x0, y1 - y0)", "m = 0.025 * max(x1 - x0, y1 - y0)"),
    (
        "keep = (hi[:, 0] >= x0 - m) & (lo[:, 0] <= x1 + m)",
        "keep = (hi[:, 0] > x0 - m) & (lo[:, 0] <= x1 + m)",
    ),
    (
        "keep = (hi[:, 0] >= x0 - m) & (lo[:, 0] <= x1 + m)",
        "keep = (hi[:, 0] >= x0 - m) & (lo[:, 0] < x1 + m)",
    ),
    ("keep &= (hi[:, 1] >= y0 - m) & (lo[:, 1] <= y1 + m)", "pass"),
    (
        "keep &= (hi[:, 1] >= y0 - m) & (lo[:, 1] <= y1 + m)",
        "keep &= (hi[:, 1] > y0 - m) & (lo[:, 1] <= y1 + m)",
    ),
    (
        "keep &= (hi[:, 1] >= y0 - m) & (lo[:, 1] <= y1 + m)",
        "keep &= (hi[:, 1] >= y0 - m) & (lo[:, 1] < y1 + m)",
    ),
]:
    EQUIVALENT[(_K, _before, _after)] = _KEEP


# -- enumerating, sampling and running ----------------------------------------------------


def enumerate_mutants(module: str, operators: Sequence[str]) -> list[WorkItem]:
    """Every mutant of ``module`` (a path relative to the cwd) by the given operators."""
    tree = get_ast_from_path(Path(module))
    lines = Path(module).read_text(encoding="utf-8").splitlines()
    items = []
    for name in operators:
        operator = plugins.get_operator(name)()
        positions = (
            (node, start, end)
            for node in ast_nodes(tree)
            for start, end in operator.mutation_positions(node)
        )
        for occurrence, (node, start, end) in enumerate(positions):
            if "pragma: no mutate" in lines[start[0] - 1]:
                continue
            spec = MutationSpec(
                module_path=module,
                operator_name=name,
                operator_args={},
                occurrence=occurrence,
                start_pos=start,
                end_pos=end,
                definition_name=ASTQuery(node).get_definition_name(),
            )
            items.append(WorkItem.single(job_id=f"{name}#{occurrence}", mutation=spec))
    items.sort(key=lambda w: (w.mutations[0].start_pos, w.job_id))
    return items


def sample(items: list[WorkItem], n: int | None, seed: int) -> list[WorkItem]:
    """Return a seeded random sample of ``n`` items (all when ``n`` is None), in order."""
    if n is None or n >= len(items):
        return items
    chosen = set(random.Random(seed).sample(range(len(items)), n))
    return [w for k, w in enumerate(items) if k in chosen]


def test_files(target: Target, root: Path) -> list[str]:
    """The test files (relative to ``root``) that run against ``target``."""
    files: set[str] = set()
    for pattern in target.tests:
        found = sorted(str(p.relative_to(root)) for p in root.glob(pattern))
        if not found:
            raise SystemExit(f"mutation: no test matches {pattern}")
        files.update(found)
    if target.importers:
        mod = target.path.removesuffix(".py").replace("/", ".")
        pkg, _, name = mod.rpartition(".")
        pat = re.compile(
            rf"^\s*(from {re.escape(mod)} import|import {re.escape(mod)}\b|"
            rf"from {re.escape(pkg)} import .*\b{name}\b)",
            re.M,
        )
        for p in sorted(root.glob("tests/**/*.py")):
            if pat.search(p.read_text(encoding="utf-8")):
                files.add(str(p.relative_to(root)))
    return sorted(files) + list(target.doctests)


def make_copy(dest: Path, worktree: bool) -> None:
    """Put the project into ``dest``: a clone of HEAD, or a copy of the work tree's files."""
    if worktree:
        _copy_worktree(dest)
    else:
        subprocess.run(["git", "clone", "-q", "--no-hardlinks", str(ROOT), str(dest)], check=True)
    _copy_kernel_cache(dest)


def _copy_kernel_cache(dest: Path) -> None:
    """Give the copy the work tree's compiled kernels, where their sources are the same.

    numba keys its cache on the source file's modification time and size, so the copied
    source takes the original's time too.  Without this the first test run of the copy
    compiles every kernel (about a minute).  Only numba's files are copied, no bytecode:
    the mutated modules are always compiled from their source.
    """
    for cache in sorted((ROOT / "nipath").glob("**/__pycache__")):
        files = sorted(cache.glob("*.nbi")) + sorted(cache.glob("*.nbc"))
        if not files:
            continue
        folder = cache.parent.relative_to(ROOT)
        for src in sorted(cache.parent.glob("*.py")):
            mine = dest / folder / src.name
            if mine.is_file() and mine.read_bytes() == src.read_bytes():
                stat = src.stat()
                os.utime(mine, ns=(stat.st_atime_ns, stat.st_mtime_ns))
        (dest / folder / "__pycache__").mkdir(parents=True, exist_ok=True)
        for f in files:
            shutil.copy2(f, dest / folder / "__pycache__" / f.name)


def _copy_worktree(dest: Path) -> None:
    """Copy the work tree's files (tracked or not, but not ignored) into ``dest``."""
    listed = subprocess.run(
        ["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        check=True,
        capture_output=True,
    ).stdout.decode()
    dest.mkdir(parents=True, exist_ok=True)
    for rel in filter(None, listed.split("\0")):
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)


def _changed_line(result: WorkResult) -> tuple[str, str]:
    """Return the first removed and added lines of a mutant's diff."""
    old = new = ""
    for line in (result.diff or "").splitlines():
        if line.startswith("-") and not line.startswith("---") and not old:
            old = line[1:].strip()
        elif line.startswith("+") and not line.startswith("+++") and not new:
            new = line[1:].strip()
    return old, new


def _outcome(result: WorkResult) -> str:
    if result.worker_outcome == WorkerOutcome.NO_TEST:
        return "no-mutation"
    if result.worker_outcome != WorkerOutcome.NORMAL:
        return "error"
    if result.test_outcome == TestOutcome.SURVIVED:
        return "survived"
    if result.test_outcome == TestOutcome.KILLED:
        return "timeout" if result.output == "timeout" else "killed"
    return "error"


def _say(text: str) -> None:
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


_COVERAGE_PLUGIN = """
# Written by scripts/mutation: which test runs which line of the module to mutate.
import os

import coverage
import pytest

_cov = coverage.Coverage(
    data_file=os.environ["NIPATH_MUTATION_COVERAGE"],
    include=[os.environ["NIPATH_MUTATION_SOURCE"]],
)
_cov.start()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _cov.switch_context(item.nodeid)
    yield
    _cov.switch_context("")


def pytest_unconfigure(config):
    _cov.stop()
    _cov.save()
"""


def _statement_lines(source: str) -> dict[int, tuple[int, ...]]:
    """Map each line to the lines of the innermost statement it belongs to.

    For a compound statement those are the lines of its header (up to its body).
    Coverage records a line of a multi-line statement, not necessarily the mutated one.
    """
    own: dict[int, tuple[int, ...]] = {}
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.stmt):
            continue
        last = node.end_lineno or node.lineno
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.AST):
            first_inner = min(
                [body[0].lineno, *(d.lineno for d in getattr(node, "decorator_list", []))]
            )
            last = max(node.lineno, first_inner - 1)
        lines = tuple(range(node.lineno, last + 1))
        for line in lines:
            if line not in own or len(lines) <= len(own[line]):
                own[line] = lines
    return own


def _coverage(work: Path, target: Target, command: list[str]) -> tuple[dict[int, set[str]], float]:
    """Run the unmutated tests once under coverage: the tests that run each line."""
    import coverage

    with tempfile.TemporaryDirectory(prefix="nipath-mutation-cov-") as tmp:
        Path(tmp, "_nipath_mutation_coverage.py").write_text(_COVERAGE_PLUGIN, encoding="utf-8")
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([tmp, env.get("PYTHONPATH", "")])
        env["NIPATH_MUTATION_COVERAGE"] = str(Path(tmp, "coverage"))
        env["NIPATH_MUTATION_SOURCE"] = str((work / target.path).resolve())
        started = time.monotonic()
        run = subprocess.run(
            [*command, "-p", "_nipath_mutation_coverage"], capture_output=True, text=True, env=env
        )
        seconds = time.monotonic() - started
        if run.returncode != 0:
            tail = "\n".join((run.stdout + run.stderr).splitlines()[-30:])
            raise SystemExit(f"mutation: the unmutated {target.path} fails its tests:\n{tail}")
        data = coverage.CoverageData(basename=str(Path(tmp, "coverage")))
        data.read()
        files = list(data.measured_files())
        if len(files) != 1:
            raise SystemExit(f"mutation: coverage measured {files}, not {target.path}")
        by_line = {line: set(ctx) for line, ctx in data.contexts_by_lineno(files[0]).items()}
    return by_line, seconds


def _tests_for(
    spec: MutationSpec, own: dict[int, tuple[int, ...]], by_line: dict[int, set[str]] | None
) -> list[str] | None:
    """Return the tests to run on a mutant: [] for none (none runs its line), None for all."""
    if by_line is None:
        return None
    line = spec.start_pos[0]
    contexts: set[str] = set()
    for covered in own.get(line, (line,)):
        contexts |= by_line.get(covered, set())
    if not contexts:
        return []
    if contexts == {""}:  # run at import only (a module constant, say): every test uses it
        return None
    return sorted(contexts - {""})


def _diff(source: str, spec: MutationSpec) -> str:
    """Return the diff a mutation makes, without applying it to a file."""
    from cosmic_ray.mutating import mutate_code

    mutated = mutate_code(source, plugins.get_operator(spec.operator_name)(), spec.occurrence)
    if mutated is None:
        return ""
    return "\n".join(
        difflib.unified_diff(source.split("\n"), mutated.split("\n"), lineterm="", n=0)
    )


def _progress(
    path: Path, source: str, operators: Sequence[str], args: argparse.Namespace
) -> tuple[dict[str, dict[str, Any]], bool]:
    """Start the module's progress file, or with ``--resume`` read the mutants it has done.

    Its first line says what the run was (the module's source, the operators, the sample
    and the test selection); a run can be resumed only with all of them unchanged.
    """
    head = {
        "source_sha256": hashlib.sha256(source.encode()).hexdigest(),
        "operators": list(operators),
        "sample": args.sample,
        "seed": args.seed,
        "all_tests": args.all_tests,
        "deselect": getattr(args, "deselect", None) or [],
    }
    done: dict[str, dict[str, Any]] = {}
    if args.resume and path.exists():
        lines = path.read_text(encoding="utf-8").splitlines()
        if not lines or json.loads(lines[0]) != head:
            raise SystemExit(
                f"mutation: cannot resume {path.name}: the module or the options changed"
            )
        for line in lines[1:]:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:  # the last line of a run that was stopped
                continue
            done[row["job_id"]] = row
        _say(f"mutation: resuming, {len(done)} mutants done")
        return done, True
    path.write_text(json.dumps(head) + "\n", encoding="utf-8")
    return done, False


def _run_mutant(
    item: WorkItem,
    source: str,
    command: list[str],
    tests: list[str],
    own: dict[int, tuple[int, ...]],
    by_line: dict[int, set[str]] | None,
    timeout: float,
    db: WorkDB,
) -> dict[str, Any]:
    """Run the selected tests on one mutant; record it in the session and return its row."""
    spec = item.mutations[0]
    selected = _tests_for(spec, own, by_line)
    t0 = time.monotonic()
    if selected == []:
        result = WorkResult(
            output="not run: no test runs this line",
            diff=_diff(source, spec),
            test_outcome=TestOutcome.SURVIVED,
            worker_outcome=WorkerOutcome.NORMAL,
        )
    else:
        run = [*command, *(tests if selected is None else selected)]
        result = mutate_and_test(item.mutations, shlex.join(run), timeout)
    seconds = time.monotonic() - t0
    db.set_result(item.job_id, result)
    old, new = _changed_line(result)
    row = {
        "job_id": item.job_id,
        "outcome": _outcome(result),
        "module": str(spec.module_path),
        "line": spec.start_pos[0],
        "col": spec.start_pos[1],
        "function": spec.definition_name or "<module>",
        "operator": spec.operator_name,
        "occurrence": spec.occurrence,
        "before": old,
        "after": new,
        "tests": "none" if selected == [] else "all" if selected is None else len(selected),
        "seconds": round(seconds, 2),
    }
    if row["outcome"] == "error":
        row["output"] = (result.output or "")[-2000:]
    return row


def run_module(
    key: str,
    target: Target,
    work: Path,
    out: Path,
    args: argparse.Namespace,
    operators: Sequence[str],
) -> dict[str, Any]:
    """Mutate one module inside ``work`` (the cwd) and write its report to ``out``."""
    tests = test_files(target, work)
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider"]
    for node in args.deselect or ():
        command += ["--deselect", node]
    _say(f"mutation: {target.path} against {len(tests)} test files")
    source = (work / target.path).read_text(encoding="utf-8")
    pristine = (work / target.path).read_bytes()
    done, resumed = _progress(out / f"mutation-{key}.progress.jsonl", source, operators, args)

    if args.all_tests:
        started = time.monotonic()
        base = subprocess.run([*command, *tests], capture_output=True, text=True)
        baseline = time.monotonic() - started
        if base.returncode != 0:
            tail = "\n".join((base.stdout + base.stderr).splitlines()[-30:])
            raise SystemExit(f"mutation: the unmutated {target.path} fails its tests:\n{tail}")
        by_line = None
    else:
        by_line, baseline = _coverage(work, target, [*command, *tests])
    timeout = max(60.0, 5.0 * baseline)
    _say(f"mutation: baseline {baseline:.1f} s, timeout per mutant {timeout:.0f} s")

    own = _statement_lines(source)
    items = enumerate_mutants(target.path, operators)
    chosen = sample(items, args.sample, args.seed)
    session = out / f"mutation-{key}.sqlite"
    if not resumed:
        session.unlink(missing_ok=True)
    outcomes: list[dict[str, Any]] = []
    stopped = False
    with (
        use_db(str(session), WorkDB.Mode.create) as db,
        (out / f"mutation-{key}.progress.jsonl").open("a", encoding="utf-8") as progress,
    ):
        if not db.num_work_items:
            db.add_work_items(chosen)
        try:
            for k, item in enumerate(chosen, 1):
                if item.job_id in done:
                    row = done[item.job_id]
                else:
                    row = _run_mutant(item, source, command, tests, own, by_line, timeout, db)
                    progress.write(json.dumps(row) + "\n")
                    progress.flush()
                    _say(
                        f"  [{k}/{len(chosen)}] {row['outcome']:<8} {row['seconds']:5.1f} s  "
                        f"{row['module']}:{row['line']} {row['operator']} (tests: {row['tests']})"
                    )
                if row["outcome"] == "survived":
                    key3 = (row["module"], row["before"], row["after"])
                    row["equivalent"] = EQUIVALENT.get(key3)
                outcomes.append(row)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: report what was done
            stopped = True
    # cosmic-ray restores the file after every mutant (and this is only a copy): check it.
    if (work / target.path).read_bytes() != pristine:
        raise SystemExit(f"mutation: {target.path} was not restored")
    summary = _summary(key, target, items, chosen, outcomes, baseline, args)
    _write_report(out, key, summary)
    if stopped:
        _say(f"mutation: stopped; {out}/mutation-{key}.txt has what was done (--resume)")
        raise SystemExit(130)
    return summary


def _summary(
    key: str,
    target: Target,
    items: list[WorkItem],
    chosen: list[WorkItem],
    outcomes: list[dict[str, Any]],
    baseline: float,
    args: argparse.Namespace,
) -> dict[str, Any]:
    count = {o: sum(r["outcome"] == o for r in outcomes) for o in ("killed", "timeout", "survived")}
    count["error"] = sum(r["outcome"] in ("error", "no-mutation") for r in outcomes)
    count["not_run"] = sum(r["outcome"] == "survived" and r["tests"] == "none" for r in outcomes)
    count["equivalent"] = sum(bool(r.get("equivalent")) for r in outcomes)
    scored = count["killed"] + count["timeout"] + count["survived"]
    seconds = sum(r["seconds"] for r in outcomes)
    return {
        "module": target.path,
        "key": key,
        "mutants": len(items),
        "run": len(outcomes),
        "planned": len(chosen),
        "sample": args.sample,
        "seed": args.seed,
        "operators": sorted({w.mutations[0].operator_name for w in items}),
        **count,
        "score": (count["killed"] + count["timeout"]) / scored if scored else None,
        # The score of the mutants not shown equivalent (the usual definition).
        "score_net": (
            (count["killed"] + count["timeout"]) / (scored - count["equivalent"])
            if scored > count["equivalent"]
            else None
        ),
        "baseline_seconds": round(baseline, 1),
        "seconds": round(seconds, 1),
        "seconds_per_mutant": round(seconds / len(outcomes), 1) if outcomes else None,
        "results": outcomes,
    }


def _write_report(out: Path, key: str, s: dict[str, Any]) -> None:
    (out / f"mutation-{key}.json").write_text(json.dumps(s, indent=1) + "\n", encoding="utf-8")
    score = "n/a" if s["score"] is None else f"{100 * s['score']:.0f} %"
    which = f"a sample of {s['planned']} (seed {s['seed']})" if s["sample"] else "all"
    lines = [f"mutation testing of {s['module']}: {which} of {s['mutants']} mutants"]
    if s["run"] < s["planned"]:
        lines.append(f"STOPPED after {s['run']} of them (scripts/mutation --resume goes on)")
    lines += [
        f"killed {s['killed']}, timed out {s['timeout']}, survived {s['survived']} "
        f"({s['not_run']} on lines no test runs, {s['equivalent']} shown equivalent), "
        f"tool errors {s['error']}; score {score}"
        + (
            ""
            if s.get("score_net") is None
            else f", {100 * s['score_net']:.0f} % of the mutants not shown equivalent"
        ),
        f"{s['seconds']:.0f} s, {s['seconds_per_mutant']} s a mutant "
        f"(the unmutated tests: {s['baseline_seconds']} s)",
        "",
        "survivors (module:line:col  function  operator, the line before and after;",
        "'not run': no test runs the line, so no test was run on the mutant):",
    ]
    for r in s["results"]:
        if r["outcome"] == "survived":
            note = "  (not run)" if r["tests"] == "none" else ""
            lines.append(
                f"  {r['module']}:{r['line']}:{r['col']}  {r['function']}  {r['operator']}{note}\n"
                f"      - {r['before']}\n      + {r['after']}"
            )
            if r.get("equivalent"):
                lines.append(f"      equivalent: {r['equivalent']}")
    errors = [r for r in s["results"] if r["outcome"] in ("error", "no-mutation")]
    if errors:
        lines += ["", "tool errors (not scored):"]
        lines += [f"  {r['module']}:{r['line']}  {r['operator']}  {r['outcome']}" for r in errors]
    (out / f"mutation-{key}.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")


def _report_again(
    keys: Sequence[str], out: Path, args: argparse.Namespace, operators: Sequence[str]
) -> int:
    """Write the reports again from the progress files, with ``EQUIVALENT`` as it is now.

    The modules' sources in the work tree must be those of the runs (they decide which
    mutants there are); nothing is run.
    """
    for key in keys:
        target = TARGETS[key]
        path = out / f"mutation-{key}.progress.jsonl"
        lines = path.read_text(encoding="utf-8").splitlines()
        head = json.loads(lines[0])
        source = (ROOT / target.path).read_text(encoding="utf-8")
        if head["source_sha256"] != hashlib.sha256(source.encode()).hexdigest():
            raise SystemExit(f"mutation: {target.path} is not the source {path.name} ran on")
        rows = {}
        for line in lines[1:]:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            rows[row["job_id"]] = row
        cwd = os.getcwd()
        os.chdir(ROOT)
        try:
            items = enumerate_mutants(target.path, head["operators"])
        finally:
            os.chdir(cwd)
        chosen = sample(items, head["sample"], head["seed"])
        outcomes = []
        for item in chosen:
            row = rows.get(item.job_id)
            if row is None:
                continue
            row.pop("equivalent", None)
            if row["outcome"] == "survived":
                row["equivalent"] = EQUIVALENT.get((row["module"], row["before"], row["after"]))
            outcomes.append(row)
        report = json.loads((out / f"mutation-{key}.json").read_text(encoding="utf-8"))
        ns = argparse.Namespace(sample=head["sample"], seed=head["seed"])
        summary = _summary(key, target, items, chosen, outcomes, report["baseline_seconds"], ns)
        _write_report(out, key, summary)
        net = summary["score_net"]
        _say(
            f"{target.path}: {summary['run']} run, {summary['killed'] + summary['timeout']} "
            f"killed, {summary['survived']} survived ({summary['equivalent']} equivalent); "
            f"score {100 * (summary['score'] or 0):.0f} %, net "
            f"{'n/a' if net is None else f'{100 * net:.0f} %'}"
        )
    return 0


def _interrupt(signum: int, frame: object) -> None:
    """Turn SIGTERM into KeyboardInterrupt: the mutant is restored, the report written."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run the mutation tests of the chosen modules and print the table."""
    parser = argparse.ArgumentParser(prog="scripts/mutation", description=__doc__.split("\n")[0])
    parser.add_argument("--module", action="append", choices=sorted(TARGETS), help="repeatable")
    parser.add_argument("--sample", type=int, help="run a random sample of N mutants a module")
    parser.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    parser.add_argument("--ops", default=",".join(DEFAULT_FAMILIES), help="operator families")
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "out", help="report folder")
    parser.add_argument("--worktree", action="store_true", help="mutate the work tree, not HEAD")
    parser.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="go on with a stopped run (same module source and options), skipping what it did",
    )
    parser.add_argument(
        "--all-tests",
        action="store_true",
        help="run every test on every mutant (default: the tests that run the mutated line)",
    )
    parser.add_argument("--min-score", type=float, help="exit 1 when a score is below it (0-1)")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="write the reports again from the progress files (EQUIVALENT as it is now)",
    )
    parser.add_argument(
        "--deselect",
        action="append",
        metavar="NODEID",
        help="leave out a test that fails on the unmutated module (repeatable; pytest's)",
    )
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)
    families = [f.strip() for f in args.ops.split(",") if f.strip()]
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        parser.error(f"unknown operator families {unknown}; known: {sorted(FAMILIES)}")
    operators = [op for f in families for op in FAMILIES[f]]
    keys = args.module or sorted(TARGETS)
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)

    if args.report_only:
        return _report_again(keys, out, args, operators)

    with tempfile.TemporaryDirectory(prefix="nipath-mutation-") as tmp:
        work = Path(tmp) / "repo"
        make_copy(work, args.worktree)
        os.chdir(work)
        # The copy's own nipath, not the work tree's (the venv installs that one editable).
        os.environ["PYTHONPATH"] = os.pathsep.join(
            filter(None, [str(work), os.environ.get("PYTHONPATH")])
        )
        os.environ["HYPOTHESIS_PROFILE"] = "ci"
        if args.list:
            for key in keys:
                for w in sample(
                    enumerate_mutants(TARGETS[key].path, operators), args.sample, args.seed
                ):
                    m = w.mutations[0]
                    _say(f"{m.module_path}:{m.start_pos[0]}:{m.start_pos[1]} {m.operator_name}")
            return 0
        found = subprocess.run(
            [sys.executable, "-c", "import nipath; print(nipath.__file__)"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
        if not Path(found).resolve().is_relative_to(work.resolve()):
            raise SystemExit(f"mutation: the tests would import {found}, not the copy's nipath")
        summaries = [run_module(k, TARGETS[k], work, out, args, operators) for k in keys]

    _say("")
    head = ("module", "mutants", "run", "killed", "survived", "equiv.", "score", "net", "s/mutant")
    _say(f"{head[0]:<24} " + " ".join(f"{h:>8}" for h in head[1:]))
    for s in summaries:
        score = "n/a" if s["score"] is None else f"{100 * s['score']:.0f} %"
        net = "n/a" if s["score_net"] is None else f"{100 * s['score_net']:.0f} %"
        row = (s["mutants"], s["run"], s["killed"] + s["timeout"], s["survived"])
        row += (s["equivalent"], score, net)
        row += (s["seconds_per_mutant"],)
        _say(f"{s['module']:<24} " + " ".join(f"{v!s:>8}" for v in row))
    _say(f"reports: {out}/mutation-<module>.txt")
    if args.min_score is not None and any(
        s["score"] is not None and s["score"] < args.min_score for s in summaries
    ):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
