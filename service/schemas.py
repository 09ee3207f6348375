"""Request and response models: validation, and the schemas of the OpenAPI document.

The request models validate ``POST /plan`` bodies (``extra="forbid"``: a misspelt
field is an error).  The response models only document what :func:`nipath.plan_json`
returns (docs/design.md section 5); the service never builds responses through them.
"""

from __future__ import annotations

import types
import typing
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

__all__ = [
    "REQUEST_EXAMPLES",
    "MapRequest",
    "PlanRequest",
    "PlanResponse",
    "allowed_fields",
    "location",
]

Coordinate = Annotated[float, Field(allow_inf_nan=False)]
Point = Annotated[list[Coordinate], Field(min_length=2, max_length=2)]
Bounds = Annotated[list[Coordinate], Field(min_length=4, max_length=4)]
_BOUNDS = (
    "Workspace bounds `[xmin, ymin, xmax, ymax]` in map units. Paths stay inside (a path "
    "may run along the boundary); with `robot_radius` > 0 the robots' centres keep that "
    "far inside. Default: none (unbounded)."
)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ObstacleMap(_Strict):
    """Obstacles as polygons (lists of [x, y] vertices, map units)."""

    obstacles: list[Annotated[list[Point], Field(min_length=3)]] = Field(
        default_factory=list,
        description=(
            "Simple polygons `[[x, y], ...]` in map units: 3 or more distinct vertices, "
            "any orientation, convex or concave, closing point optional. Overlapping or "
            "touching obstacles are merged into one. Default: `[]`."
        ),
        examples=[[[[100, 100], [200, 100], [150, 180]]]],
    )
    bounds: Bounds | None = Field(None, description=_BOUNDS, examples=[[0, 0, 1000, 1000]])


class SvgMap(_Strict):
    """An SVG document (as a string) whose closed shapes are the obstacles."""

    svg: str = Field(
        min_length=1,
        description=(
            "An SVG document, at most 8 MiB. Obstacles are its `<polygon>`, closed "
            "`<polyline>`, `<rect>`, `<circle>`, `<ellipse>` and the closed subpaths of "
            "`<path>`, with every transform applied; hidden layers, `<defs>` and text "
            "are skipped. DTDs and entities are refused."
        ),
    )
    bounds: Bounds | None = Field(None, description=_BOUNDS, examples=[[0, 0, 1000, 1000]])
    units: Literal["user", "px", "mm"] = Field(
        "user",
        description=(
            "How the drawing's coordinates become map units: `user` (default) = SVG "
            "user units as drawn (the root viewBox is ignored); `px` = CSS pixels, "
            "96 per inch, through the root viewport; `mm` = millimetres."
        ),
    )
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = Field(
        None,
        description=(
            "Largest distance, in map units (> 0), between a curve (arc, circle, "
            "Bezier) and the polygon it is flattened to; the polygon is grown by it so "
            "it contains the curve. Default: 1/1000 of the drawing's extent."
        ),
    )


class GeoJsonMap(BaseModel):
    """A GeoJSON FeatureCollection of Polygon / MultiPolygon features (map units)."""

    model_config = ConfigDict(extra="allow")
    type: Literal["FeatureCollection"] = Field(description="Always `FeatureCollection`.")
    features: list[dict[str, Any]] = Field(
        description=(
            "`Polygon` / `MultiPolygon` features; coordinates `[x, y]` in map units (no "
            "reprojection; a third value is ignored). Polygons with holes are rejected."
        )
    )
    bounds: Bounds | None = Field(None, description=_BOUNDS, examples=[[0, 0, 1000, 1000]])


def _map_kind(value: Any) -> str:
    if isinstance(value, dict):
        if "svg" in value:
            return "svg-map"
        if value.get("type") == "FeatureCollection":
            return "geojson-map"
    return "obstacle-map"


MAP_TAGS = ("svg-map", "geojson-map", "obstacle-map")

AnyMap = Annotated[
    Annotated[ObstacleMap, Tag("obstacle-map")]
    | Annotated[SvgMap, Tag("svg-map")]
    | Annotated[GeoJsonMap, Tag("geojson-map")],
    Discriminator(_map_kind),
    Field(
        description=(
            "The floor: obstacle polygons, a GeoJSON FeatureCollection, or "
            '`{"svg": "<svg ...>"}`. All coordinates are in map units.'
        )
    ),
]


