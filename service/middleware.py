"""ASGI middleware: request ids and access logs, API keys, and the body reader.

They are plain ASGI (not ``BaseHTTPMiddleware``) so that the body limit can refuse a
request before its body is read, and so that every response, errors included, carries
its ``X-Request-ID``.

Metric labels come from fixed sets (:data:`METHODS`, the routes, ``other``), so no
client can grow ``/metrics``.  A client that leaves before its answer is logged and
counted with the status 499 (nginx's "client closed request"), never as a 500.
"""

from __future__ import annotations

import asyncio
import ctypes
import ctypes.util
import hmac
import json
import logging
import time
import uuid
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.metrics import Metrics
from service.parsing import thaw
from service.problems import problem

__all__ = [
    "CLIENT_GONE",
    "METHODS",
    "AccessLog",
    "ApiKeys",
    "BodyLimit",
    "HeadAsGet",
    "client_gone",
    "request_id",
]

log = logging.getLogger("nipath.access")
# Health checks, and the pages and assets a browser loads before it can send a key (the
# viewer sends its key field with the API calls; the OpenAPI document is the contract).
_OPEN = (
    "/healthz",
    "/readyz",
    "/",
    "/viewer",
    "/docs",
    "/redoc",
    "/openapi.json",
    "/favicon.ico",
)
_OPEN_PREFIX = "/static/"
_ROUTES = {
    "/plan",
    "/plan/vda5050",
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
    "/favicon.ico",
}
#: The method labels of the metrics; any other method is counted as ``other``.
METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})
#: The status logged and counted for a client that left before its answer.
CLIENT_GONE = 499
_MAX_ID = 128


def request_id(raw: bytes) -> tuple[str, bool]:
    """Return the id to use for a request's ``X-Request-ID`` value, and if it was kept.

    Printable ASCII up to 128 characters is kept as sent; anything else (empty, too
    long, control bytes, non-ASCII) is replaced by a generated id, so that logs and
    echoed headers never carry bytes a client chose outside that set.

    Examples
    --------
    >>> request_id(b"order-17")
    ('order-17', True)
    >>> rid, kept = request_id("caf\u00e9".encode())
    >>> kept, len(rid)
    (False, 32)
    """
    if 0 < len(raw) <= _MAX_ID and all(0x20 <= b <= 0x7E for b in raw):
        return raw.decode("ascii"), True
    return uuid.uuid4().hex, False


async def client_gone(receive: Receive) -> None:
    """Return once the client has disconnected (call only after the body was read)."""
    while True:
        message = await receive()
        if message["type"] == "http.disconnect":
            return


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
        sent = dict(scope.get("headers") or []).get(b"x-request-id")
        rid, kept = request_id(sent) if sent is not None else (uuid.uuid4().hex, True)
        state = scope.setdefault("state", {})
        state["request_id"] = rid
        t0 = time.perf_counter()
        status: int | None = None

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
            if status is None:  # no answer: the client left, or the app failed
                status = CLIENT_GONE if state.get("client_gone") else 500
            path = scope.get("path", "")
            route = path if path in _ROUTES else "other"
            method = scope.get("method", "")
            label = method if method in METHODS else "other"
            self.metrics.requests.labels(route, label, str(status)).inc()
            self.metrics.latency.labels(route).observe(seconds)
            line: dict[str, Any] = {
                "event": "request",
                "request_id": rid,
                "method": method,
                "path": path,
                "status": status,
                "duration_ms": round(seconds * 1000, 3),
                "client": (scope.get("client") or [None])[0],
            }
            if not kept:
                # json.dumps escapes every control byte: the log line stays one line.
                line["request_id_replaced"] = sent[:_MAX_ID].decode("latin-1") if sent else ""
            log.info(json.dumps(line))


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


