"""The shipped examples plan and verify, from Python, the CLI and the service."""

import json
from pathlib import Path

import pytest

import nipath
from nipath.cli import demo_request

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("name", ["demo.json", "warehouse-request.json", "floor-request.json"])
def test_example_requests_plan_and_verify(name):
    out = nipath.plan_json(json.loads((EXAMPLES / name).read_text()))
    assert out["summary"]["verified"]
    assert out["summary"]["planned"] >= 2


def test_demo_example_is_the_bundled_demo():
    assert json.loads((EXAMPLES / "demo.json").read_text()) == demo_request()


def test_warehouse_svg_layers_transforms_and_hidden_layer():
    from nipath.io import load_svg_map

    obstacles, names, _ = load_svg_map((EXAMPLES / "warehouse.svg").read_text())
    ids = [n.split("id=")[1].rstrip(">") for n in names]
    assert ids == [
        "'rack-a1'",
        "'rack-a2'",
        "'rack-a3'",
        "'rack-b1'",
        "'rack-b2'",
        "'rack-b3'",
        "'column-1'",
        "'column-2'",
    ]
    assert obstacles[0] == [[30.0, 20.0], [70.0, 20.0], [70.0, 30.0], [30.0, 30.0]]


def test_warehouse_over_multipart():
    from tests.service.conftest import make_client

    with make_client() as client:
        r = client.post(
            "/plan",
            files={
                "map": (
                    "warehouse.svg",
                    (EXAMPLES / "warehouse.svg").read_bytes(),
                    "image/svg+xml",
                ),
                "request": (
                    "r.json",
                    (EXAMPLES / "warehouse-robots.json").read_bytes(),
                    "application/json",
                ),
            },
        )
    assert r.status_code == 200, r.text
    assert r.json()["summary"]["planned"] == 4