class Robot(_Strict):
    """One robot: a unique id, where it starts, where it must go."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [{"id": "r1", "source": [10, 120], "destination": [990, 130]}]
        },
    )

    id: str = Field(min_length=1, description="Unique among the request's robots.")
    source: Point = Field(
        description=(
            "Start `[x, y]` in map units, in free space (on an obstacle's boundary is "
            "allowed when `robot_radius` is 0), inside the bounds, and at least "
            "`2 * robot_radius + clearance` from every other robot's endpoints."
        ),
    )
    destination: Point = Field(
        description="Goal `[x, y]` in map units; the same rules as `source`, and not equal to it."
    )


Limit = Annotated[float, Field(ge=1e-6, le=1e6, allow_inf_nan=False)]


class Motion(_Strict):
    """The robots' motion limits (SI units): timing of every path and VDA 5050 speeds."""

    max_speed: Limit = Field(description="Top speed in m/s, 1e-6 to 1e6.", examples=[1.5])
    max_accel: Limit = Field(description="Largest acceleration in m/s^2.", examples=[0.5])
    max_decel: Limit | None = Field(
        None, description="Largest braking deceleration in m/s^2. Default: `max_accel`."
    )
    max_lateral_accel: Limit | None = Field(
        None,
        description=(
            "Largest lateral acceleration in m/s^2: on an arc of radius r metres the "
            "speed is at most `sqrt(max_lateral_accel * r)`. Default: `max_accel`."
        ),
    )
    units_per_meter: Annotated[float, Field(ge=1e-9, le=1e9, allow_inf_nan=False)] | None = Field(
        None,
        description="Map units per metre (1e-9 to 1e9), e.g. 1000 for a map in mm. Default 1.",
    )


class Vda5050Frame(_Strict):
    """How map points become VDA 5050 points (a right-handed frame, theta counter-clockwise)."""

    y_up: bool | None = Field(
        None,
        description=(
            "Mirror y: `x' = (x - ox) / upm`, `y' = (oy - y) / upm`; headings become "
            "`-theta` and `leftWidth` / `rightWidth` swap. Default: true for SVG maps "
            "(drawn y down), false for others."
        ),
    )
    origin: list[float] | None = Field(
        None,
        min_length=2,
        max_length=2,
        description=(
            "The map point `[ox, oy]` that becomes VDA 5050 (0, 0), in map units. Default "
            "for SVG maps: the drawing's bottom-left corner (root viewBox min-x, min-y + "
            "height; without a viewBox its height, then the bounds' top); else [0, 0]."
        ),
    )


class Vda5050Options(_Strict):
    """Header fields of the VDA 5050 orders built by ``POST /plan/vda5050``."""

    manufacturer: str | None = Field(
        None, description="`manufacturer` of every order. Default `nipath`."
    )
    serial_numbers: dict[str, str] | None = Field(
        None,
        description="Robot id to the vehicle's `serialNumber`; a robot not listed uses its id.",
        examples=[{"r1": "AGV-0001"}],
    )
    map_id: str | None = Field(None, description="`mapId` of the node positions. Default `map`.")
    order_id_prefix: str | None = Field(
        None, description="`orderId` = this prefix + the robot id. Default `nipath-`."
    )
    timestamp: str | None = Field(
        None,
        description=(
            "ISO 8601 date-time with a time zone, e.g. `2026-03-11T11:40:03.12Z`, written to "
            "every order. Default: now (so it differs from call to call)."
        ),
    )
    frame: Vda5050Frame | None = Field(
        None, description="The VDA 5050 map frame: `{y_up, origin}`."
    )


class PathSegment(_Strict):
    """One exact piece of a committed path, as a response's ``segments`` give it."""

    type: Literal["line", "quadratic"] = Field(description="`line` (2 points) or `quadratic` (3).")
    points: list[Point] = Field(min_length=2, max_length=3, description="Map units.")


class CommittedWait(_Strict):
    """A wait of a committed robot still ahead of it, as in the response that planned it."""

    at: Annotated[float, Field(allow_inf_nan=False)] = Field(
        description="Arc length of its given path, map units."
    )
    robot_id: str = Field(description="Another committed robot.")
    distance: Annotated[float, Field(allow_inf_nan=False)] = Field(
        description="Arc length of that robot's given path, map units."
    )


