"""scripts/mutation: the operators it uses, and a seeded sample of mutants of the verifier.

The slow test runs 40 mutants of nipath/verify.py against the verifier's tests and holds
the mutation score on that sample; the others check, in well under a second each, that
the operators make the mutants they document and none of a string or a docstring.
"""

from __future__ import annotations

import importlib.util
import io
import json
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("mutation", ROOT / "scripts" / "mutation.py")
assert _spec is not None and _spec.loader is not None
mutation = importlib.util.module_from_spec(_spec)
sys.modules["mutation"] = mutation  # its dataclasses look their module up
_spec.loader.exec_module(mutation)

OPERATORS = [op for family in mutation.DEFAULT_FAMILIES for op in mutation.FAMILIES[family]]


@pytest.mark.parametrize("operator", [mutation.ScaleConstant, mutation.RemoveStatement])
def test_the_operators_make_the_mutants_they_document(operator):
    from cosmic_ray.mutating import mutate_code

    for example in operator.examples():
        got = mutate_code(example.pre_mutation_code, operator(), example.occurrence)
        assert got == example.post_mutation_code


@pytest.mark.parametrize(
    "code",
    [
        "x = y[0]\n",
        "x = y[1:3]\n",
        "x = np.sum(y, axis=1)\n",
        "x = y.reshape(-1, 2)\n",
        "x = np.empty((n, 2, 2))\n",
        'x = f"{k + 1}"\n',
        '"""A docstring with 1.5 in it."""\n',
        "x = f(v)\n",
    ],
)
def test_what_the_operators_leave_alone(code):
    from cosmic_ray.mutating import mutate_code

    for operator in (mutation.ScaleConstant, mutation.RemoveStatement):
        assert mutate_code(code, operator(), 0) is None


@pytest.mark.parametrize("key", sorted(mutation.TARGETS))
def test_no_mutant_touches_a_string_or_a_docstring(key, monkeypatch):
    monkeypatch.chdir(ROOT)
    path = mutation.TARGETS[key].path
    source = (ROOT / path).read_text(encoding="utf-8")
    strings = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.STRING or tok.type == getattr(tokenize, "FSTRING_START", -1):
            strings.append((tok.start, tok.end))
    items = mutation.enumerate_mutants(path, OPERATORS)
    assert items
    for item in items:
        m = item.mutations[0]
        for start, end in strings:
            assert not (start <= tuple(m.start_pos) < end), (m.operator_name, m.start_pos)


def test_the_sample_is_seeded(monkeypatch):
    monkeypatch.chdir(ROOT)
    items = mutation.enumerate_mutants(mutation.TARGETS["verify"].path, OPERATORS)
    ids = [w.job_id for w in mutation.sample(items, 30, 1)]
    assert len(ids) == len(set(ids)) == 30
    assert ids == [w.job_id for w in mutation.sample(items, 30, 1)]
    assert ids != [w.job_id for w in mutation.sample(items, 30, 2)]


def test_collision_runs_against_every_test_that_imports_it():
    files = mutation.test_files(mutation.TARGETS["collision"], ROOT)
    for name in ("test_collision_head.py", "test_scale_limits.py", "test_grid_index.py"):
        assert any(f.endswith(name) for f in files)
    assert "nipath/collision.py" in files  # its doctests


def test_the_report_lists_each_survivor_with_its_change(tmp_path, monkeypatch):
    import argparse

    monkeypatch.chdir(ROOT)
    target = mutation.TARGETS["verify"]
    items = mutation.enumerate_mutants(target.path, OPERATORS)[:3]
    row = {"module": target.path, "col": 4, "function": "f", "occurrence": 0, "seconds": 1.0}
    outcomes = [
        {**row, "outcome": "killed", "line": 1, "operator": "a", "before": "", "after": ""},
        {**row, "outcome": "survived", "line": 2, "operator": "core/AddNot", "tests": 3}
        | {"before": "if b > a:", "after": "if not b > a:", "equivalent": "because"},
        {**row, "outcome": "survived", "line": 3, "operator": "b", "tests": "none"}
        | {"before": "return x", "after": "pass"},
    ]
    args = argparse.Namespace(sample=3, seed=1)
    summary = mutation._summary("verify", target, items, items, outcomes, 9.0, args)
    assert (summary["killed"], summary["survived"], summary["not_run"]) == (1, 2, 1)
    assert summary["score"] == pytest.approx(1 / 3)
    mutation._write_report(tmp_path, "verify", summary)
    text = (tmp_path / "mutation-verify.txt").read_text()
    assert "score 33 %" in text
    assert f"{target.path}:2:4  f  core/AddNot\n      - if b > a:\n      + if not b > a:" in text
    assert "equivalent: because" in text
    assert f"{target.path}:3:4  f  b  (not run)" in text
    assert json.loads((tmp_path / "mutation-verify.json").read_text())["survived"] == 2


def test_a_stopped_run_resumes_only_with_the_same_source_and_options(tmp_path):
    import argparse

    path = tmp_path / "mutation-verify.progress.jsonl"
    args = argparse.Namespace(sample=30, seed=1, all_tests=False, resume=False)
    assert mutation._progress(path, "x = 1\n", OPERATORS, args) == ({}, False)
    with path.open("a") as f:
        f.write(json.dumps({"job_id": "core/AddNot#0", "outcome": "killed"}) + "\n")
        f.write('{"job_id": "core/AddNot#1", "outc')  # stopped mid-line
    args.resume = True
    done, resumed = mutation._progress(path, "x = 1\n", OPERATORS, args)
    assert resumed and list(done) == ["core/AddNot#0"]
    with pytest.raises(SystemExit, match="cannot resume"):
        mutation._progress(path, "x = 2\n", OPERATORS, args)
    args.seed = 2
    with pytest.raises(SystemExit, match="cannot resume"):
        mutation._progress(path, "x = 1\n", OPERATORS, args)


# Measured at 9cf41b7 on 2 cores shared with four other jobs (load 8): 30 of these 40
# mutants killed (75 %), 5 of the 10 survivors shown equivalent (86 % net of them), in
# 23 min (34.8 s a mutant, the unmutated tests 224 s; about a quarter of that on a quiet
# machine).  The target is 90 %: raise MIN_SCORE as tests kill the survivors
# that are not equivalent.  The sample moves when verify.py changes (it is drawn from
# the mutants of the source as it is), hence the margin.
SAMPLE, SEED, MIN_SCORE = 40, 1, 0.7


@pytest.mark.slow
def test_a_seeded_sample_of_verify_mutants_is_killed(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "mutation.py"),
            "--module",
            "verify",
            "--sample",
            str(SAMPLE),
            "--seed",
            str(SEED),
            "--worktree",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=45 * 60,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    report = json.loads((tmp_path / "mutation-verify.json").read_text())
    assert report["run"] == SAMPLE
    assert report["error"] == 0, (tmp_path / "mutation-verify.txt").read_text()
    assert report["score"] >= MIN_SCORE, (tmp_path / "mutation-verify.txt").read_text()
