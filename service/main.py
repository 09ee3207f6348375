"""The FastAPI application: routes, error mapping and the worker pool's lifecycle.

Handlers hold no planning logic: they parse and validate the body, hand the request to
the worker pool (which runs :func:`nipath.plan_json`) and map the outcome to HTTP.
"""

from __future__ import annotations

import asyncio
import logging
import os
import threading
from collections.abc import AsyncIterator, Sequence
from contextlib import asynccontextmanager
from importlib import resources
from pathlib import Path
from typing import Any

import orjson
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.openapi.utils import get_openapi
from fastapi.staticfiles import StaticFiles
from pydantic import ValidationError
from starlette.datastructures import UploadFile
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, Response

from service.config import Settings, get_settings
from service.metrics import Metrics
from service.middleware import (
    CLIENT_GONE,
    AccessLog,
    ApiKeys,
    BodyLimit,
    HeadAsGet,
    client_gone,
)
from service.parsing import DuplicateKey, dispose, loads, off_loop
from service.pool import Outcome, PlanPool, QueueFull, ShuttingDown
from service.problems import problem
from service.schemas import (
    REQUEST_EXAMPLES,
    AdvanceRequest,
    FleetState,
    MapRequest,
    ObstacleMap,
    PlanRequest,
    PlanResponse,
    allowed_fields,
    location,
)

__all__ = ["asgi_app", "create_app"]

log = logging.getLogger("nipath.service")

GEOJSON = "application/geo+json"
JSON = "application/json"
SVG = "image/svg+xml"
#: What POST /plan can answer with, in order of preference on a tie.
SERVABLE = (GEOJSON, JSON, SVG)
STATIC = Path(__file__).resolve().parent / "static"
#: The pages may load nothing from elsewhere (ReDoc would fetch a logo from its CDN);
#: Swagger UI and ReDoc need inline scripts and styles, and ReDoc a blob: worker.
PAGE_CSP = (
    "default-src 'self'; script-src 'self' 'unsafe-inline' blob:; "
    "style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; worker-src 'self' blob:; "
    "connect-src 'self'; frame-ancestors 'none'"
)
#: The Swagger UI and ReDoc scripts ship in the fastapi-offline wheel: no CDN.
DOCS_ASSETS = Path(str(resources.files("fastapi_offline") / "static"))
_PROBLEM = {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}
_ERRORS = {
    400: "The body could not be parsed (title 'The request could not be parsed'): multipart "
    "without a boundary, a form field over 1 MB, more than 1000 parts",
    408: "The body did not arrive within NIPATH_READ_TIMEOUT seconds, or arrived slower "
    "than NIPATH_MIN_UPLOAD_RATE",
    401: "API keys are configured and the request has none, or a wrong one",
    406: "The Accept header allows none of application/geo+json, application/json, image/svg+xml",
    413: "The body is over NIPATH_MAX_BODY_BYTES",
    415: "The content type is neither application/json nor multipart/form-data",
    422: "The request is invalid: `errors` lists each location and what is wrong",
    500: "The worker planning the request died, or an internal error",
    503: "Every worker is busy and the queue is full, the request bodies held are at "
    "NIPATH_MAX_PENDING_BYTES, or the service is stopping (see Retry-After)",
    504: "The plan exceeded its time budget and was stopped",
}
#: The answer to REQUEST_EXAMPLES["straight"] (a test compares it with the library's).
_EXAMPLE_RESPONSE: dict[str, Any] = {
    "type": "FeatureCollection",
    "features": [
        {
            "type": "Feature",
            "id": "r1",
            "geometry": {"type": "LineString", "coordinates": [[10.0, 120.0], [990.0, 130.0]]},
            "properties": {
                "robot_id": "r1",
                "status": "planned",
                "success_class": "HIGH",
                "priority": 0,
                "attempts": 1,
                "attempt_budget": 40,
                "length": 980.0510190801293,
                "min_turn_radius": None,
                "reference_path": [[10.0, 120.0], [990.0, 130.0]],
                "segments": [{"type": "line", "points": [[10.0, 120.0], [990.0, 130.0]]}],
                "reason": None,
            },
        }
    ],
    "summary": {
        "robots": 1,
        "planned": 1,
        "discarded": 0,
        "verified": True,
        "chord_error": 0.1,
        "smoothing": "curvature",
        "turning_radius": 0.0,
        "violations": [],
        "timings_ms": {"validation": 1.4, "visibility_graph": 1.4, "total": 5.3},
        "stats": {"nodes": 2, "edges": 1, "searches": 1, "checks": 1},
    },
}


class JsonLine(JSONResponse):
    """JSON that ends with a newline, so curl output does not run into the prompt."""

    def render(self, content: Any) -> bytes:
        """Serialise ``content``."""
        return orjson.dumps(content) + b"\n"