def _malloc_trim() -> Any:
    """Return glibc's ``malloc_trim``, or None on another C library."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return libc.malloc_trim
    except (OSError, AttributeError):
        return None


_TRIM = _malloc_trim()
#: Bodies at least this large give their memory back to the system once answered.
_TRIM_BYTES = 1024 * 1024


class BodyLimit:
    """Read each request body within its limits, then hand it on in one piece.

    * Over ``max_bytes``: 413, at once if its Content-Length says so, else as soon as
      that many bytes have arrived (the rest is never read).
    * Bodies held at once (being read, parsed, waiting for a worker or planned) are
      bounded by ``max_pending`` bytes: past it, 503 with ``Retry-After`` at once,
      before the body is read.  A body is counted until its answer has been sent.
    * At most ``max_uploads`` bodies are received at once; the others wait their turn
      unread (503 if none comes within ``read_timeout``), so that slow clients cannot
      hold the memory of many large uploads, while a burst of small requests waits.
    * Not all there within ``read_timeout`` seconds, or arriving slower than
      ``min_rate`` bytes per second on average once ``grace`` seconds have passed:
      408, and what arrived is dropped.  A trickling client loses its slot within
      seconds instead of holding it for the whole read timeout.
    * The client leaves mid-upload: nothing is answered; the access log says 499.

    Memory the parse of a large body took is handed back to the system
    (``malloc_trim``) once no body is held, so the server's RSS does not ratchet up.
    """

    def __init__(
        self,
        app: ASGIApp,
        max_bytes: int,
        *,
        read_timeout: float = 30.0,
        max_uploads: int = 16,
        max_pending: int = 64 * 1024 * 1024,
        min_rate: float = 10 * 1024,
        grace: float = 2.0,
    ) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.read_timeout = read_timeout
        self.max_uploads = max_uploads
        self.max_pending = max_pending
        self.min_rate = min_rate
        self.grace = grace
        self.uploads = 0
        #: Bytes of the bodies held now (reserved from their Content-Length).
        self.pending = 0
        self._slots = asyncio.Semaphore(max_uploads)
        self._large = False

    def _too_large(self) -> Any:
        return problem(
            413,
            "too-large",
            f"the body exceeds this service's limit of {self.max_bytes} bytes "
            "(NIPATH_MAX_BODY_BYTES)",
        )

    def _busy(self, why: str) -> Any:
        return problem(
            503,
            "busy",
            f"{why}; retry shortly",
            headers={"Retry-After": "1", "Connection": "close"},
        )

    def _reserve(self, size: int) -> bool:
        """Count ``size`` more bytes as held, unless that goes past ``max_pending``.

        One body is always let in when none is held, whatever its size.
        """
        if self.pending and self.pending + size > self.max_pending:
            return False
        self.pending += size
        return True

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Handle one ASGI event."""
        if scope["type"] != "http" or scope.get("method") in ("GET", "HEAD", "OPTIONS"):
            await self.app(scope, receive, send)
            return
        length = dict(scope.get("headers") or []).get(b"content-length")
        declared = int(length) if length is not None and length.isdigit() else None
        if declared is not None and declared > self.max_bytes:
            await self._too_large()(scope, receive, send)
            return
        if not self._reserve(declared or 0):
            await self._full()(scope, receive, send)
            return
        held = declared or 0
        try:
            try:
                await asyncio.wait_for(self._slots.acquire(), self.read_timeout)
            except TimeoutError:
                # Nothing of the body was read: the service is busy, not the client slow.
                why = f"all {self.max_uploads} upload slots stayed busy (NIPATH_MAX_UPLOADS)"
                await self._busy(why)(scope, receive, send)
                return
            self.uploads += 1
            try:
                body, held = await self._read(scope, receive, send, held)
            finally:
                self.uploads -= 1
                self._slots.release()
            if body is None:
                return
            self._large = self._large or len(body) >= _TRIM_BYTES
            sent = False

            async def replay() -> Message:
                nonlocal sent
                if not sent:
                    sent = True
                    return {"type": "http.request", "body": body, "more_body": False}
                return await receive()

            await self.app(scope, replay, send)
        finally:
            self.pending -= held
            if self.pending == 0:
                thaw()
            if self.pending == 0 and self._large and _TRIM is not None:
                self._large = False
                # glibc keeps freed parse memory in its arenas; give it back (off the loop).
                await asyncio.to_thread(_TRIM, 0)

    def _full(self) -> Any:
        return self._busy(
            f"the service holds {self.pending} bytes of request bodies, its limit is "
            f"{self.max_pending} (NIPATH_MAX_PENDING_BYTES)"
        )

    def _stalled(self) -> Any:
        return problem(
            408,
            "read-timeout",
            f"the body did not arrive within {self.read_timeout:g} s (NIPATH_READ_TIMEOUT)",
            headers={"Connection": "close"},
        )

    def _slow(self) -> Any:
        return problem(
            408,
            "read-timeout",
            f"the body arrived slower than {self.min_rate:g} bytes/s after "
            f"{self.grace:g} s (NIPATH_MIN_UPLOAD_RATE, NIPATH_UPLOAD_GRACE)",
            headers={"Connection": "close"},
        )

    async def _read(
        self, scope: Scope, receive: Receive, send: Send, held: int
    ) -> tuple[bytes | None, int]:
        """Return the whole body (None once an answer was sent, or the client left).

        Also the bytes now held for it (more than reserved for a body sent without a
        Content-Length).
        """
        chunks: list[bytes] = []
        size = 0
        start = time.monotonic()
        deadline = start + self.read_timeout
        while True:
            now = time.monotonic()
            # When the average rate falls below the minimum unless more arrives.
            due = start + self.grace + size / self.min_rate if self.min_rate else deadline
            wait = min(deadline, max(due, now)) - now
            try:
                message = await asyncio.wait_for(receive(), wait)
            except TimeoutError:
                chunks.clear()  # free what arrived before the answer goes out
                late = time.monotonic() >= deadline
                await (self._stalled() if late else self._slow())(scope, receive, send)
                return None, held
            if message["type"] == "http.disconnect":
                scope.setdefault("state", {})["client_gone"] = True
                return None, held
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                chunks.clear()
                await self._too_large()(scope, receive, send)
                return None, held
            if size > held:  # no Content-Length, or a wrong one: count what came
                if not self._reserve(size - held):
                    chunks.clear()
                    await self._full()(scope, receive, send)
                    return None, held
                held = size
            chunks.append(chunk)
            if not message.get("more_body", False):
                return b"".join(chunks), held


class HeadAsGet:
    """Answer ``HEAD`` on every route that answers ``GET``: its status and headers.

    FastAPI routes a ``HEAD`` only where one is declared, so probes and link checkers
    got 405 from ``/metrics`` and the pages.  The request goes on as a ``GET`` and its
    body is not sent (RFC 9110 section 9.3.2).
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Handle one ASGI event."""
        if scope["type"] != "http" or scope.get("method") != "HEAD":
            await self.app(scope, receive, send)
            return

        async def headers_only(message: Message) -> None:
            if message["type"] == "http.response.body":
                if message.get("more_body", False):
                    return
                message = {"type": "http.response.body", "body": b"", "more_body": False}
            await send(message)

        await self.app({**scope, "method": "GET"}, receive, headers_only)
