"""Schemathesis against the committed OpenAPI document and a live server."""

from __future__ import annotations

from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import positive_data_acceptance

from tests.e2e.server import Server

pytestmark = pytest.mark.slow

SCHEMA = schemathesis.openapi.from_path(
    str(Path(__file__).resolve().parents[2] / "openapi" / "openapi.json")
)


@pytest.fixture(scope="module")
def server():
    s = Server(workers=2, time_budget=20)
    yield s
    s.close()


@pytest.mark.parametrize(
    ("path", "method"),
    [("/plan", "POST"), ("/healthz", "GET"), ("/readyz", "GET"), ("/metrics", "GET")],
)
def test_generated_requests_get_no_500_and_match_the_schema(server, path, method):
    operation = SCHEMA[path][method]

    @settings(
        max_examples=100 if path == "/plan" else 5,
        deadline=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
    )
    @given(case=operation.as_strategy())
    def run(case):
        # Geometry (a source inside an obstacle, two robots sharing a point) cannot be
        # said in JSON Schema: a schema-valid body may still be a 422.  Every other check
        # (status codes, content types, response schemas) applies.  503 and 504 are
        # documented answers (a tiny ?time_budget= gives a 504): only a 500 is a bug.
        response = case.call_and_validate(
            base_url=server.url, excluded_checks=[positive_data_acceptance, not_a_server_error]
        )
        assert response.status_code != 500, response.text

    run()