def _error_text(error: dict[str, Any], root: type[Any]) -> str:
    if error.get("type") == "extra_forbidden":
        allowed = allowed_fields(tuple(error.get("loc", ())), root)
        if allowed is not None:
            return f"unknown field; allowed: {', '.join(allowed)}"
        return "unknown field"
    return str(error.get("msg", ""))


def _validation_problem(errors: list[dict[str, Any]], root: type[Any] = PlanRequest) -> Response:
    items = [
        {"location": location(tuple(e.get("loc", ()))), "detail": _error_text(e, root)}
        for e in errors
    ]
    first = items[0] if items else {"location": "", "detail": "invalid request"}
    where = f"{first['location']}: " if first["location"] else ""
    more = len(items) - 1
    tail = f" (and {more} more error{'s' if more > 1 else ''}, listed in errors)" if more else ""
    return problem(422, "invalid-request", f"{where}{first['detail']}{tail}", errors=items)


def _media_ranges(accept: str) -> list[tuple[str, float]]:
    out = []
    for part in accept.split(","):
        media, *params = (p.strip() for p in part.split(";"))
        if not media:
            continue
        q = 1.0
        for param in params:
            name, _, value = param.partition("=")
            if name.strip().lower() == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 1.0
        out.append((media.lower(), q))
    return out


def negotiate(accept: str | None, servable: tuple[str, ...] = SERVABLE) -> str | None:
    """Pick the media type a route answers with, from an ``Accept`` header.

    Parameters
    ----------
    accept : str or None
    servable : tuple of str, default SERVABLE
        What the route can answer, the default first (``POST /plan``'s by default).

    Returns
    -------
    str or None
        One of ``servable``; None when the header allows none of them (a 406).

    Examples
    --------
    >>> negotiate(None), negotiate("image/svg+xml"), negotiate("image/png")
    ('application/geo+json', 'image/svg+xml', None)
    >>> negotiate("text/html,application/xml;q=0.9,*/*;q=0.8")
    'application/geo+json'
    >>> negotiate("image/svg+xml", ("application/json",)) is None
    True
    """
    if not accept or not accept.strip():
        return servable[0]
    ranges = _media_ranges(accept)
    best, best_q = None, 0.0
    for media in servable:
        kind = media.split("/")[0]
        # The most specific range that matches decides (RFC 9110 section 12.5.1).
        q = None
        for pattern in (media, f"{kind}/*", "*/*"):
            hits = [v for r, v in ranges if r == pattern]
            if hits:
                q = max(hits)
                break
        if q is not None and q > best_q:
            best, best_q = media, q
    return best


def _invalid(
    location: str, message: str, detail: str | None = None, merged: Sequence[str] = ()
) -> Response:
    """Return a 422 problem with one error at ``location`` (and the parts it names)."""
    where = f"{location}: " if location else ""
    error: dict[str, Any] = {"location": location, "detail": detail or message}
    if merged:
        error["merged"] = list(merged)
    return problem(422, "invalid-request", f"{where}{message}", errors=[error])


#: What a multipart request part's ``map`` may add to an uploaded SVG file.
_SVG_OPTIONS = frozenset({"bounds", "units", "tolerance"})