class CommittedRobot(_Strict):
    """A robot already driving a plan: new robots are planned round it, in time."""

    id: str = Field(min_length=1, description="Unique among robots, committed and parked.")
    segments: list[PathSegment] = Field(
        min_length=1, description="Its exact path, as `properties.segments` of a response."
    )
    distance: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        description="How far along `segments` it is now, map units (short of the end)."
    )
    waits: list[CommittedWait] = Field(
        default_factory=list,
        description="Its waits still ahead, naming committed robots only (it never waits "
        "for a new one).",
    )
    speed: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        0.0, description="Its speed now, m/s. Default 0: it resumes from rest."
    )


class ParkedRobot(_Strict):
    """A robot standing still for the whole plan."""

    id: str = Field(min_length=1, description="Unique among robots, committed and parked.")
    position: Point = Field(description="Where it stands, map units.")


class PlanRequest(_Strict):
    """The body of ``POST /plan`` (docs/design.md section 5)."""

    model_config = ConfigDict(extra="forbid")

    map: AnyMap
    robots: list[Robot] = Field(
        min_length=1,
        description="The robots to plan, one or more; the response lists them in this order.",
    )
    turning_radius: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        0.0,
        description=(
            "Smallest radius of curvature `R` of every arc, in map units, >= 0. "
            "Default 0: paths are polylines."
        ),
    )
    max_attempts: Annotated[int, Field(ge=1, le=10_000)] = Field(
        40,
        description=(
            "Attempts (searches) a HIGH-class robot may spend, 1 to 10000; MEDIUM gets "
            "half, LOW a quarter, at least 1. Default 40."
        ),
    )
    smoothing: Literal["curvature", "thesis"] = Field(
        "curvature",
        description=(
            "`curvature` (default): every arc has radius >= `turning_radius`, a corner "
            "that cannot meet it is a failed attempt. `thesis`: the thesis's legs "
            "`R tan(phi/2)`, whose arcs turn tighter than R (the real radius is reported)."
        ),
    )
    robot_radius: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        0.0,
        description=(
            "Robots are disks of this radius, in map units, >= 0: obstacles grow by it and "
            "the bounds shrink by it. Default 0 (point robots)."
        ),
    )
    clearance: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        0.0,
        description=(
            "Extra gap between two robots' disks, in map units, >= 0: paths keep "
            "`2 * robot_radius + clearance` apart. Default 0."
        ),
    )
    strategy: Literal["lanes", "thesis", "timed"] = Field(
        "lanes",
        description=(
            "`lanes` (default): each accepted path's corridor becomes an obstacle for the "
            "robots planned after it. `thesis`: the thesis's Stage I, which deletes the "
            "graph edges that touch an accepted path. `timed`: every robot drives its own "
            "shortest path; paths may cross and share aisles, and `properties.waits` order "
            "the robots in time (a robot detours only where no order can make it safe)."
        ),
    )
    order: Literal["shortest_first", "fewest_crossings"] | None = Field(
        None,
        description=(
            "The order robots are planned in. `shortest_first`: by straight-line length "
            "(the thesis). `fewest_crossings`: first a greedy independent set of the "
            "robots whose shortest paths on the map alone do not conflict (cross or come "
            "closer than the spacing), the rest after. Default (`null`): `shortest_first` under "
            "both strategies, which plans the most robots on average on every measured suite."
        ),
    )
    waves: bool = Field(
        False,
        description=(
            "When true, robots not planned in wave 1 are planned again in wave 2, 3, ... "
            "(a robot of a later wave waits, in `properties.waits`, for the robots of earlier "
            "waves whose paths come near its own). Default false."
        ),
    )
    motion: Motion | None = Field(
        None,
        description=(
            "Motion limits: when given, every planned feature gets `start_s`, `duration_s` "
            "and `times` (seconds, one per geometry point) and the summary `makespan_s`."
        ),
    )
    vda5050: Vda5050Options | None = Field(
        None, description="Order header fields for `POST /plan/vda5050` (ignored by `/plan`)."
    )
    committed: list[CommittedRobot] | None = Field(
        None,
        description=(
            "Robots already driving an earlier plan (`strategy: timed` only): new robots' "
            "paths and waits keep clear of them in time; they come back as features with "
            "`status: committed`, their path from where they are now."
        ),
    )
    parked: list[ParkedRobot] | None = Field(
        None,
        description=(
            "Robots standing still for the whole plan (`strategy: timed` only): new paths "
            "keep the separation from them; they come back as `status: parked` features."
        ),
    )


