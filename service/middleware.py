"""ASGI middleware: request ids and access logs, API keys, and the body-size limit.

They are plain ASGI (not ``BaseHTTPMiddleware``) so that the body limit can refuse a
request before its body is read, and so that every response, errors included, carries
its ``X-Request-ID``.
"""

from __future__ import annotations

import hmac
import json
import logging
import time
import uuid
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.metrics import Metrics
from service.problems import problem

__all__ = ["AccessLog", "ApiKeys", "BodyLimit"]

log = logging.getLogger("nipath.access")
# Health checks, and the pages and assets a browser loads before it can send a key (the
# viewer sends its key field with the API calls; the OpenAPI document is the contract).
_OPEN = ("/healthz", "/readyz", "/", "/viewer", "/docs", "/redoc", "/openapi.json")
_OPEN_PREFIX = "/static/"
_ROUTES = {
    "/plan",
    "/v1/plan",
    "/map",
    "/healthz",
    "/readyz",
    "/metrics",
    "/openapi.json",
    "/docs",
    "/redoc",
    "/",
    "/viewer",
}


class AccessLog:
    """Give every request an id and log and count it.

    The id is the request's ``X-Request-ID`` (generated when absent); it is echoed in the
    response and in the JSON access-log line.
    """

    def __init__(self, app: ASGIApp, metrics: Metrics) -> None:
        self.app = app
        self.metrics = metrics

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Handle one ASGI event."""
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        rid = headers.get(b"x-request-id", b"").decode("latin-1")[:128] or uuid.uuid4().hex
        scope.setdefault("state", {})["request_id"] = rid
        t0 = time.perf_counter()
        status = 500

        async def send_with_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                message.setdefault("headers", [])
                message["headers"] = [*message["headers"], (b"x-request-id", rid.encode())]
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        finally:
            seconds = time.perf_counter() - t0
            path = scope.get("path", "")
            route = path if path in _ROUTES else "other"
            self.metrics.requests.labels(route, scope.get("method", ""), str(status)).inc()
            self.metrics.latency.labels(route).observe(seconds)
            log.info(
                json.dumps(
                    {
                        "event": "request",
                        "request_id": rid,
                        "method": scope.get("method"),
                        "path": path,
                        "status": status,
                        "duration_ms": round(seconds * 1000, 3),
                        "client": (scope.get("client") or [None])[0],
                    }
                )
            )


class ApiKeys:
    """Require ``Authorization: Bearer <key>`` on every route but the health checks."""

    def __init__(self, app: ASGIApp, keys: list[str]) -> None:
        self.app = app
        self.keys = [k.encode() for k in keys]

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Handle one ASGI event."""
        path = scope.get("path", "")
        if scope["type"] != "http" or not self.keys or path in _OPEN:
            await self.app(scope, receive, send)
            return
        if path.startswith(_OPEN_PREFIX) and scope.get("method") in ("GET", "HEAD"):
            await self.app(scope, receive, send)
            return
        auth = dict(scope.get("headers") or []).get(b"authorization", b"")
        scheme, _, token = auth.partition(b" ")
        ok = scheme.lower() == b"bearer" and any(
            hmac.compare_digest(token.strip(), k) for k in self.keys
        )
        if not ok:
            detail = (
                "send 'Authorization: Bearer <key>' with one of the service's API keys"
                if not auth
                else "the API key is not valid"
            )
            resp = problem(
                401, "unauthorized", detail, headers={"WWW-Authenticate": 'Bearer realm="nipath"'}
            )
            await resp(scope, receive, send)
            return
        await self.app(scope, receive, send)


class BodyLimit:
    """Refuse a body over ``max_bytes`` with 413.

    At once if its Content-Length says so, else as soon as that many bytes have arrived
    (the rest is never read).
    """

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    def _too_large(self) -> Any:
        return problem(
            413,
            "too-large",
            f"the body exceeds this service's limit of {self.max_bytes} bytes "
            "(NIPATH_MAX_BODY_BYTES)",
        )

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Handle one ASGI event."""
        if scope["type"] != "http" or scope.get("method") in ("GET", "HEAD", "OPTIONS"):
            await self.app(scope, receive, send)
            return
        length = dict(scope.get("headers") or []).get(b"content-length")
        if length is not None and length.isdigit() and int(length) > self.max_bytes:
            await self._too_large()(scope, receive, send)
            return
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await self._too_large()(scope, receive, send)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)
