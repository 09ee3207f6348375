"""SVG maps, as Inkscape and other editors write them.

Geometry comes from svgelements (transforms, units, shapes to paths); the XML is first
parsed with defusedxml, with DTDs forbidden, so entity bombs and external entities are
refused before any expansion or fetch.

Rules:

* Obstacles are ``<polygon>``, closed ``<polyline>``, ``<rect>``, ``<circle>``,
  ``<ellipse>`` and the closed subpaths of ``<path>`` (absolute and relative commands).
  ``<defs>`` content, ``display:none`` elements, text and metadata (e.g. Inkscape's
  ``namedview``) are skipped.  ``<line>``, open polylines and open subpaths are errors.
* Units: ``"user"`` (default) gives SVG user units, the coordinates as drawn with every
  group and element transform applied, the root ``viewBox`` / ``width`` / ``height``
  ignored.  ``"px"`` maps through the root viewport to CSS pixels (96 per inch) and
  ``"mm"`` to millimetres.
* Curves (arcs, circles, ellipses, Bezier segments) are flattened to within
  ``tolerance`` (default 1/1000 of the document's extent) and the polygon is then grown
  by that tolerance, so that it contains the true shape: nipath never plans through a
  sliver of a curved obstacle.
"""

from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import shapely
from defusedxml import DefusedXmlException
from defusedxml import ElementTree as SafeET
from shapely.geometry import Polygon
from svgelements import (
    SVG,
    Arc,
    Close,
    CubicBezier,
    Line,
    Move,
    Path,
    QuadraticBezier,
    Shape,
    SimpleLine,
    SVGImage,
)

from nipath._types import FloatArray
from nipath.errors import InputError

__all__ = ["MAX_SVG_BYTES", "MAX_SVG_DEPTH", "load_svg_map"]

#: Largest SVG document accepted (bytes of UTF-8).
MAX_SVG_BYTES = 8 * 1024 * 1024
#: Deepest element nesting accepted.
MAX_SVG_DEPTH = 64
#: Most points a flattened curve may have.
_MAX_CURVE_POINTS = 4096
_UNITS = {"user": None, "px": 96.0, "mm": 25.4}
_WHERE = "map.svg"


def _label(element: Any) -> str:
    tag = type(element).__name__.lower()
    tag = {"simpleline": "line"}.get(tag, tag)
    eid = getattr(element, "id", None)
    return f"<{tag} id={eid!r}>" if eid else f"<{tag}> (no id)"


def _parse_xml(text: str) -> ET.Element:
    try:
        root = SafeET.fromstring(text.encode("utf-8"), forbid_dtd=True)
    except DefusedXmlException as err:
        raise InputError(
            _WHERE,
            f"refused: {type(err).__name__} (SVG maps may not have a "
            "DOCTYPE, entities or external references)",
        ) from err
    except ET.ParseError as err:
        raise InputError(_WHERE, f"is not well-formed XML: {err}") from err
    if not root.tag.endswith("svg"):
        raise InputError(_WHERE, f"the root element is <{root.tag}>, not <svg>")
    stack = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_SVG_DEPTH:
            raise InputError(_WHERE, f"nests elements deeper than {MAX_SVG_DEPTH} levels")
        stack.extend((child, depth + 1) for child in node)
    return root  # type: ignore[no-any-return]


def _flatten(seg: Any, tol: float) -> FloatArray:
    """Points along a curved segment (excluding its start), within ``tol`` of it."""
    n = 8
    while True:
        t = np.linspace(0.0, 1.0, n + 1)
        pts = np.array(seg.npoint(t), dtype=float)
        mid = np.array(seg.npoint((t[:-1] + t[1:]) / 2), dtype=float)
        chord_mid = (pts[:-1] + pts[1:]) / 2
        if n >= _MAX_CURVE_POINTS or float(np.max(np.hypot(*(mid - chord_mid).T))) <= tol / 4:
            return pts[1:]
        n *= 2


def _rings(element: Any, tol: float) -> list[tuple[FloatArray, bool]]:
    """Return the closed rings of a shape, each with whether it had curves."""
    path = abs(Path(element))
    rings: list[tuple[FloatArray, bool]] = []
    current: list[Any] = []
    curved = False
    closed = False

    def finish() -> None:
        nonlocal current, curved, closed
        if current:
            pts = np.array(current, dtype=float)
            if not closed and math.dist(pts[0], pts[-1]) > tol * 1e-3:
                raise InputError(
                    _WHERE,
                    f"{_label(element)} has an open subpath (starting at "
                    f"{pts[0].round(6).tolist()}): obstacles must be closed",
                )
            rings.append((pts, curved))
        current, curved, closed = [], False, False

    for seg in path:
        if isinstance(seg, Move):
            finish()
            current = [(seg.end.x, seg.end.y)]
        elif isinstance(seg, Close):
            closed = True
            finish()
        elif isinstance(seg, Line):
            if not current:
                current = [(seg.start.x, seg.start.y)]
            current.append((seg.end.x, seg.end.y))
        elif isinstance(seg, CubicBezier | QuadraticBezier | Arc):
            if not current:
                current = [(seg.start.x, seg.start.y)]
            current.extend(map(tuple, _flatten(seg, tol)))
            curved = True
    finish()
    return rings


