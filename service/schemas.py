"""Request models: constraints and examples for validation and the OpenAPI document."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

__all__ = ["PlanRequest", "location"]

Coordinate = Annotated[float, Field(allow_inf_nan=False)]
Point = Annotated[list[Coordinate], Field(min_length=2, max_length=2, examples=[[10, 120]])]
Bounds = Annotated[
    list[Coordinate], Field(min_length=4, max_length=4, description="[xmin, ymin, xmax, ymax]")
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ObstacleMap(_Strict):
    """Obstacles as polygons (lists of [x, y] vertices)."""

    obstacles: list[Annotated[list[Point], Field(min_length=3)]] = Field(
        default_factory=list, examples=[[[[100, 100], [200, 100], [150, 180]]]]
    )
    bounds: Bounds | None = None


class SvgMap(_Strict):
    """An SVG document (as a string) whose shapes are the obstacles."""

    svg: str = Field(min_length=1)
    bounds: Bounds | None = None
    units: Literal["user", "px", "mm"] = "user"
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None


class GeoJsonMap(BaseModel):
    """A GeoJSON FeatureCollection of Polygon / MultiPolygon features."""

    model_config = ConfigDict(extra="allow")
    type: Literal["FeatureCollection"]
    features: list[dict[str, Any]]
    bounds: Bounds | None = None


def _map_kind(value: Any) -> str:
    if isinstance(value, dict):
        if "svg" in value:
            return "svg-map"
        if value.get("type") == "FeatureCollection":
            return "geojson-map"
    return "obstacle-map"


MAP_TAGS = ("svg-map", "geojson-map", "obstacle-map")


class Robot(_Strict):
    """One robot: a unique id, where it starts, where it must go."""

    id: str = Field(min_length=1, examples=["r1"])
    source: Point
    destination: Point


class PlanRequest(_Strict):
    """The body of ``POST /plan`` (SPEC section 5)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "map": {
                        "obstacles": [[[100, 100], [200, 100], [150, 180]]],
                        "bounds": [0, 0, 1000, 1000],
                    },
                    "robots": [{"id": "r1", "source": [10, 120], "destination": [990, 130]}],
                    "turning_radius": 10,
                    "max_attempts": 40,
                    "smoothing": "curvature",
                }
            ]
        },
    )

    map: Annotated[
        Annotated[ObstacleMap, Tag("obstacle-map")]
        | Annotated[SvgMap, Tag("svg-map")]
        | Annotated[GeoJsonMap, Tag("geojson-map")],
        Discriminator(_map_kind),
    ]
    robots: list[Robot] = Field(min_length=1)
    turning_radius: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    max_attempts: Annotated[int, Field(ge=1, le=10_000)] = 40
    smoothing: Literal["curvature", "thesis"] = "curvature"
    robot_radius: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    clearance: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    strategy: Literal["lanes", "thesis"] = "lanes"
    order: Literal["shortest_first", "fewest_crossings"] | None = None
    waves: bool = False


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