async def _read_request(request: Request, *, robots: bool = True) -> dict[str, Any] | Response:
    """Parse a JSON or multipart body into the request dict (or an error response).

    With ``robots`` a multipart body must carry a 'request' part beside its 'map' file
    (``POST /map`` takes the map alone).
    """
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == "application/json" or ctype.endswith("+json"):
        raw = await request.body()
        try:
            # Off the event loop: a large body parses for a while (health checks wait).
            data = await off_loop(loads, raw)
        except DuplicateKey as err:
            return _duplicate("", err)
        except ValueError as err:
            return _invalid("", f"the body is not valid JSON: {err}", str(err))
    elif ctype == "multipart/form-data":
        async with request.form() as form:
            parts = {}
            for name in ("map", "request"):
                part = form.get(name)
                if isinstance(part, UploadFile):
                    parts[name] = (await part.read()).decode("utf-8", "replace")
                elif part is not None:
                    parts[name] = part
        if robots and "request" not in parts:
            return _invalid(
                "request",
                "the 'request' part is missing: send the robots (and options) as a JSON "
                "part named 'request' beside the 'map' file",
                "missing",
            )
        try:
            data = loads(parts.get("request", "{}"))
        except DuplicateKey as err:
            return _duplicate("request", err)
        except ValueError as err:
            return _invalid("request", f"the 'request' part is not JSON: {err}", str(err))
        if not isinstance(data, dict):
            return _invalid("request", "the 'request' part must be a JSON object", "not an object")
        mtext = parts.get("map")
        if mtext is None:
            return _invalid("map", "the 'map' file part is missing", "missing")
        given = data.get("map")
        if mtext.lstrip().startswith("{"):
            if given is not None:
                return _invalid(
                    "request.map",
                    "the map is given twice: in the 'map' file and in the 'request' part; "
                    "leave it out of the 'request' part",
                    "map given twice",
                )
            try:
                data["map"] = loads(mtext)
            except DuplicateKey as err:
                return _duplicate("map", err)
            except ValueError as err:
                return _invalid("map", f"the map part is not JSON: {err}", str(err))
        else:
            # An SVG file is the drawing; the request part's map may say what the SVG
            # cannot (its bounds, units, tolerance), and nothing is dropped silently.
            extra: dict[str, Any] = {}
            if given is not None:
                if not isinstance(given, dict):
                    return _invalid("request.map", "must be an object", "not an object")
                other = sorted(set(given) - _SVG_OPTIONS)
                if other:
                    return _invalid(
                        f"request.map.{other[0]}",
                        "the drawing comes from the 'map' file: beside an SVG file the "
                        "request part's map may only give " + ", ".join(sorted(_SVG_OPTIONS)),
                        "not allowed beside a map file",
                    )
                extra = dict(given)
            data["map"] = {**extra, "svg": mtext}
    else:
        return problem(
            415,
            "unsupported-media-type",
            f"send application/json or multipart/form-data, not {ctype or 'nothing'}",
        )
    if not isinstance(data, dict):
        return _invalid("", "the body must be a JSON object", "not an object")
    return data


def _duplicate(where: str, err: DuplicateKey) -> Response:
    return _invalid(
        where,
        f"the key {err.key!r} appears twice in one object; JSON keys must be unique",
        f"duplicate key {err.key!r}",
    )


def _limits(req: PlanRequest | MapRequest, settings: Settings) -> Response | None:
    msgs = []
    if isinstance(req, PlanRequest) and len(req.robots) > settings.max_robots:
        msgs.append(
            (
                "robots",
                f"{len(req.robots)} robots exceed this service's limit of "
                f"{settings.max_robots} (NIPATH_MAX_ROBOTS)",
            )
        )
    others = len(getattr(req, "committed", None) or []) + len(getattr(req, "parked", None) or [])
    if others > settings.max_robots:
        msgs.append(
            (
                "committed",
                f"{others} committed and parked robots exceed this service's limit of "
                f"{settings.max_robots} (NIPATH_MAX_ROBOTS)",
            )
        )
    obstacles = getattr(req.map, "obstacles", None)
    if obstacles is not None:
        if len(obstacles) > settings.max_obstacles:
            msgs.append(
                (
                    "map.obstacles",
                    f"{len(obstacles)} obstacles exceed the limit of "
                    f"{settings.max_obstacles} (NIPATH_MAX_OBSTACLES)",
                )
            )
        vertices = sum(len(o) for o in obstacles)
        if vertices > settings.max_vertices:
            msgs.append(
                (
                    "map.obstacles",
                    f"{vertices} vertices exceed the limit of "
                    f"{settings.max_vertices} (NIPATH_MAX_VERTICES)",
                )
            )
    if not msgs:
        return None
    return problem(
        422,
        "invalid-request",
        f"{msgs[0][0]}: {msgs[0][1]}",
        errors=[{"location": a, "detail": b} for a, b in msgs],
    )


def _request_id(request: Request) -> str:
    return str(request.scope.get("state", {}).get("request_id", ""))


def _shutting_down() -> Response:
    return problem(
        503,
        "shutting-down",
        "the service is stopping and takes no more plans (NIPATH_DRAIN_TIMEOUT); "
        "retry, on another replica if there is one",
        headers={"Retry-After": "1"},
    )