def _extent(svg: Any) -> float:
    try:
        box = svg.bbox()
    except (AttributeError, ValueError, TypeError):
        box = None
    if not box:
        return 1.0
    return max(float(box[2] - box[0]), float(box[3] - box[1]), 1e-9)


def load_svg_map(
    text: str, *, units: str = "user", tolerance: float | None = None
) -> tuple[list[list[list[float]]], list[str], list[float] | None]:
    """Read the obstacles of an SVG document.

    Parameters
    ----------
    text : str
        The document.
    units : {"user", "px", "mm"}, default "user"
        See the module docstring.
    tolerance : float, optional
        Largest distance between a curve and its polygon, in map units.

    Returns
    -------
    obstacles : list of polygons
    names : list of str
        ``map.svg <rect id='shelf-1'>`` per obstacle.
    bounds : None
        SVG maps carry no bounds; give ``map.bounds`` in the request if needed.

    Raises
    ------
    InputError
        For a document that is too large, not well-formed, hostile (DTD, entities),
        has no obstacle, or has an open or degenerate shape (named by tag and id).

    Examples
    --------
    >>> doc = ('<svg xmlns="http://www.w3.org/2000/svg" width="20mm" viewBox="0 0 20 20">'
    ...        '<g transform="translate(5,0)"><rect id="a" width="2" height="3"/></g></svg>')
    >>> obstacles, names, _ = load_svg_map(doc)
    >>> obstacles, names
    ([[[5.0, 0.0], [7.0, 0.0], [7.0, 3.0], [5.0, 3.0]]], ["map.svg <rect id='a'>"])
    """
    if not isinstance(text, str):
        raise InputError(_WHERE, "must be the SVG document as a string")
    if len(text) > MAX_SVG_BYTES or len(text.encode("utf-8")) > MAX_SVG_BYTES:
        raise InputError(_WHERE, f"is larger than {MAX_SVG_BYTES // (1024 * 1024)} MiB")
    if units not in _UNITS:
        raise InputError("map.units", f"must be one of {', '.join(map(repr, _UNITS))}")
    if tolerance is not None and not (
        isinstance(tolerance, int | float)
        and not isinstance(tolerance, bool)
        and tolerance > 0
        and math.isfinite(tolerance)
    ):
        raise InputError("map.tolerance", "must be a number > 0")
    root = _parse_xml(text)
    ppi = _UNITS[units]
    if ppi is None:
        for attr in ("width", "height", "viewBox"):
            root.attrib.pop(attr, None)
        ppi = 96.0
    data = ET.tostring(root)
    try:
        svg = SVG.parse(io.BytesIO(data), reify=True, ppi=ppi)
    except Exception as err:  # svgelements raises many kinds on malformed input
        raise InputError(_WHERE, f"cannot be read: {type(err).__name__}: {err}") from err
    tol = float(tolerance) if tolerance is not None else 1e-3 * _extent(svg)
    obstacles: list[list[list[float]]] = []
    names: list[str] = []
    for element in svg.elements():
        if isinstance(element, SVGImage):
            raise InputError(
                _WHERE, f"{_label(element)}: images are not obstacles; draw shapes instead"
            )
        if not isinstance(element, Shape):
            continue
        if isinstance(element, SimpleLine):
            raise InputError(_WHERE, f"{_label(element)} is a line, not a closed shape")
        rings = _rings(element, tol)
        for k, (ring, curved) in enumerate(rings):
            name = f"{_WHERE} {_label(element)}" + (f" subpath {k}" if len(rings) > 1 else "")
            if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
                ring = ring[:-1]
            if len(np.unique(ring, axis=0)) < 3:
                raise InputError(name, "is degenerate: fewer than 3 distinct points")
            if curved:
                grown = Polygon(ring).buffer(tol, join_style="mitre")
                if grown.geom_type != "Polygon" or grown.is_empty:
                    raise InputError(name, "is degenerate after flattening its curves")
                ring = np.asarray(shapely.get_exterior_ring(grown).coords)[:-1]
            obstacles.append(ring.tolist())
            names.append(name)
    if not obstacles:
        raise InputError(
            _WHERE,
            "has no usable obstacle (polygon, rect, circle, ellipse, "
            "closed polyline or closed path)",
        )
    return obstacles, names, None