class FleetState(_Strict):
    """The answer of ``POST /plan/advance``: the next request's fleet."""

    committed: list[CommittedRobot] = Field(
        description="Robots still driving at `t`: path, distance along it, speed, waits ahead."
    )
    parked: list[ParkedRobot] = Field(
        description="Robots at rest at `t`: arrived (at their destinations) or discarded "
        "(at their sources); may be empty."
    )


class AdvanceRequest(_Strict):
    """The body of ``POST /plan/advance``: a timed plan and a time."""

    request: dict[str, Any] = Field(description="The request that was planned (with `motion`).")
    response: dict[str, Any] = Field(description="Its response body, as `POST /plan` gave it.")
    t: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        description="Seconds after the plan's start."
    )


class MapRequest(_Strict):
    """The body of ``POST /map``: just a map, to see what the planner will read from it."""

    map: AnyMap


# ----- responses (documentation only) -------------------------------------------------


class _Open(BaseModel):
    # Responses may grow fields: clients must ignore the ones they do not know.
    model_config = ConfigDict(extra="allow")


class Segment(_Open):
    """One exact piece of a path."""

    type: Literal["line", "quadratic", "cubic"] = Field(
        description="`line` (2 points), `quadratic` Bezier (3 control points) or `cubic` (4)."
    )
    points: list[Point] = Field(min_length=2, max_length=4, description="Map units.")


class Wait(_Open):
    """Hold at arc length ``at`` or before until ``robot_id`` is at ``distance`` or beyond."""

    at: float = Field(ge=0, description="Arc length of this robot's own path, map units.")
    robot_id: str = Field(description="The robot waited for (planned, not this one).")
    distance: float = Field(gt=0, description="Arc length of that robot's path, map units.")


class Hold(_Open):
    """Where and when a robot stands still part way in the nominal schedule."""

    at: float = Field(ge=0, description="Arc length of its path, map units.")
    from_s: float = Field(ge=0, description="When it stops there, s after the first start.")
    until_s: float = Field(ge=0, description="When it leaves, s after the first start.")


class LineString(_Open):
    """The path sampled within ``summary.chord_error`` of the exact pieces."""

    type: Literal["LineString"] = Field(description="Always `LineString`.")
    coordinates: list[Point] = Field(
        min_length=2, description="`[x, y]` points in map units, source to destination."
    )


class FeatureProperties(_Open):
    """What happened to one robot."""

    robot_id: str = Field(description="The robot's id, as in the request.")
    status: Literal["planned", "discarded", "committed", "parked"] = Field(
        description=(
            "`discarded` robots have `geometry: null` and a `reason`; `committed` and "
            "`parked` ones are the request's robots already on the floor (a `parked` "
            "feature's geometry is its Point)."
        )
    )
    reason: Literal["no_path", "attempts_exhausted", "turning_radius_unmet", "not_certified"] | (
        None
    ) = Field(
        None,
        description=(
            "Why a robot was discarded (null when planned): `no_path` = no route left in "
            "the graph; `attempts_exhausted` = every attempt collided and the budget is "
            "spent; `turning_radius_unmet` = every attempt failed because an arc of radius "
            "`turning_radius` did not fit; `not_certified` = the verifier rejected its path, "
            "so it was taken out of the answer."
        ),
    )
    success_class: Literal["HIGH", "MEDIUM", "LOW"] | None = Field(
        None,
        description="The thesis's success class, from earlier robots' straight lines "
        "(new robots only).",
    )
    priority: int | None = Field(
        None, ge=0, description="Position in the planning order, from 0 (new robots only)."
    )
    attempts: int | None = Field(None, ge=0, description="Attempts used (new robots only).")
    attempt_budget: int | None = Field(
        None, ge=1, description="Attempts allowed, from the class (new robots only)."
    )
    length: float | None = Field(
        None, description="Exact length in map units; null if discarded (or parked)."
    )
    min_turn_radius: float | None = Field(
        None, description="Smallest radius of curvature along the path; null for a polyline."
    )
    reference_path: list[Point] | None = Field(
        None, description="The discrete shortest path of the last attempt (map units)."
    )
    segments: list[Segment] | None = Field(
        None,
        description="The exact path, end to end, G1-continuous; null if discarded. A "
        "committed robot's: from where it is now.",
    )
    offset: float | None = Field(
        None,
        ge=0,
        description="Committed robots: how far along the path the request gave it the "
        "robot is (where `segments` begin), map units.",
    )
    speed: float | None = Field(
        None, ge=0, description="Committed robots: its speed now, m/s, as the request gave it."
    )
    alone_s: float | None = Field(
        None,
        ge=0,
        description="With `motion`, new robots: its trip alone on the map, s (null if it "
        "has no path alone).",
    )
    wave: int | None = Field(
        None,
        ge=1,
        description=(
            "The wave (from 1) the robot was planned in; null when discarded. Information "
            "only: `waits` orders the robots in time."
        ),
    )
    waits: list[Wait] = Field(
        default_factory=list,
        description=(
            "Hold at arc length `at` of this path (or before) until robot `robot_id` is at "
            "arc length `distance` of its own path (or beyond); `at: 0` means do not start. "
            "Any execution that honours every wait is collision-free and deadlock-free "
            "(certified)."
        ),
    )
    start_s: float | None = Field(
        None,
        ge=0,
        description=(
            "With `motion`: when the robot starts, s after the first start (once the robots "
            "it waits for are where its waits say); null when discarded."
        ),
    )
    duration_s: float | None = Field(
        None,
        ge=0,
        description=(
            "With `motion`: from leaving its source to arriving at rest, s; null when discarded."
        ),
    )
    holds: list[Hold] | None = Field(
        None,
        description=(
            "With `motion`: where the robot stands still part way in the nominal schedule "
            "and when (a wait that binds); null when discarded."
        ),
    )
    times: list[float] | None = Field(
        None,
        description=(
            "With `motion`: one time per `geometry` point, s from the robot's own start; "
            "null when discarded."
        ),
    )


