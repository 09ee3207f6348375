"""GeoJSON maps: a FeatureCollection of Polygon / MultiPolygon features (RFC 7946).

Coordinates are taken as map units (``[x, y]``; a third, altitude, value is ignored), by
the "prior arrangement" RFC 7946 allows: nipath does not reproject.  Polygons with holes
are rejected: split them into simple polygons.
"""

from __future__ import annotations

import math
from typing import Any

from nipath.errors import InputError
from nipath.io.svg_map import MAX_COORDINATE

__all__ = ["load_geojson_map"]


def _name(i: int, feature: Any) -> str:
    fid = feature.get("id") if isinstance(feature, dict) else None
    return f"map.features[{i}]" + (f" (id {fid!r})" if fid is not None else "")


def _coordinate(value: Any) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and math.isfinite(value)
        and abs(value) <= MAX_COORDINATE
    )


def _ring(ring: Any, where: str) -> list[list[Any]]:
    if not isinstance(ring, list):
        raise InputError(where, "a polygon ring must be a list of positions")
    out = []
    for k, pos in enumerate(ring):
        if not isinstance(pos, list) or len(pos) not in (2, 3):
            raise InputError(where, f"position {k} must be [x, y] (or [x, y, z])")
        # Checked here, before any geometry, so that the error names the feature.
        if not (_coordinate(pos[0]) and _coordinate(pos[1])):
            raise InputError(
                where,
                f"position {k} must hold finite numbers within +-{MAX_COORDINATE:g}, "
                f"got {str(pos[:2])[:80]}",
            )
        out.append(list(pos[:2]))
    return out


def _check_size(
    obstacles: int, vertices: int, max_obstacles: int | None, max_vertices: int | None
) -> None:
    if max_obstacles is not None and obstacles > max_obstacles:
        raise InputError("map", f"has more than {max_obstacles} obstacles, the limit")
    if max_vertices is not None and vertices > max_vertices:
        raise InputError("map", f"has more than {max_vertices} vertices, the limit")


#: Members a FeatureCollection map may have (``bbox``, ``name`` and ``crs`` as GIS tools
#: write them; ``crs`` is not read: coordinates are map units).
_COLLECTION_KEYS = frozenset({"type", "features", "bounds", "bbox", "name", "crs"})


def load_geojson_map(
    collection: dict[str, Any],
    *,
    max_obstacles: int | None = None,
    max_vertices: int | None = None,
) -> tuple[list[list[list[Any]]], list[str], list[float] | None]:
    """Read the obstacles of a GeoJSON FeatureCollection.

    Parameters
    ----------
    collection : dict
        ``{"type": "FeatureCollection", "features": [...]}``; an optional foreign
        member ``bounds`` gives the workspace bounds.
    max_obstacles, max_vertices : int, optional
        Stop with an error as soon as the map has more obstacles or vertices than this
        (before the rest of the collection is read).

    Returns
    -------
    obstacles : list of polygons
    names : list of str
        ``map.features[i] (id ...)`` for each obstacle (a MultiPolygon gives several).
    bounds : list of float or None

    Raises
    ------
    InputError
        For a feature that is not a Polygon / MultiPolygon, a polygon with holes, or bad
        coordinates (not finite, or beyond ``MAX_COORDINATE``); the message names the
        feature and its id.  For a map over ``max_obstacles`` / ``max_vertices``.

    Examples
    --------
    >>> fc = {"type": "FeatureCollection", "features": [{"type": "Feature", "id": "rack",
    ...       "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]},
    ...       "properties": {}}]}
    >>> obstacles, names, _ = load_geojson_map(fc)
    >>> names
    ["map.features[0] (id 'rack')"]
    """
    # RFC 7946 allows foreign members; the ones that would mean a different map (or a
    # typo for ``bounds``) are refused rather than ignored, since a rack given there
    # would be driven through.
    other = sorted(set(collection) - _COLLECTION_KEYS)
    if other:
        raise InputError(
            f"map.{other[0]}",
            "unknown member of the FeatureCollection; allowed: "
            + ", ".join(sorted(_COLLECTION_KEYS)),
        )
    features = collection.get("features")
    if not isinstance(features, list):
        raise InputError("map.features", "must be a list of GeoJSON features")
    obstacles: list[list[list[Any]]] = []
    names: list[str] = []
    vertices = 0
    for i, feature in enumerate(features):
        where = _name(i, feature)
        if not isinstance(feature, dict) or feature.get("type") != "Feature":
            raise InputError(where, "must be a GeoJSON Feature")
        geom = feature.get("geometry")
        if not isinstance(geom, dict):
            raise InputError(where, "has no geometry")
        kind = geom.get("type")
        coords = geom.get("coordinates")
        polygons: list[Any] | None
        if kind == "Polygon":
            polygons = [coords] if isinstance(coords, list) else None
        elif kind == "MultiPolygon":
            polygons = coords if isinstance(coords, list) else None
        else:
            raise InputError(
                where,
                f"has a {kind} geometry; only Polygon and MultiPolygon features are obstacles",
            )
        if not isinstance(polygons, list):
            raise InputError(where, "has malformed coordinates")
        for k, poly in enumerate(polygons):
            if not isinstance(poly, list) or not poly:
                raise InputError(where, "has a polygon without rings")
            if len(poly) > 1:
                raise InputError(
                    where,
                    "has a polygon with holes, which nipath does not "
                    "support: split it into simple polygons",
                )
            # Counted before each ring is read, so a huge map stops at its first excess.
            vertices += len(poly[0]) if isinstance(poly[0], list) else 0
            _check_size(len(obstacles) + 1, vertices, max_obstacles, max_vertices)
            obstacles.append(_ring(poly[0], where))
            names.append(where if len(polygons) == 1 else f"{where} polygon {k}")
    bounds = collection.get("bounds")
    return obstacles, names, bounds if isinstance(bounds, list) else None
