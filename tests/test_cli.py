import json
import subprocess
import sys
from pathlib import Path

import pytest

from nipath.cli import demo_request, main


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
    assert "power-law fits" in out and "thesis" in out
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