class PointGeometry(_Open):
    """Where a parked robot stands."""

    type: Literal["Point"] = Field(description="Always `Point`.")
    coordinates: Point = Field(description="`[x, y]` in map units.")


class Feature(_Open):
    """One robot of the response (request order)."""

    type: Literal["Feature"] = Field(description="Always `Feature`.")
    id: str = Field(description="The robot id.")
    geometry: LineString | PointGeometry | None = Field(
        description="The path, sampled; null if discarded; a Point for a parked robot."
    )
    properties: FeatureProperties = Field(description="What happened to this robot.")


class Violation(_Open):
    """Something the verifier found wrong."""

    robot_id: str | None = Field(description="The robot concerned, if one is.")
    kind: str = Field(description="What kind of promise was broken, e.g. `intersection`.")
    detail: str = Field(description="What was found, for a person.")


class Summary(_Open):
    """Counts, the verifier's verdict, and where the time went."""

    robots: int = Field(ge=1, description="How many robots the request has.")
    planned: int = Field(ge=0, description="How many have a path.")
    discarded: int = Field(ge=0, description="How many were discarded (see their reason).")
    committed: int | None = Field(
        None, ge=0, description="Committed robots of the request (listed after the new ones)."
    )
    parked: int | None = Field(
        None, ge=0, description="Parked robots of the request (listed after the committed)."
    )
    verified: bool = Field(description="The independent verifier's verdict on exactly this body.")
    violations: list[Violation] = Field(description="Empty when verified.")
    chord_error: float = Field(
        description="Largest distance between `geometry` and the exact path (map units)."
    )
    smoothing: Literal["curvature", "thesis"] = Field(description="The smoothing mode used.")
    turning_radius: float = Field(description="The turning radius used, in map units.")
    timings_ms: dict[str, float] = Field(
        description="Milliseconds per phase: validation, visibility_graph, search, ... total."
    )
    stats: dict[str, int] = Field(description="Graph size, searches, collision checks.")
    strategy: Literal["lanes", "thesis", "timed"] | None = Field(
        None, description="The strategy used."
    )
    order: Literal["shortest_first", "fewest_crossings"] | None = Field(
        None, description="The planning order used."
    )
    waves: int | None = Field(None, ge=0, description="How many waves were planned.")
    makespan_s: float | None = Field(
        None, ge=0, description="With `motion`: when the last robot arrives (s)."
    )
    makespan_lower_bound_s: float | None = Field(
        None,
        ge=0,
        description=(
            "With `motion`: the longest trip of a robot planned alone on the map (s), "
            "which no schedule can beat."
        ),
    )


class PlanResponse(_Open):
    """A GeoJSON FeatureCollection: one feature per robot, and a summary."""

    type: Literal["FeatureCollection"] = Field(description="Always `FeatureCollection`.")
    features: list[Feature] = Field(description="One per robot, in request order.")
    summary: Summary = Field(description="Counts, the verdict and timings.")


