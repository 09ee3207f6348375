"""The FastAPI application: routes, error mapping and the worker pool's lifecycle.

Handlers hold no planning logic: they parse and validate the body, hand the request to
the worker pool (which runs :func:`nipath.plan_json`) and map the outcome to HTTP.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import orjson
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.openapi.utils import get_openapi
from pydantic import ValidationError
from starlette.datastructures import UploadFile
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.responses import JSONResponse, Response

from service.config import Settings, get_settings
from service.metrics import Metrics
from service.middleware import AccessLog, ApiKeys, BodyLimit
from service.pool import Outcome, PlanPool, QueueFull
from service.problems import problem
from service.schemas import ObstacleMap, PlanRequest, location

__all__ = ["asgi_app", "create_app"]

log = logging.getLogger("nipath.service")

GEOJSON = "application/geo+json"
SVG = "image/svg+xml"
_PROBLEM = {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}
_ERRORS = {
    401: "API keys are configured and the request has none, or a wrong one",
    413: "The body is over NIPATH_MAX_BODY_BYTES",
    415: "The content type is neither application/json nor multipart/form-data",
    422: "The request is invalid: `errors` lists each location and what is wrong",
    500: "The worker planning the request died, or an internal error",
    503: "Every worker is busy and the queue is full (see Retry-After)",
    504: "The plan exceeded its time budget; its worker was replaced",
}
_EXAMPLE_RESPONSE = {
    "type": "FeatureCollection",
    "features": [
        {
            "type": "Feature",
            "id": "r1",
            "geometry": {"type": "LineString", "coordinates": [[10, 120], [990, 130]]},
            "properties": {
                "robot_id": "r1",
                "status": "planned",
                "success_class": "HIGH",
                "priority": 0,
                "attempts": 1,
                "attempt_budget": 40,
                "length": 980.05,
                "min_turn_radius": None,
                "reference_path": [[10, 120], [990, 130]],
                "segments": [{"type": "line", "points": [[10, 120], [990, 130]]}],
                "reason": None,
            },
        }
    ],
    "summary": {"robots": 1, "planned": 1, "discarded": 0, "verified": True},
}


def _validation_problem(errors: list[dict[str, Any]]) -> Response:
    items = [
        {"location": location(tuple(e.get("loc", ()))), "detail": e.get("msg", "")} for e in errors
    ]
    first = items[0] if items else {"location": "", "detail": "invalid request"}
    where = f"{first['location']}: " if first["location"] else ""
    return problem(422, "invalid-request", f"{where}{first['detail']}", errors=items)


def _invalid(location: str, message: str, detail: str | None = None) -> Response:
    """Return a 422 problem with one error at ``location``."""
    where = f"{location}: " if location else ""
    return problem(
        422,
        "invalid-request",
        f"{where}{message}",
        errors=[{"location": location, "detail": detail or message}],
    )


async def _read_request(request: Request) -> dict[str, Any] | Response:
    """Parse a JSON or multipart body into the request dict (or an error response)."""
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == "application/json" or ctype.endswith("+json"):
        raw = await request.body()
        try:
            data = orjson.loads(raw)
        except orjson.JSONDecodeError as err:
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
        try:
            data = orjson.loads(parts.get("request", "{}"))
        except orjson.JSONDecodeError as err:
            return _invalid("request", f"the 'request' part is not JSON: {err}", str(err))
        if not isinstance(data, dict):
            return _invalid("request", "the 'request' part must be a JSON object", "not an object")
        mtext = parts.get("map")
        if mtext is None:
            return _invalid("map", "the 'map' file part is missing", "missing")
        if mtext.lstrip().startswith("{"):
            try:
                data["map"] = orjson.loads(mtext)
            except orjson.JSONDecodeError as err:
                return _invalid("map", f"the map part is not JSON: {err}", str(err))
        else:
            data["map"] = {"svg": mtext}
    else:
        return problem(
            415,
            "unsupported-media-type",
            f"send application/json or multipart/form-data, not {ctype or 'nothing'}",
        )
    if not isinstance(data, dict):
        return _invalid("", "the body must be a JSON object", "not an object")
    return data


def _limits(req: PlanRequest, settings: Settings) -> Response | None:
    msgs = []
    if len(req.robots) > settings.max_robots:
        msgs.append(
            (
                "robots",
                f"{len(req.robots)} robots exceed this service's limit of "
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


def _wants_picture(request: Request) -> bool:
    accept = request.headers.get("accept", "")
    return SVG in accept and "json" not in accept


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
        pool = PlanPool(cfg.workers, cfg.queue_size, on_queue=metrics.queue_depth.set)
        app.state.pool = pool
        # Serve only once the workers have imported the planner.
        await asyncio.get_running_loop().run_in_executor(None, pool.wait_ready)
        log.info(
            orjson.dumps(
                {"event": "startup", "workers": pool.size, "queue_size": cfg.queue_size}
            ).decode()
        )
        try:
            yield
        finally:
            await asyncio.get_running_loop().run_in_executor(None, pool.close)
            log.info('{"event": "shutdown"}')

    app = FastAPI(
        title="nipath",
        version="0.1.0",
        lifespan=lifespan,
        description="Non-intersecting, curvature-bounded paths for many robots.",
    )
    app.state.settings = cfg
    app.state.metrics = metrics

    @app.exception_handler(RequestValidationError)
    async def _on_validation(request: Request, exc: RequestValidationError) -> Response:
        return _validation_problem([dict(e) for e in exc.errors()])

    @app.exception_handler(StarletteHTTPException)
    async def _on_http(request: Request, exc: StarletteHTTPException) -> Response:
        kind = {404: "not-found", 405: "method-not-allowed"}.get(exc.status_code, "internal")
        return problem(exc.status_code, kind, str(exc.detail))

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
        return JSONResponse({"status": "ready", "workers": pool.size, "queue_depth": pool.depth()})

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

    async def plan(request: Request) -> Response:
        """Plan non-intersecting smooth paths; answer GeoJSON, or SVG for `Accept: image/svg+xml`.

        A robot that cannot be planned is not an error: its feature has
        `status: "discarded"` and a `reason`.  `?time_budget=S` lowers the service's
        time budget for this request (it can never raise it).
        """
        parsed = await _read_request(request)
        if isinstance(parsed, Response):
            return parsed
        try:
            model = PlanRequest.model_validate(parsed)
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
        picture = _wants_picture(request)
        pool: PlanPool = request.app.state.pool
        try:
            # Obstacle maps were counted above; SVG and GeoJSON maps only once read.
            limits = (
                {}
                if isinstance(model.map, ObstacleMap)
                else {"max_obstacles": cfg.max_obstacles, "max_vertices": cfg.max_vertices}
            )
            future = pool.submit(parsed, picture=picture, budget=budget, limits=limits)
        except QueueFull:
            return problem(
                503,
                "queue-full",
                f"all {pool.size} workers are busy and "
                f"{cfg.queue_size} plans are waiting; retry shortly",
                headers={"Retry-After": "1"},
            )
        outcome: Outcome = await asyncio.wrap_future(future)
        metrics.plan_seconds.labels(outcome.kind).observe(outcome.seconds)
        if outcome.kind == "ok":
            metrics.robots.labels("planned").inc(outcome.robots[0])
            metrics.robots.labels("discarded").inc(outcome.robots[1])
            return Response(outcome.body, media_type=SVG if picture else GEOJSON)
        if outcome.kind == "input_error":
            return _invalid(outcome.location, outcome.message)
        if outcome.kind == "timeout":
            return problem(
                504,
                "timeout",
                f"the plan took longer than its budget of {budget:g} s;"
                " its worker was stopped and replaced",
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
                "application/json": {"schema": {"$ref": "#/components/schemas/PlanRequest"}},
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
                        "example": _EXAMPLE_RESPONSE,
                    },
                    SVG: {"schema": {"type": "string"}},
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

    def openapi() -> dict[str, Any]:
        if app.openapi_schema:
            return app.openapi_schema
        doc = get_openapi(
            title=app.title, version=app.version, description=app.description, routes=app.routes
        )
        comps = doc.setdefault("components", {}).setdefault("schemas", {})
        req = PlanRequest.model_json_schema(ref_template="#/components/schemas/{model}")
        comps.update(req.pop("$defs", {}))
        comps["PlanRequest"] = req
        comps["Problem"] = {
            "type": "object",
            "required": ["type", "title", "status", "detail"],
            "properties": {
                "type": {"type": "string"},
                "title": {"type": "string"},
                "status": {"type": "integer"},
                "detail": {"type": "string"},
                "errors": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "properties": {
                            "location": {"type": "string"},
                            "detail": {"type": "string"},
                        },
                    },
                },
            },
        }
        comps["PlanResponse"] = {
            "type": "object",
            "required": ["type", "features", "summary"],
            "properties": {
                "type": {"const": "FeatureCollection"},
                "features": {"type": "array", "items": {"type": "object"}},
                "summary": {"type": "object"},
            },
        }
        for route in doc["paths"].values():
            for op in route.values():
                if isinstance(op, dict) and op.get("responses", {}).get("422", {}).get(
                    "content", {}
                ).get("application/json"):
                    op["responses"]["422"] = {"description": _ERRORS[422], "content": _PROBLEM}
        comps.pop("HTTPValidationError", None)
        comps.pop("ValidationError", None)
        app.openapi_schema = doc
        return doc

    app.openapi = openapi  # type: ignore[method-assign]

    inner: Any = app
    wrapped: Any = BodyLimit(inner, cfg.max_body_bytes)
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
