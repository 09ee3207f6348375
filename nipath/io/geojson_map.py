"""GeoJSON maps: a FeatureCollection of Polygon / MultiPolygon features (RFC 7946).

Coordinates are taken as map units (``[x, y]``; a third, altitude, value is ignored), by
the "prior arrangement" RFC 7946 allows: nipath does not reproject.  Polygons with holes
are rejected: split them into simple polygons.
"""

from __future__ import annotations

from typing import Any

from nipath.errors import InputError

__all__ = ["load_geojson_map"]


def _name(i: int, feature: Any) -> str:
    fid = feature.get("id") if isinstance(feature, dict) else None
    return f"map.features[{i}]" + (f" (id {fid!r})" if fid is not None else "")


def _ring(ring: Any, where: str) -> list[list[Any]]:
    if not isinstance(ring, list):
        raise InputError(where, "a polygon ring must be a list of positions")
    out = []
    for k, pos in enumerate(ring):
        if not isinstance(pos, list) or len(pos) not in (2, 3):
            raise InputError(where, f"position {k} must be [x, y] (or [x, y, z])")
        out.append(list(pos[:2]))
    return out


def load_geojson_map(
    collection: dict[str, Any],
) -> tuple[list[list[list[Any]]], list[str], list[float] | None]:
    """Read the obstacles of a GeoJSON FeatureCollection.

    Parameters
    ----------
    collection : dict
        ``{"type": "FeatureCollection", "features": [...]}``; an optional foreign
        member ``bounds`` gives the workspace bounds.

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
        coordinates; the message names the feature and its id.

    Examples
    --------
    >>> fc = {"type": "FeatureCollection", "features": [{"type": "Feature", "id": "rack",
    ...       "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]},
    ...       "properties": {}}]}
    >>> obstacles, names, _ = load_geojson_map(fc)
    >>> names
    ["map.features[0] (id 'rack')"]
    """
    features = collection.get("features")
    if not isinstance(features, list):
        raise InputError("map.features", "must be a list of GeoJSON features")
    obstacles: list[list[list[Any]]] = []
    names: list[str] = []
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
            obstacles.append(_ring(poly[0], where))
            names.append(where if len(polygons) == 1 else f"{where} polygon {k}")
    bounds = collection.get("bounds")
    return obstacles, names, bounds if isinstance(bounds, list) else None