#: Request examples for the OpenAPI document; a test plans each one.
REQUEST_EXAMPLES: dict[str, dict[str, Any]] = {
    "straight": {
        "summary": "Nothing in the way: one straight path",
        "value": {
            "map": {"obstacles": [], "bounds": [0, 0, 1000, 1000]},
            "robots": [{"id": "r1", "source": [10, 120], "destination": [990, 130]}],
        },
    },
    "obstacles": {
        "summary": "Obstacle polygons, one robot round a triangle",
        "value": {
            "map": {
                "obstacles": [[[100, 100], [200, 100], [150, 180]]],
                "bounds": [0, 0, 1000, 1000],
            },
            "robots": [{"id": "r1", "source": [10, 120], "destination": [990, 130]}],
            "turning_radius": 10,
            "max_attempts": 40,
            "smoothing": "curvature",
        },
    },
    "svg": {
        "summary": "An SVG drawing as the map, two robots with a footprint",
        "value": {
            "map": {
                "svg": (
                    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 60">'
                    '<rect id="shelf-1" x="30" y="10" width="40" height="15"/>'
                    '<rect id="shelf-2" x="30" y="35" width="40" height="15"/></svg>'
                ),
                "bounds": [0, 0, 100, 60],
            },
            "robots": [
                {"id": "amr-1", "source": [5, 30], "destination": [95, 30]},
                {"id": "amr-2", "source": [5, 5], "destination": [95, 5]},
            ],
            "turning_radius": 3,
            "robot_radius": 1,
            "clearance": 0.5,
        },
    },
    "geojson": {
        "summary": "A GeoJSON floor, planned in waves",
        "value": {
            "map": {
                "type": "FeatureCollection",
                "bounds": [0, 0, 50, 30],
                "features": [
                    {
                        "type": "Feature",
                        "id": "rack-1",
                        "properties": {},
                        "geometry": {
                            "type": "Polygon",
                            "coordinates": [[[20, 10], [30, 10], [30, 20], [20, 20], [20, 10]]],
                        },
                    }
                ],
            },
            "robots": [
                {"id": "a", "source": [2, 15], "destination": [48, 15]},
                {"id": "b", "source": [25, 2], "destination": [25, 28]},
            ],
            "turning_radius": 2,
            "strategy": "lanes",
            "waves": True,
        },
    },
}


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """Return the models an annotation can hold (through lists, unions, Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _models_in(typing.get_args(annotation)[0])
    if origin in (Union, types.UnionType, list):
        found: list[type[BaseModel]] = []
        for arg in typing.get_args(annotation):
            found += _models_in(arg)
        return found
    return []


def allowed_fields(
    loc: tuple[int | str, ...], root: type[BaseModel] = PlanRequest
) -> list[str] | None:
    """Return the fields allowed next to an unknown field at ``loc``.

    Parameters
    ----------
    loc : tuple
        A pydantic error location ending with the unknown field's name.
    root : type of BaseModel, default PlanRequest

    Returns
    -------
    list of str or None
        The sorted field names of the model that holds ``loc``, or None when that model
        cannot be told from the location.

    Examples
    --------
    >>> allowed_fields(("robots", 0, "sourc"))
    ['destination', 'id', 'source']
    >>> allowed_fields(("map", "svg-map", "unit"))
    ['bounds', 'svg', 'tolerance', 'units']
    """
    tags: dict[str, type[BaseModel]] = {
        "obstacle-map": ObstacleMap,
        "svg-map": SvgMap,
        "geojson-map": GeoJsonMap,
    }
    models: list[type[BaseModel]] = [root]
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        if part in tags:
            models = [tags[part]]
            continue
        nxt: list[type[BaseModel]] = []
        for m in models:
            field = m.model_fields.get(part)
            if field is not None:
                nxt += _models_in(field.annotation)
        models = nxt
    if len(models) != 1:
        return None
    return sorted(models[0].model_fields)


def location(loc: tuple[int | str, ...]) -> str:
    """Turn a pydantic error location into the request notation, e.g. ``robots[3].source``.

    Examples
    --------
    >>> location(("robots", 3, "source", 1))
    'robots[3].source[1]'
    >>> location(("map", "obstacle-map", "obstacles", 0))
    'map.obstacles[0]'
    """
    out = ""
    for part in loc:
        if part in MAP_TAGS:
            continue
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out
