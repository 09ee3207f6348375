"""RFC 9457 problem details: the one shape every error response of the service has."""

from __future__ import annotations

from typing import Any

import orjson
from starlette.responses import Response

__all__ = ["PROBLEM_TYPES", "problem"]

_BASE = "https://nipath.dev/problems/"
#: type slug -> title; the title is stable per type (RFC 9457 section 3.1.3).
PROBLEM_TYPES = {
    "invalid-request": "The request is invalid",
    "unauthorized": "Missing or wrong API key",
    "not-found": "No such route",
    "method-not-allowed": "Method not allowed",
    "too-large": "The request body is too large",
    "unsupported-media-type": "Unsupported content type",
    "queue-full": "Every worker is busy and the queue is full",
    "busy": "The service holds as many request bodies as it may",
    "shutting-down": "The service is stopping",
    "timeout": "The plan exceeded its time budget",
    "worker-crashed": "The worker planning this request died",
    "internal": "Internal error",
    "bad-request": "The request could not be parsed",
    "read-timeout": "The request body did not arrive in time",
    "not-ready": "The planner workers are not all up",
    "not-acceptable": "No acceptable representation",
}


def problem(
    status: int, kind: str, detail: str, *, headers: dict[str, str] | None = None, **extra: Any
) -> Response:
    """Build an ``application/problem+json`` response.

    Parameters
    ----------
    status : int
    kind : str
        A key of ``PROBLEM_TYPES``.
    detail : str
        What went wrong this time, for a person.
    headers : dict, optional
    **extra
        Extension members (e.g. ``errors``).
    """
    body = {
        "type": _BASE + kind,
        "title": PROBLEM_TYPES[kind],
        "status": status,
        "detail": detail,
        **extra,
    }
    return Response(
        # A final newline, so that curl output does not run into the shell prompt.
        orjson.dumps(body) + b"\n",
        status_code=status,
        headers=headers,
        media_type="application/problem+json",
    )