def begin_stop(app: FastAPI) -> None:
    """Begin a graceful stop (the server's SIGTERM / Ctrl-C handler calls this).

    New plans are answered 503 from now on; workers still starting are stopped at once,
    so a stop during start-up (compiling the kernels) does not wait for them; plans in
    flight get ``NIPATH_DRAIN_TIMEOUT`` seconds, then are answered 503.  Safe to call
    from a signal handler, and more than once.
    """
    app.state.stopping.set()
    pool: PlanPool | None = getattr(app.state, "pool", None)
    if pool is not None:
        pool.drain(app.state.settings.drain_timeout)


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the application (a fresh one per call, for tests).

    Parameters
    ----------
    settings : Settings, optional
        Defaults to :func:`get_settings` (the environment).
    """
    cfg = settings or get_settings()
    metrics = Metrics()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        # The workers size their map cache from the environment they inherit.
        os.environ["NIPATH_MAP_CACHE_BYTES"] = str(cfg.map_cache_bytes)
        pool = PlanPool(
            cfg.workers,
            cfg.queue_size,
            on_queue=metrics.queue_depth.set,
            memory=cfg.worker_memory_bytes(),
            on_restart=metrics.worker_restarts.inc,
            stop_grace=cfg.stop_grace,
        )
        app.state.pool = pool
        if app.state.stopping.is_set():  # stopped while the pool was being made
            pool.drain(cfg.drain_timeout)
        # Serve only once the workers have imported the planner (at once, not ready, when
        # a stop came first: begin_stop() stops workers still starting).
        await asyncio.get_running_loop().run_in_executor(None, pool.wait_ready)
        log.info(
            orjson.dumps(
                {"event": "startup", "workers": pool.size, "queue_size": cfg.queue_size}
            ).decode()
        )
        try:
            yield
        finally:
            await asyncio.get_running_loop().run_in_executor(None, pool.close, cfg.drain_timeout)
            log.info('{"event": "shutdown"}')

    app = FastAPI(
        title="nipath",
        version="0.1.0",
        lifespan=lifespan,
        description=(
            "Non-intersecting, curvature-bounded paths for many robots among polygonal "
            "obstacles. `POST /plan` takes a map and robots and answers one GeoJSON "
            "feature per robot, certified by an independent verifier. The contract is "
            "described in docs/design.md, section 5, of the nipath repository; the viewer "
            "page at `/` plans from a browser."
        ),
        docs_url=None,
        redoc_url=None,
        openapi_url=None,
        default_response_class=JsonLine,
    )
    app.state.settings = cfg
    app.state.metrics = metrics
    # Set by begin_stop() (a signal handler): a stop that comes before the pool exists.
    app.state.stopping = threading.Event()

    @app.exception_handler(RequestValidationError)
    async def _on_validation(request: Request, exc: RequestValidationError) -> Response:
        return _validation_problem([dict(e) for e in exc.errors()])

    @app.exception_handler(StarletteHTTPException)
    async def _on_http(request: Request, exc: StarletteHTTPException) -> Response:
        kind = {400: "bad-request", 404: "not-found", 405: "method-not-allowed"}.get(
            exc.status_code, "internal"
        )
        # Starlette puts the allowed methods of a 405 in ``Allow`` (RFC 9110 requires it).
        headers = dict(exc.headers) if exc.headers else None
        return problem(exc.status_code, kind, str(exc.detail), headers=headers)

    @app.exception_handler(Exception)
    async def _on_error(request: Request, exc: Exception) -> Response:
        log.exception(
            orjson.dumps({"event": "unhandled-error", "request_id": _request_id(request)}).decode()
        )
        return problem(
            500,
            "internal",
            "an internal error occurred; the request id is in the X-Request-ID header",
        )

    @app.get("/healthz", summary="Liveness", tags=["health"])
    def healthz() -> dict[str, str]:
        """Return 200 while the process is up."""
        return {"status": "ok"}

    @app.get(
        "/readyz",
        summary="Readiness",
        tags=["health"],
        responses={503: {"description": "workers are not all up", "content": _PROBLEM}},
    )
    def readyz(request: Request) -> Response:
        """Return 200 when every planner worker is running."""
        pool: PlanPool | None = getattr(request.app.state, "pool", None)
        if pool is None or not pool.alive():
            return problem(503, "not-ready", "the planner worker processes are not all up yet")
        return JsonLine({"status": "ready", "workers": pool.size, "queue_depth": pool.depth()})

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> FileResponse:
        """Serve the icon browsers ask for (Swagger UI's, shipped with the service)."""
        return FileResponse(DOCS_ASSETS / "favicon.png", media_type="image/png")

    # HEAD for probes that only look at the status; kept out of the OpenAPI document.
    for path, route in (("/healthz", healthz), ("/readyz", readyz)):
        app.add_api_route(path, route, methods=["HEAD"], include_in_schema=False)

    @app.get(
        "/metrics",
        summary="Prometheus metrics",
        tags=["health"],
        response_class=Response,
        responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}}},
    )
    def metrics_route() -> Response:
        """Return the metrics in the Prometheus text format."""
        return Response(metrics.render(), media_type="text/plain; version=0.0.4; charset=utf-8")

    # The viewer and the API browsers: static pages that need no key (the key field of
    # the viewer is sent with the API calls it makes).
    app.mount("/static/docs", StaticFiles(directory=DOCS_ASSETS), name="docs-assets")
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/", include_in_schema=False)
    @app.get("/viewer", include_in_schema=False)
    def viewer() -> FileResponse:
        """Serve the viewer page."""
        return FileResponse(
            STATIC / "viewer.html",
            media_type="text/html; charset=utf-8",
            headers={"Content-Security-Policy": PAGE_CSP},
        )

    @app.get("/openapi.json", include_in_schema=False)
    def openapi_route() -> JsonLine:
        """Serve the OpenAPI document (the one committed as openapi/openapi.json)."""
        return JsonLine(app.openapi())

    @app.get("/docs", include_in_schema=False)
    def docs() -> HTMLResponse:
        """Serve Swagger UI, from the service's own copy."""
        page = get_swagger_ui_html(
            openapi_url="/openapi.json",
            title="nipath API",
            swagger_js_url="/static/docs/swagger-ui-bundle.js",
            swagger_css_url="/static/docs/swagger-ui.css",
            swagger_favicon_url="/static/docs/favicon.png",
        )
        page.headers["Content-Security-Policy"] = PAGE_CSP
        return page

    @app.get("/redoc", include_in_schema=False)
    def redoc() -> HTMLResponse:
        """Serve ReDoc, from the service's own copy."""
        page = get_redoc_html(
            openapi_url="/openapi.json",
            title="nipath API",
            redoc_js_url="/static/docs/redoc.standalone.js",
            redoc_favicon_url="/static/docs/favicon.png",
            with_google_fonts=False,
        )
        page.headers["Content-Security-Policy"] = PAGE_CSP
        return page

    async def read_map(request: Request) -> Response:
        """Read a map the way `POST /plan` does, and return its obstacle polygons.

        The viewer draws the map from this before any robot is placed. Send
        `{"map": ...}` as JSON, or a multipart `map` file (SVG or JSON). `y_up` is false
        for SVG maps, which are drawn as in the drawing (y down).
        """
        parsed = await _read_request(request, robots=False)
        if isinstance(parsed, Response):
            return parsed
        try:
            try:
                model = await off_loop(MapRequest.model_validate, parsed)
            except ValidationError as err:
                return _validation_problem([dict(e) for e in err.errors()], MapRequest)
            too_big = _limits(model, cfg)
            if too_big is not None:
                return too_big
            # Read in a worker, as plans are: its memory cap, the time budget, cancellation,
            # and the size limits checked while the map is read.
            limits = {"max_obstacles": cfg.max_obstacles, "max_vertices": cfg.max_vertices}
            payload = await _as_bytes(request, {"map": parsed["map"]})
            del model
            await off_loop(dispose, parsed)
            return await _through_pool(
                request, payload, kind="map", budget=cfg.time_budget, limits=limits
            )
        finally:
            # Freed in pieces off the loop: a large tree freed at once holds the GIL.
            await off_loop(dispose, parsed)

    app.add_api_route(
        "/map",
        read_map,
        methods=["POST"],
        tags=["plan"],
        summary="Read a map",
        response_class=Response,
        openapi_extra={
            "requestBody": {
                "required": True,
                "content": {
                    "application/json": {"schema": {"$ref": "#/components/schemas/MapRequest"}},
                    "multipart/form-data": {
                        "schema": {
                            "type": "object",
                            "required": ["map"],
                            "properties": {
                                "map": {
                                    "type": "string",
                                    "format": "binary",
                                    "description": "the map: an SVG document, or JSON",
                                }
                            },
                        }
                    },
                },
            },
            "responses": {
                "200": {
                    "description": "The obstacles the planner reads from the map",
                    "content": {JSON: {"schema": {"$ref": "#/components/schemas/MapOutline"}}},
                },
                **{
                    str(code): {"description": _ERRORS[code], "content": _PROBLEM}
                    for code in (401, 408, 413, 415, 422, 500, 503, 504)
                },
            },
        },
    )

    async def plan_advance(request: Request) -> Response:
        """Where every robot of a timed plan is at time `t`: the next request's fleet.

        Send `{"request": ..., "response": ..., "t": seconds}` (a request with `motion`
        and `strategy: timed`, and its response). The answer,
        `{"committed": [...], "parked": [...]}`, goes into the next request as it is:
        robots still driving are committed, robots that arrived are parked at their
        destinations, robots that were discarded at their sources.
        """
        parsed = await _read_request(request, robots=False)
        if isinstance(parsed, Response):
            return parsed
        try:
            model = await off_loop(AdvanceRequest.model_validate, parsed)
        except ValidationError as err:
            return _validation_problem([dict(e) for e in err.errors()], AdvanceRequest)
        # In a worker, as plans are (it times every robot again): the memory cap, the
        # time budget and cancellation.
        payload = await _as_bytes(request, parsed)
        del model
        await off_loop(dispose, parsed)
        return await _through_pool(
            request, payload, kind="advance", budget=cfg.time_budget, limits={}
        )

    app.add_api_route(
        "/plan/advance",
        plan_advance,
        methods=["POST"],
        tags=["plan"],
        summary="Advance a timed plan",
        response_class=Response,
        openapi_extra={
            "requestBody": {
                "required": True,
                "content": {
                    "application/json": {"schema": {"$ref": "#/components/schemas/AdvanceRequest"}}
                },
            },
            "responses": {
                "200": {
                    "description": "The committed and parked robots at time t",
                    "content": {JSON: {"schema": {"$ref": "#/components/schemas/FleetState"}}},
                },
                **{
                    str(code): {"description": _ERRORS[code], "content": _PROBLEM}
                    for code in (401, 413, 415, 422)
                },
            },
        },
    )

    async def plan(request: Request) -> Response:
        """Plan non-intersecting smooth paths; answer GeoJSON, or SVG for `Accept: image/svg+xml`.

        A robot that cannot be planned is not an error: its feature has
        `status: "discarded"` and a `reason`.  `?time_budget=S` lowers the service's
        time budget for this request (it can never raise it).
        """
        return await _plan(request, vda5050=False)

    async def plan_vda5050(request: Request) -> Response:
        """Plan, and answer one VDA 5050 order per planned robot (`nipath.to_vda5050`).

        The same request as `POST /plan` (its `vda5050` object sets the order headers,
        its `motion` object the timing and `maxSpeed`).  `orders[i].order` is the VDA
        5050 2.1.0 order message to send to that vehicle, `orders[i].wave` the wave it
        belongs to; `discarded` lists the robots that got no order.
        """
        return await _plan(request, vda5050=True)

    async def _plan(request: Request, *, vda5050: bool) -> Response:
        servable = (JSON,) if vda5050 else SERVABLE
        answer = negotiate(request.headers.get("accept"), servable)
        if answer is None:
            return problem(
                406,
                "not-acceptable",
                f"this route answers {', '.join(servable)}; "
                f"the Accept header {request.headers.get('accept')!r} allows none of them",
                acceptable=list(servable),
            )
        parsed = await _read_request(request)
        if isinstance(parsed, Response):
            return parsed
        try:
            try:
                model = await off_loop(PlanRequest.model_validate, parsed)
            except ValidationError as err:
                return _validation_problem([dict(e) for e in err.errors()])
            too_big = _limits(model, cfg)
            if too_big is not None:
                return too_big
            budget = cfg.time_budget
            asked = request.query_params.get("time_budget")
            if asked is not None:
                try:
                    value = float(asked)
                except ValueError:
                    value = float("nan")
                if not value > 0:
                    return _invalid("time_budget", "must be a number > 0", "must be > 0")
                budget = min(budget, value)
            # Obstacle maps were counted above; SVG and GeoJSON maps only once read.
            limits = (
                {}
                if isinstance(model.map, ObstacleMap)
                else {"max_obstacles": cfg.max_obstacles, "max_vertices": cfg.max_vertices}
            )
            payload = await _as_bytes(request, parsed)
            del model
            await off_loop(dispose, parsed)
            return await _through_pool(
                request, payload, budget=budget, limits=limits, answer=answer, vda5050=vda5050
            )
        finally:
            # Freed in pieces off the loop: a large tree freed at once holds the GIL.
            await off_loop(dispose, parsed)

    async def _as_bytes(request: Request, parsed: dict[str, Any]) -> bytes:
        """Return the request as the JSON the worker reads, so that what waits is bytes.

        A parsed body is millions of objects that every garbage collection scans while
        holding the GIL (three 40 000-feature maps waiting stalled /healthz 1.5 s),
        and ten times its size; bytes are neither.  A JSON body is sent as it came
        (its duplicate keys were refused), other bodies as the dict they became.
        """
        ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if ctype == "application/json" or ctype.endswith("+json"):
            raw: bytes = await request.body()
            return raw
        return await off_loop(orjson.dumps, parsed)

    async def _through_pool(
        request: Request,
        payload: bytes,
        *,
        budget: float,
        limits: dict[str, int],
        kind: str = "plan",
        answer: str = JSON,
        vda5050: bool = False,
    ) -> Response:
        """Run a plan (or a map read) in the worker pool and answer its outcome."""
        picture = answer == SVG
        pool: PlanPool = request.app.state.pool
        try:
            future = pool.submit(
                payload,
                picture=picture,
                budget=budget,
                limits=limits,
                vda5050=vda5050,
                kind=kind,
            )
        except ShuttingDown:
            return _shutting_down()
        except QueueFull:
            return problem(
                503,
                "queue-full",
                f"all {pool.size} workers are busy and "
                f"{cfg.queue_size} plans are waiting; retry shortly",
                headers={"Retry-After": "1"},
            )
        del payload
        # A client that leaves stops its plan: dropped from the queue, or stopped.
        outcome: Outcome | None = await pool.outcome(future, client_gone(request.receive))
        if outcome is None:
            return Response(status_code=CLIENT_GONE)
        metrics.plan_seconds.labels(outcome.kind).observe(outcome.seconds)
        if outcome.kind == "ok":
            metrics.robots.labels("planned").inc(outcome.robots[0])
            metrics.robots.labels("discarded").inc(outcome.robots[1])
            metrics.count_map_cache(*outcome.map_cache)
            if picture:
                return Response(outcome.body, media_type=SVG)
            return Response(outcome.body + b"\n", media_type=answer)
        if outcome.kind == "input_error":
            return _invalid(outcome.location, outcome.message, merged=outcome.merged)
        if outcome.kind == "unavailable":
            return _shutting_down()
        if outcome.kind == "timeout":
            what = {"map": "reading the map", "advance": "advancing the plan"}.get(kind, "the plan")
            tail = "; its worker did not stop and was replaced" if outcome.replaced else ""
            return problem(
                504,
                "timeout",
                f"{what} took longer than its budget of {budget:g} s and was stopped{tail}",
            )
        if outcome.kind == "crashed":
            return problem(
                500,
                "worker-crashed",
                "the worker planning this request died "
                f"({outcome.message}: killed or out of memory); it was replaced, "
                "the request was not completed",
            )
        log.error(
            orjson.dumps(
                {
                    "event": "plan-error",
                    "request_id": _request_id(request),
                    "error": outcome.message,
                }
            ).decode()
        )
        return problem(500, "internal", "an internal error occurred while planning")

    plan_openapi = {
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": {"$ref": "#/components/schemas/PlanRequest"},
                    "examples": REQUEST_EXAMPLES,
                },
                "multipart/form-data": {
                    "schema": {
                        "type": "object",
                        "required": ["map", "request"],
                        "properties": {
                            "map": {
                                "type": "string",
                                "format": "binary",
                                "description": "the map: an SVG document, or JSON",
                            },
                            "request": {
                                "type": "string",
                                "format": "binary",
                                "description": "the request JSON without its map",
                            },
                        },
                    }
                },
            },
        },
        "parameters": [
            {
                "name": "time_budget",
                "in": "query",
                "required": False,
                "schema": {"type": "number", "exclusiveMinimum": 0},
                "description": "seconds; lowers the service's budget for this plan",
            }
        ],
        "responses": {
            "200": {
                "description": "One feature per robot, planned or discarded",
                "content": {
                    GEOJSON: {
                        "schema": {"$ref": "#/components/schemas/PlanResponse"},
                    },
                    JSON: {"schema": {"$ref": "#/components/schemas/PlanResponse"}},
                    SVG: {
                        "schema": {
                            "type": "string",
                            "description": "the picture, for `Accept: image/svg+xml`",
                        }
                    },
                },
            },
            **{
                str(code): {"description": text, "content": _PROBLEM}
                for code, text in _ERRORS.items()
            },
        },
    }
    for path in ("/plan", "/v1/plan"):
        app.add_api_route(
            path,
            plan,
            methods=["POST"],
            tags=["plan"],
            summary="Plan paths",
            response_class=Response,
            openapi_extra=plan_openapi,
            include_in_schema=path == "/plan",
            operation_id=f"plan{path}",
        )
    orders_schema = {
        "type": "object",
        "required": ["orders", "discarded"],
        "properties": {
            "orders": {
                "type": "array",
                "description": "One per planned robot, in request order",
                "items": {
                    "type": "object",
                    "required": ["robot_id", "wave", "start_s", "duration_s", "order"],
                    "properties": {
                        "robot_id": {"type": "string"},
                        "wave": {
                            "type": "integer",
                            "minimum": 1,
                            "description": "release the order when wave - 1 has arrived",
                        },
                        "start_s": {
                            "type": ["number", "null"],
                            "description": "s after wave 1 starts (null without motion)",
                        },
                        "duration_s": {
                            "type": ["number", "null"],
                            "description": "s from start to arrival (null without motion)",
                        },
                        "order": {
                            "type": "object",
                            "description": "the VDA 5050 2.1.0 order message (metres, radians)",
                        },
                    },
                },
            },
            "discarded": {
                "type": "array",
                "items": {
                    "type": "object",
                    "required": ["robot_id", "reason"],
                    "properties": {"robot_id": {"type": "string"}, "reason": {"type": "string"}},
                },
            },
        },
    }
    app.add_api_route(
        "/plan/vda5050",
        plan_vda5050,
        methods=["POST"],
        tags=["plan"],
        summary="Plan paths, answer VDA 5050 orders",
        response_class=Response,
        openapi_extra={
            **plan_openapi,
            "responses": {
                "200": {
                    "description": "One VDA 5050 order per planned robot, and the discarded",
                    "content": {JSON: {"schema": orders_schema}},
                },
                **{
                    str(code): {"description": text, "content": _PROBLEM}
                    for code, text in _ERRORS.items()
                    if code != 406
                },
                "406": {
                    "description": "The Accept header does not allow application/json",
                    "content": _PROBLEM,
                },
            },
        },
        operation_id="plan_vda5050",
    )

    def openapi() -> dict[str, Any]:
        if app.openapi_schema:
            return app.openapi_schema
        doc = get_openapi(
            title=app.title, version=app.version, description=app.description, routes=app.routes
        )
        comps = doc.setdefault("components", {}).setdefault("schemas", {})
        for model in (PlanRequest, MapRequest, PlanResponse, AdvanceRequest, FleetState):
            schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
            comps.update(schema.pop("$defs", {}))
            comps[model.__name__] = schema
        comps["MapOutline"] = {
            "type": "object",
            "required": ["obstacles", "bounds", "y_up"],
            "properties": {
                "obstacles": {
                    "type": "array",
                    "description": "polygons [[x, y], ...] in map units",
                    "items": {
                        "type": "array",
                        "items": {"type": "array", "items": {"type": "number"}},
                    },
                },
                "bounds": {
                    "description": "[xmin, ymin, xmax, ymax] in map units, or null",
                    "anyOf": [
                        {
                            "type": "array",
                            "items": {"type": "number"},
                            "minItems": 4,
                            "maxItems": 4,
                        },
                        {"type": "null"},
                    ],
                },
                "y_up": {"type": "boolean", "description": "false for SVG maps (y down)"},
            },
        }
        comps["Problem"] = {
            "type": "object",
            "required": ["type", "title", "status", "detail"],
            "properties": {
                "type": {"type": "string", "description": "a URI naming the kind of error"},
                "title": {"type": "string", "description": "the same for every error of a type"},
                "status": {"type": "integer", "description": "the HTTP status"},
                "detail": {"type": "string", "description": "what went wrong, to act on"},
                "errors": {
                    "type": "array",
                    "description": "for invalid input: every problem found",
                    "items": {
                        "type": "object",
                        "properties": {
                            "location": {
                                "type": "string",
                                "description": "where in the request, e.g. robots[3].source",
                            },
                            "detail": {"type": "string", "description": "what is wrong there"},
                            "merged": {
                                "type": "array",
                                "items": {"type": "string"},
                                "description": (
                                    "every part of the map the error concerns, when the "
                                    "detail names only the nearest ones (obstacles merged "
                                    "into the one an endpoint is inside)"
                                ),
                            },
                        },
                    },
                },
            },
        }
        for route in doc["paths"].values():
            for op in route.values():
                if isinstance(op, dict) and op.get("responses", {}).get("422", {}).get(
                    "content", {}
                ).get("application/json"):
                    op["responses"]["422"] = {"description": _ERRORS[422], "content": _PROBLEM}
        # Added after get_openapi, which drops None values: an example's nulls are data.
        doc["paths"]["/plan"]["post"]["responses"]["200"]["content"][GEOJSON]["example"] = (
            _EXAMPLE_RESPONSE
        )
        comps.pop("HTTPValidationError", None)
        comps.pop("ValidationError", None)
        app.openapi_schema = doc
        return doc

    app.openapi = openapi  # type: ignore[method-assign]

    inner: Any = app
    wrapped: Any = BodyLimit(
        HeadAsGet(inner),
        cfg.max_body_bytes,
        read_timeout=cfg.read_timeout,
        max_uploads=cfg.max_uploads,
        max_pending=cfg.max_pending_bytes,
        min_rate=cfg.min_upload_rate,
        grace=cfg.upload_grace,
    )
    wrapped = ApiKeys(wrapped, cfg.api_keys)
    if cfg.cors_origins:
        wrapped = CORSMiddleware(
            wrapped,
            allow_origins=cfg.cors_origins,
            allow_methods=["GET", "POST"],
            allow_headers=["*"],
            expose_headers=["X-Request-ID", "Retry-After"],
        )
    wrapped = AccessLog(wrapped, metrics)
    app.state.asgi = wrapped
    return app


def asgi_app() -> Any:
    """Return the served ASGI app: the middleware stack around :func:`create_app`.

    The uvicorn factory (``uvicorn --factory service.main:asgi_app``): settings are read
    when the server starts, not when the module is imported.
    """
    return create_app().state.asgi
