import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import nipath
from nipath.cli import _parser, demo_request, main, robot_table, trend_words
from nipath.render import reason_text


@pytest.fixture
def request_file(tmp_path):
    path = tmp_path / "req.json"
    path.write_text(json.dumps(demo_request()))
    return path


def test_plan_prints_the_response(request_file, capsys):
    assert main(["plan", str(request_file)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["type"] == "FeatureCollection"
    assert out["summary"]["verified"] is True
    assert [f["id"] for f in out["features"]] == [r["id"] for r in demo_request()["robots"]]


def test_plan_writes_output_file(request_file, tmp_path, capsys):
    target = tmp_path / "out.geojson"
    assert main(["plan", str(request_file), "-o", str(target)]) == 0
    assert json.loads(target.read_text())["summary"]["robots"] == 6
    assert "robots planned" in capsys.readouterr().out


def test_plan_reads_stdin(request_file, monkeypatch, capsys):
    import io

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(request_file.read_bytes())))
    assert main(["plan", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["summary"]["robots"] == 6


def test_bad_input_is_one_line_on_stderr_with_exit_2(tmp_path, capsys):
    body = demo_request()
    body["robots"][2]["source"] = [20, 12]  # inside the first shelf
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(body))
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "robots[2].source" in err and "inside map.obstacles[0]" in err


@pytest.mark.parametrize(
    ("content", "words"), [("{not json", "not valid JSON"), (None, "cannot read")]
)
def test_unreadable_requests(tmp_path, capsys, content, words):
    path = tmp_path / "r.json"
    if content is not None:
        path.write_text(content)
    assert main(["plan", str(path)]) == 2
    assert words in capsys.readouterr().err


def test_demo_command(capsys):
    assert main(["demo"]) == 0
    assert json.loads(capsys.readouterr().out)["summary"]["verified"] is True


@pytest.mark.skipif(
    not (Path(sys.executable).parent / "nipath").exists(), reason="no console script"
)
def test_console_script_entry_point(request_file):
    exe = str(Path(sys.executable).parent / "nipath")
    proc = subprocess.run([exe, "plan", str(request_file)], capture_output=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["summary"]["robots"] == 6


def test_a_reader_that_goes_away_gets_no_traceback(request_file):
    # ``nipath plan req.json | true``: the pipe is closed before the plan is written.
    exe = str(Path(sys.executable).parent / "nipath")
    with subprocess.Popen(
        [exe, "plan", str(request_file)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()
        err = proc.stderr.read()
        assert proc.wait() == 141
    assert b"Traceback" not in err and b"BrokenPipeError" not in err


def test_bench_thesis_small_slice(tmp_path, capsys):
    code = main(
        [
            "bench",
            "thesis",
            "--shape",
            "square",
            "--k",
            "2",
            "--k",
            "3",
            "--robots",
            "6",
            "--smoothing",
            "curvature",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "Power-law fits" in out and "thesis" in out
    data = json.loads((tmp_path / "thesis.json").read_text())
    assert len(data["rows"]) == 2 * 2 * 4
    assert (tmp_path / "thesis.csv").read_text().startswith("shape,k,pattern")


def test_serve_hands_over_to_the_service_entry_point():
    proc = subprocess.run(
        [sys.executable, "-m", "nipath.cli", "serve", "--help"],
        capture_output=True,
        check=False,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert b"--workers" in proc.stdout and b"nipath serve" in proc.stdout


WALLED = {
    # a wall from bound to bound: "walled" cannot be planned, whatever the planner
    "map": {"obstacles": [[[4, 0], [6, 0], [6, 10], [4, 10]]], "bounds": [0, 0, 10, 10]},
    "robots": [
        {"id": "walled", "source": [1, 5], "destination": [9, 5]},
        {"id": "free", "source": [1, 1], "destination": [3, 1]},
    ],
}


@pytest.mark.parametrize("request_body", [demo_request(), WALLED], ids=["demo", "walled"])
def test_at_a_terminal_plan_prints_a_table_and_a_summary(
    request_body, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr("nipath.cli._stdout_is_terminal", lambda: True)
    path = tmp_path / "req.json"
    path.write_text(json.dumps(request_body))
    assert main(["plan", str(path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    body = nipath.plan_json(request_body)
    assert len(lines) == len(body["features"]) + 2
    assert lines[0].split() == ["robot", "status", "length", "wave", "reason"]
    for line, f in zip(lines[1:], body["features"], strict=False):
        p = f["properties"]
        assert line.startswith(f["id"]) and p["status"] in line
        if p["status"] == "discarded":
            assert reason_text(p["reason"]) in line and p["reason"] not in line
        else:
            assert f"{p['length']:.2f}" in line
    s = body["summary"]
    assert lines[-1].startswith(f"{s['planned']} of {s['robots']} robots planned")
    assert "verified" in lines[-1]
    assert not out.lstrip().startswith("{")


def test_json_flag_prints_json_even_at_a_terminal(monkeypatch, capsys):
    monkeypatch.setattr("nipath.cli._stdout_is_terminal", lambda: True)
    assert main(["demo", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["type"] == "FeatureCollection"


def test_table_shows_waves_and_reasons_in_words():
    body = {
        "features": [
            {"id": "a", "properties": {"status": "planned", "length": 3.14159, "wave": 2}},
            {"id": "bb", "properties": {"status": "discarded", "reason": "attempts_exhausted"}},
        ]
    }
    lines = robot_table(body).splitlines()
    assert lines[1].split() == ["a", "planned", "3.14", "2", "-"]
    assert lines[2].split()[:4] == ["bb", "discarded", "-", "-"]
    assert lines[2].endswith(reason_text("attempts_exhausted"))


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert re.fullmatch(r"nipath \d+\.\d+\.\d+\S*\n", capsys.readouterr().out)


def all_parsers(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from all_parsers(sub)


def test_help_has_every_option_explained_and_no_markup(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "serve" in text and "``" not in text and ":func:" not in text
    for parser in all_parsers(_parser()):
        for action in parser._actions:
            if action.option_strings or action.dest not in ("rest",):
                assert action.help, (parser.prog, action.dest)
        assert "``" not in (parser.description or "") and "`" not in (parser.description or "")


@pytest.mark.parametrize(
    ("pattern", "formation", "b", "points", "full", "words"),
    [
        (1, 1, -0.3, 8, False, "yes"),
        (2, 2, -0.8, 8, False, "no: falls faster"),
        (1, 2, -0.05, 8, False, "no: flatter"),
        (1, 2, 0.05, 8, False, "no: rises"),
        (1, 3, 0.02, 8, False, "yes: flat"),
        (2, 4, -0.4, 8, False, "no: falls"),
        (1, 1, float("nan"), 1, False, "one grid size only"),
        (1, 1, float("nan"), 0, False, "no case planned"),
        (1, 1, 0.0, 8, True, "every robot planned"),
    ],
)
def test_trend_words(pattern, formation, b, points, full, words):
    assert words in trend_words(pattern, formation, b, points, all_planned=full)


def test_bench_thesis_with_a_single_k_prints_no_nan(tmp_path, capsys):
    code = main(
        [
            "bench",
            "thesis",
            "--shape",
            "square",
            "--k",
            "2",
            "--robots",
            "4",
            "--smoothing",
            "curvature",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "nan" not in out.lower()
    assert "4 obst" in out and "formation" in out and "pattern" in out
    fits = [line for line in out.splitlines() if line.startswith("square ")][-8:]
    assert all("matches" not in f and ("trend" in f or "cannot tell" in f) for f in fits), fits


@pytest.mark.parametrize("flag", ["-o", "--svg", "--vda5050"])
def test_an_output_that_cannot_be_written_is_one_line_and_exit_2(request_file, flag, capsys):
    target = "/nonexistent-dir/out.file"
    assert main(["plan", str(request_file), flag, target]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and target in err and err.startswith("nipath: error:")


def test_bench_capacity_quick_slice(tmp_path, capsys, monkeypatch):
    from nipath import capacity

    few = list(capacity.cases(["random"], quick=True))[:1]
    monkeypatch.setattr(capacity, "cases", lambda names, quick=False: iter(few))
    assert main(["bench", "capacity", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| random | lanes |" in out and "| random | thesis |" in out
    rows = json.loads((tmp_path / "capacity.json").read_text())["rows"]
    assert {r["strategy"] for r in rows} == {"lanes", "thesis"}
    assert all(r["verified"] for r in rows)
    assert all(r["planned_with_waves"] >= r["wave1"] for r in rows)
    assert all(1 <= r["bound"] <= r["robots"] for r in rows)
    assert "crossing-free bound" in out


def test_strategy_order_and_waves_options_reach_the_request(request_file, capsys):
    assert main(["plan", str(request_file), "--json", "--strategy", "thesis", "--waves"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["strategy"] == "thesis" and out["summary"]["order"] == "shortest_first"
    assert out["summary"]["verified"] and out["summary"]["waves"] >= 1
    assert main(["demo", "--json", "--order", "shortest_first"]) == 0
    assert json.loads(capsys.readouterr().out)["summary"]["order"] == "shortest_first"


def test_running_out_of_memory_is_one_line_and_exit_2(request_file, monkeypatch, capsys):
    import nipath.cli as cli

    def boom(request):
        raise MemoryError

    monkeypatch.setattr(cli, "plan_json", boom)
    assert main(["plan", str(request_file)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "memory" in err


def test_geometry_options_override_the_request(request_file, monkeypatch, capsys):
    seen = []
    real = nipath.cli.plan_json

    def spy(request):
        seen.append(request)
        return real(request)

    monkeypatch.setattr("nipath.cli.plan_json", spy)
    args = ["--turning-radius", "2.5", "--robot-radius", "0.4", "--clearance", "0.2"]
    args += ["--smoothing", "thesis", "--max-attempts", "7"]
    assert main(["plan", str(request_file), "--json", *args]) == 0
    req = seen[-1]
    assert (req["turning_radius"], req["robot_radius"], req["clearance"]) == (2.5, 0.4, 0.2)
    assert req["smoothing"] == "thesis" and req["max_attempts"] == 7
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["turning_radius"] == 2.5 and out["summary"]["smoothing"] == "thesis"
    budgets = {f["properties"]["attempt_budget"] for f in out["features"]}
    assert max(budgets) <= 7


def test_motion_option_merges_over_the_request_and_times_the_table(tmp_path, monkeypatch, capsys):
    body = dict(demo_request(), motion={"max_speed": 2.0, "max_decel": 0.9})
    path = tmp_path / "req.json"
    path.write_text(json.dumps(body))
    seen = []
    real = nipath.cli.plan_json
    monkeypatch.setattr("nipath.cli.plan_json", lambda r: seen.append(r) or real(r))
    monkeypatch.setattr("nipath.cli._stdout_is_terminal", lambda: True)
    assert main(["plan", str(path), "--motion", "max_speed=1.5, max_accel=0.5"]) == 0
    assert seen[-1]["motion"] == {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.9}
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == [
        "robot",
        "status",
        "length",
        "wave",
        "start_s",
        "arrive_s",
        "reason",
    ]
    response = real(seen[-1])
    arrivals = []
    for line, f in zip(lines[1:-1], response["features"], strict=True):
        p = f["properties"]
        start, arrive = line.split()[4:6]
        assert float(start) == pytest.approx(p["start_s"], abs=0.05)
        assert float(arrive) == pytest.approx(p["start_s"] + p["duration_s"], abs=0.05)
        arrivals.append(float(arrive))
    makespan = response["summary"]["makespan_s"]
    assert f"makespan {makespan:.1f} s" in lines[-1]
    assert max(arrivals) == pytest.approx(makespan, abs=0.05)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--motion", "speed=1"], "KEY one of max_speed"),
        (["--motion", "max_speed=fast"], "not a number"),
        (["--motion", ","], "at least one"),
        (["--turning-radius", "-1"], ">= 0"),
        (["--clearance", "nan"], ">= 0"),
    ],
)
def test_bad_option_values_are_one_usage_error(request_file, capsys, args, words):
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(request_file), *args])
    assert exc.value.code == 2
    assert words in capsys.readouterr().err


def test_a_motion_value_the_request_refuses_is_an_input_error(request_file, capsys):
    assert main(["plan", str(request_file), "--motion", "max_speed=0,max_accel=1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "motion.max_speed" in err
