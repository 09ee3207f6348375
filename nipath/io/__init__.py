"""Map formats in: obstacle lists, GeoJSON FeatureCollections and SVG documents.

``load_problem(request)`` is what every entry point that takes a request body uses: it
turns the map into plain obstacle polygons (remembering a name for each, so errors can
say ``map.svg <rect id='shelf-3'>`` instead of an index) and validates the rest with
:func:`nipath.make_problem`.
"""

from __future__ import annotations

from typing import Any

from nipath.errors import InputError
from nipath.io.geojson_map import load_geojson_map
from nipath.io.svg_map import MAX_SVG_BYTES, load_svg_map
from nipath.problem import Problem, make_problem

__all__ = ["MAX_SVG_BYTES", "load_geojson_map", "load_problem", "load_svg_map", "resolve_map"]


def resolve_map(
    request: dict[str, Any],
    *,
    max_obstacles: int | None = None,
    max_vertices: int | None = None,
) -> tuple[dict[str, Any], list[str] | None]:
    """Return the request with its map as ``{"obstacles", "bounds"}``, and obstacle names.

    Parameters
    ----------
    request : dict
        A request body whose ``map`` is an obstacle map, a GeoJSON FeatureCollection or
        ``{"svg": "<svg ...>"}``.
    max_obstacles, max_vertices : int, optional
        Size limits of SVG and GeoJSON maps, checked while they are read.

    Returns
    -------
    request : dict
        A shallow copy with the map converted (the same object for an obstacle map).
    names : list of str or None
        Where each obstacle came from, or None for an obstacle map.

    Raises
    ------
    InputError
        If the map cannot be read.
    """
    if not isinstance(request, dict):
        return request, None
    map_ = request.get("map")
    if not isinstance(map_, dict):
        return request, None
    if "svg" in map_:
        extra = sorted(set(map_) - {"svg", "bounds", "units", "tolerance"})
        if extra:
            raise InputError(
                f"map.{extra[0]}", "unknown field; allowed: bounds, svg, tolerance, units"
            )
        obstacles, names, bounds = load_svg_map(
            map_["svg"],
            units=map_.get("units", "user"),
            tolerance=map_.get("tolerance"),
            max_obstacles=max_obstacles,
            max_vertices=max_vertices,
        )
    elif map_.get("type") == "FeatureCollection":
        obstacles, names, bounds = load_geojson_map(
            map_, max_obstacles=max_obstacles, max_vertices=max_vertices
        )
    else:
        return request, None
    new_map: dict[str, Any] = {"obstacles": obstacles}
    if map_.get("bounds") is not None:
        new_map["bounds"] = map_["bounds"]
    elif bounds is not None:
        new_map["bounds"] = bounds
    return {**request, "map": new_map}, names


def load_problem(
    request: dict[str, Any],
    *,
    max_obstacles: int | None = None,
    max_vertices: int | None = None,
) -> Problem:
    """Validate a request body with any map format and return its problem.

    Parameters
    ----------
    request : dict
    max_obstacles, max_vertices : int, optional
        Size limits of SVG and GeoJSON maps, checked while they are read, before any
        merging or validation of the polygons.

    Returns
    -------
    Problem

    Raises
    ------
    InputError

    Examples
    --------
    >>> svg = '<svg xmlns="http://www.w3.org/2000/svg"><rect id="a" width="2" height="2"/></svg>'
    >>> p = load_problem({"map": {"svg": svg},
    ...                   "robots": [{"id": "r", "source": [-1, 1], "destination": [3, 1]}]})
    >>> p.obstacles[0].tolist()
    [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
    """
    resolved, names = resolve_map(request, max_obstacles=max_obstacles, max_vertices=max_vertices)
    return make_problem(resolved, obstacle_names=names)
