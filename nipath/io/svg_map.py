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
* ``<symbol>``, ``<mask>``, ``<marker>``, ``<clipPath>`` and ``<pattern>`` contents are
  not drawn where they stand, only where a ``<use>`` instantiates them.  A nested
  ``<svg>`` maps its ``viewBox`` into its ``x`` / ``y`` / ``width`` / ``height``.
* Work is bounded before any geometry is built: the document as ``<use>`` expands it
  may have at most :data:`MAX_SVG_ELEMENTS` elements, :data:`MAX_SVG_USES` ``<use>``
  instances and :data:`MAX_SVG_PATH_VALUES` numbers in ``d`` / ``points``; flattened
  curves at most :data:`MAX_SVG_POINTS` points in all.  Coordinates beyond
  :data:`MAX_COORDINATE` (or not finite) are refused as soon as they are computed.
  Every failure names the element, as an :class:`~nipath.errors.InputError`.
"""

from __future__ import annotations

import copy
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
    Matrix,
    Move,
    Path,
    QuadraticBezier,
    Shape,
    SimpleLine,
    SVGImage,
)

from nipath._types import FloatArray
from nipath.errors import InputError
from nipath.io.svg_text import NUMBER as _NUMBER
from nipath.io.svg_text import canonical_document, count_numbers, path_segments, split_length

__all__ = [
    "MAX_COORDINATE",
    "MAX_SVG_BYTES",
    "MAX_SVG_DEPTH",
    "MAX_SVG_ELEMENTS",
    "MAX_SVG_PATH_VALUES",
    "MAX_SVG_POINTS",
    "MAX_SVG_USES",
    "load_svg_map",
]

#: Largest SVG document accepted (bytes of UTF-8).
MAX_SVG_BYTES = 8 * 1024 * 1024
#: Deepest element nesting accepted, counted through ``<use>`` references.
MAX_SVG_DEPTH = 64
#: Most elements of the document once every ``<use>`` is expanded.
MAX_SVG_ELEMENTS = 50_000
#: Most ``<use>`` instances once nested ones are expanded.
MAX_SVG_USES = 10_000
#: Most numbers in ``d`` and ``points`` attributes once ``<use>`` is expanded.
MAX_SVG_PATH_VALUES = 2_000_000
#: Most points all obstacles may have after curves are flattened.
MAX_SVG_POINTS = 1_000_000
#: Largest absolute coordinate: float geometry loses every digit past ~1e15.
MAX_COORDINATE = 1e15
#: Most points a flattened curve may have.
_MAX_CURVE_POINTS = 4096
_UNITS = {"user": None, "px": 96.0, "mm": 25.4}
_WHERE = "map.svg"
_SVG_NS = "http://www.w3.org/2000/svg"
_XLINK_HREF = "{http://www.w3.org/1999/xlink}href"
# Containers whose children are templates, never drawn in place (SVG 1.1, 2).
_TEMPLATES = {"symbol", "mask", "marker", "clipPath", "pattern"}


def _label(element: Any) -> str:
    tag = type(element).__name__.lower()
    tag = {"simpleline": "line"}.get(tag, tag)
    eid = getattr(element, "id", None)
    return f"<{tag} id={eid!r}>" if eid else f"<{tag}> (no id)"


def _local(tag: Any) -> str:
    """Return the local name of an SVG element, or "" for another namespace."""
    if not isinstance(tag, str):  # comments and processing instructions
        return ""
    ns, _, name = tag[1:].partition("}") if tag.startswith("{") else (_SVG_NS, "", tag)
    return name if ns == _SVG_NS else ""


def _node_label(node: ET.Element) -> str:
    eid = node.get("id")
    tag = _local(node.tag) or str(node.tag)
    return f"<{tag} id={eid!r}>" if eid else f"<{tag}> (no id)"


def _check_transforms(root: ET.Element) -> None:
    """Refuse a ``transform`` svgelements cannot read, naming its element.

    Parsed on its own first: inside the whole document the same failure (``rotate(abc)``,
    ``matrix`` with five numbers) surfaced as a bare ``IndexError`` of the parser.
    Unknown functions and empty argument lists are ignored, as browsers do.
    """
    for node in root.iter():
        value = node.get("transform")
        if value is None:
            continue
        try:
            Matrix(value)
        except Exception as err:  # svgelements raises IndexError, ValueError, ...
            raise InputError(
                f"{_WHERE} {_node_label(node)}",
                f"has a transform that cannot be read: {value!r} ({type(err).__name__})",
            ) from err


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
    if _local(root.tag) != "svg":
        raise InputError(
            _WHERE, f"the root element is <{root.tag}>, not <svg> (of the SVG namespace)"
        )
    stack = [(root, 1)]
    count = 0
    while stack:
        node, depth = stack.pop()
        count += 1
        if depth > MAX_SVG_DEPTH:
            raise InputError(_WHERE, f"nests elements deeper than {MAX_SVG_DEPTH} levels")
        stack.extend((child, depth + 1) for child in node)
    if count > MAX_SVG_ELEMENTS:  # before any attribute is read (<use> only adds more)
        raise InputError(_WHERE, f"has more than {MAX_SVG_ELEMENTS} elements; simplify the drawing")
    return root  # type: ignore[no-any-return]


def _hoist_templates(root: ET.Element) -> None:
    """Move template containers into a ``<defs>``, where nothing is drawn in place.

    ``<use>`` still finds them by id; moving them out of their group is right, since an
    instance takes the transform of its ``<use>``, not of the template's ancestors.
    """
    found: list[tuple[ET.Element, ET.Element]] = []
    stack = [root]
    while stack:
        node = stack.pop()
        for child in node:
            name = _local(child.tag)
            if name in _TEMPLATES:
                found.append((node, child))
            elif name != "defs":
                stack.append(child)
    if found:
        defs = ET.SubElement(root, f"{{{_SVG_NS}}}defs")
        for parent, child in found:
            parent.remove(child)
            defs.append(child)


def _href(node: ET.Element) -> str | None:
    ref = node.get("href") or node.get(_XLINK_HREF)
    return ref[1:] if ref and ref.startswith("#") else None


def _check_expansion(root: ET.Element) -> None:
    """Refuse a document whose ``<use>`` expansion is too large, before expanding it.

    The cost of an element is counted once and reused for every ``<use>`` of it, so the
    check is linear in the document even when the expansion is exponential.
    """
    ids = {n.get("id"): n for n in root.iter() if n.get("id")}
    cost: dict[int, tuple[int, int, int, int]] = {}  # elements, uses, values, depth
    active: set[int] = set()

    def measure(node: ET.Element, depth: int) -> tuple[int, int, int, int]:
        key = id(node)
        if key in cost:
            return cost[key]
        if key in active:
            raise InputError(_WHERE, f"{_node_label(node)} refers to itself through <use>")
        if depth > MAX_SVG_DEPTH:
            raise InputError(
                _WHERE, f"nests elements deeper than {MAX_SVG_DEPTH} levels once <use> is expanded"
            )
        active.add(key)
        elements, uses, values, height = 1, 0, 0, 1
        values += count_numbers(node.get("d", "")) + count_numbers(node.get("points", ""))
        children = list(node)
        target = ids.get(_href(node)) if _local(node.tag) == "use" else None
        if target is not None:
            children.append(target)
            uses += 1
        for child in children:
            e, u, v, h = measure(child, depth + 1)
            elements, uses, values, height = elements + e, uses + u, values + v, max(height, h + 1)
        active.discard(key)
        if depth + height - 1 > MAX_SVG_DEPTH:
            raise InputError(
                _WHERE, f"nests elements deeper than {MAX_SVG_DEPTH} levels once <use> is expanded"
            )
        for total, cap, what in (
            (elements, MAX_SVG_ELEMENTS, "elements"),
            (uses, MAX_SVG_USES, "<use> instances"),
            (values, MAX_SVG_PATH_VALUES, "numbers in d and points attributes"),
        ):
            if total > cap:
                raise InputError(
                    _WHERE,
                    f"{_node_label(node)} expands to more than {cap} {what} "
                    "(through <use>); draw the shapes directly or simplify the drawing",
                )
        cost[key] = (elements, uses, values, height)
        return cost[key]

    measure(root, 1)


def _hidden(node: ET.Element) -> bool:
    style = (node.get("style") or "").replace(" ", "").lower()
    return (node.get("display") or "").strip().lower() == "none" or "display:none" in style


def _drawn_minimum(root: ET.Element) -> tuple[int, int]:
    """Return at least how many obstacles and vertices the drawing makes, from its text.

    Counted through ``<use>`` (each element once, its count reused), outside ``<defs>``
    and hidden elements: a map over a caller's size limits is refused before
    svgelements builds anything (which costs tens of microseconds a segment).
    """
    ids = {n.get("id"): n for n in root.iter() if n.get("id")}
    memo: dict[int, tuple[int, int]] = {}

    def count(node: ET.Element, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in memo:
            return memo[key]
        name = _local(node.tag)
        shapes = vertices = 0
        if name in ("defs", *_TEMPLATES) or _hidden(node) or depth > MAX_SVG_DEPTH:
            memo[key] = (0, 0)
            return memo[key]
        if name in ("rect", "circle", "ellipse"):
            shapes, vertices = 1, 4
        elif name in ("polygon", "polyline"):
            pairs = count_numbers(node.get("points", "")) // 2
            shapes, vertices = int(pairs >= 3), pairs
        elif name == "path":
            segments = path_segments(node.get("d", "")) or 0
            shapes, vertices = int(segments > 0), segments
        children = list(node)
        target = ids.get(_href(node)) if name == "use" else None
        if target is not None:
            children.append(target)
        for child in children:
            s, v = count(child, depth + 1)
            shapes, vertices = shapes + s, vertices + v
        memo[key] = (shapes, vertices)
        return memo[key]

    return count(root, 1)


# CSS px per unit of an SVG length (96 px per inch).
_PX = {"": 1.0, "px": 1.0, "in": 96.0, "cm": 96 / 2.54, "mm": 96 / 25.4, "pt": 96 / 72, "pc": 16.0}


def _length(node: ET.Element, attr: str, default: str, reference: float | None) -> float:
    """Return a viewport length in the parent's user units (``%`` of ``reference``)."""
    text = node.get(attr, default)
    match = split_length(text)
    value, unit = match if match else (0.0, None)
    if match is None or (unit != "%" and unit not in _PX):
        shown = repr(text) if len(text) <= 40 else f"{text[:40]!r}... ({len(text)} characters)"
        raise InputError(_WHERE, f"{_node_label(node)} has {attr}={shown}: not a length")
    if unit == "%":
        if reference is None:
            raise InputError(
                _WHERE,
                f"{_node_label(node)} has {attr}={text!r} but the document gives no size "
                "to take it from: give the root a viewBox",
            )
        return value / 100 * reference
    return value * _PX[unit]


def _view_box(node: ET.Element) -> tuple[float, float, float, float] | None:
    numbers = [float(v) for v in _NUMBER.findall(node.get("viewBox", ""))]
    if len(numbers) != 4:
        return None
    if not (numbers[2] > 0 and numbers[3] > 0 and all(map(math.isfinite, numbers))):
        raise InputError(_WHERE, f"{_node_label(node)} has a viewBox without a positive size")
    return numbers[0], numbers[1], numbers[2], numbers[3]


def _viewport_size(node: ET.Element) -> tuple[float | None, float | None]:
    """Return the user-space size a child viewport's percentages refer to."""
    box = _view_box(node)
    if box is not None:
        return box[2], box[3]
    sizes = []
    for attr in ("width", "height"):
        match = split_length(node.get(attr, ""))
        sizes.append(match[0] * _PX[match[1]] if match and match[1] in _PX else None)
    return sizes[0], sizes[1]


def _viewport_matrix(
    node: ET.Element, box: tuple[float, float, float, float] | None, w: float, h: float
) -> str:
    """Return the transform mapping ``box`` (a viewBox) into a ``w`` x ``h`` viewport."""
    if box is None or not (w > 0 and h > 0):
        return ""
    sx, sy = w / box[2], h / box[3]
    align, *rule = (node.get("preserveAspectRatio") or "xMidYMid meet").split()
    tx = ty = 0.0
    if align != "none":
        sx = sy = max(sx, sy) if rule == ["slice"] else min(sx, sy)
        fx = {"xMin": 0.0, "xMid": 0.5, "xMax": 1.0}.get(align[:4], 0.5)
        fy = {"YMin": 0.0, "YMid": 0.5, "YMax": 1.0}.get(align[4:], 0.5)
        tx, ty = fx * (w - sx * box[2]), fy * (h - sy * box[3])
    return f" translate({tx!r},{ty!r}) scale({sx!r},{sy!r}) translate({-box[0]!r},{-box[1]!r})"


def _as_group(node: ET.Element, matrix: str, drop: tuple[str, ...]) -> None:
    own = node.get("transform")
    for attr in (*drop, "transform"):
        node.attrib.pop(attr, None)
    node.tag = f"{{{_SVG_NS}}}g"
    node.set("transform", f"{own} {matrix}" if own else matrix)


def _nested_viewports(root: ET.Element) -> None:
    """Apply the viewports of nested ``<svg>`` and of ``<use>`` of a ``<symbol viewBox>``.

    svgelements misplaces a nested viewport whose size is in percent (a rect at 110
    lands at 1100) and ignores the size a ``<use>`` gives a symbol, so nipath applies
    SVG's rules itself: translate to ``x, y``, map the ``viewBox`` into ``width`` x
    ``height`` by ``preserveAspectRatio`` (default ``xMidYMid meet``), percentages
    of the parent viewport.  A nested ``<svg>`` becomes a ``<g>``; such a ``<use>``
    becomes a ``<g>`` holding a copy of the symbol's children (after
    :func:`_check_expansion`, so the copies are bounded).
    """
    ids = {n.get("id"): n for n in root.iter() if n.get("id")}
    try:
        size = _viewport_size(root)
    except InputError:  # a root viewBox without a size: as before, only percentages fail
        size = (None, None)
    stack = [(root, size)]
    while stack:
        parent, (pw, ph) = stack.pop()
        for i, node in enumerate(list(parent)):
            name = _local(node.tag)
            target = ids.get(_href(node)) if name == "use" else None
            symbol = target is not None and _local(target.tag) == "symbol"
            box = _view_box(target) if target is not None and symbol else None
            if name == "svg":
                stack.append((node, _svg_as_group(node, pw, ph)))
            elif target is not None and box is not None:
                group = _symbol_instance(node, target, box, pw, ph)
                parent[i] = group
                stack.append((group, (box[2], box[3])))
            else:
                stack.append((node, (pw, ph)))


def _svg_as_group(node: ET.Element, pw: float | None, ph: float | None) -> tuple[float, float]:
    """Turn a nested ``<svg>`` into a ``<g>``; return the size its percentages refer to."""
    x, y = _length(node, "x", "0", pw), _length(node, "y", "0", ph)
    w, h = _length(node, "width", "100%", pw), _length(node, "height", "100%", ph)
    box = _view_box(node)
    matrix = f"translate({x!r},{y!r})" + _viewport_matrix(node, box, w, h)
    _as_group(node, matrix, ("x", "y", "width", "height", "viewBox", "preserveAspectRatio"))
    return (box[2], box[3]) if box is not None else (w, h)


def _symbol_instance(
    use: ET.Element,
    symbol: ET.Element,
    box: tuple[float, float, float, float],
    pw: float | None,
    ph: float | None,
) -> ET.Element:
    """Return a ``<g>`` drawing ``symbol`` where and as large as ``use`` says."""
    x, y = _length(use, "x", "0", pw), _length(use, "y", "0", ph)
    w, h = _length(use, "width", "100%", pw), _length(use, "height", "100%", ph)
    matrix = f"translate({x!r},{y!r})" + _viewport_matrix(symbol, box, w, h)
    group = ET.Element(f"{{{_SVG_NS}}}g", dict(use.attrib))
    group.extend(copy.deepcopy(child) for child in symbol)
    _as_group(group, matrix, ("x", "y", "width", "height", "href", _XLINK_HREF))
    return group


def _user_viewport(root: ET.Element) -> None:
    """Make the root viewport map 1:1 onto user units, so nested viewports still work.

    The root's ``viewBox`` size becomes its ``width`` / ``height`` (what a nested
    ``<svg width="50%">`` is relative to), and the ``viewBox`` itself goes: user units
    are the coordinates as drawn.
    """
    box = root.attrib.pop("viewBox", None)
    numbers = _NUMBER.findall(box or "")
    if len(numbers) == 4 and float(numbers[2]) > 0 and float(numbers[3]) > 0:
        root.set("width", numbers[2])
        root.set("height", numbers[3])
    # Without a viewBox one user unit is one px whatever the width says: keep it.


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
    """Return the closed rings of a shape, each with whether it had curves.

    Curves are flattened in the element's own coordinates, within ``tol`` over the
    transform's largest stretch, and the points mapped by the transform afterwards: an
    affine map takes the polygon of a curve to the polygon of its image within ``tol``.
    (Reified first, svgelements' arcs under a skew or a non-uniform scale after a
    rotation lost up to 16 % of the drawn shape: stress run 2.)
    """
    path = Path(element)
    m = path.transform
    lin = np.array([[m.a, m.c], [m.b, m.d]], dtype=float)
    off = np.array([m.e, m.f], dtype=float)
    stretch = float(np.linalg.norm(lin, 2))
    local_tol = tol / stretch if stretch > 0 and math.isfinite(stretch) else tol
    rings: list[tuple[FloatArray, bool]] = []
    current: list[Any] = []
    curved = False
    closed = False

    def finish() -> None:
        nonlocal current, curved, closed
        if current:
            pts = np.array(current, dtype=float) @ lin.T + off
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
            current.extend(map(tuple, _flatten(seg, local_tol)))
            curved = True
    finish()
    return rings


def _shapes(elements: list[Any]) -> list[tuple[Any, str, tuple[float, ...]]]:
    """Return the obstacle elements, each with its name and checked bounding box.

    The boxes are checked before anything is flattened, so that a circle of radius
    1e300 is refused by name instead of making a tolerance no geometry survives.
    """
    out = []
    for element in elements:
        if isinstance(element, SVGImage):
            raise InputError(
                _WHERE, f"{_label(element)}: images are not obstacles; draw shapes instead"
            )
        if not isinstance(element, Shape):
            continue
        if isinstance(element, SimpleLine):
            raise InputError(_WHERE, f"{_label(element)} is a line, not a closed shape")
        name = f"{_WHERE} {_label(element)}"
        try:
            box = element.bbox()
        except Exception as err:  # svgelements on hostile numbers: overflow, zero division
            raise InputError(name, f"cannot be measured: {type(err).__name__}: {err}") from err
        if box is None:  # nothing drawn (an empty path): as before, not an obstacle
            continue
        _check_points(np.array(box, dtype=float), name)
        out.append((element, name, tuple(float(v) for v in box)))
    return out


def _check_points(pts: FloatArray, name: str) -> None:
    """Refuse coordinates that are not finite or too large for float geometry."""
    if pts.size and not (np.isfinite(pts).all() and float(np.abs(pts).max()) <= MAX_COORDINATE):
        raise InputError(
            name,
            f"has coordinates that are not finite or beyond +-{MAX_COORDINATE:g} "
            "once its transforms are applied",
        )


def _winding(ring: FloatArray) -> float:
    """Twice the signed area of a ring (positive counter-clockwise in SVG's y-down)."""
    x, y = ring[:, 0], ring[:, 1]
    return float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())


def _refuse_holes(element: Any, rings: list[FloatArray], name: str) -> None:
    """Refuse a path whose fill rule cuts a hole (a subpath inside another, not filled).

    Under ``evenodd`` every subpath inside another is a hole; under ``nonzero`` one
    wound the other way.  Obstacles have no holes (GeoJSON holes are refused too):
    each subpath became a solid obstacle, the drawn hole was filled, and a robot drawn
    in it was refused as inside the shape.
    """
    rule = str(element.values.get("fill-rule", "nonzero")).strip().lower()
    polys = shapely.polygons([np.vstack([r, r[:1]]) for r in rings if len(r) >= 3])
    if len(polys) != len(rings):
        return
    valid = shapely.is_valid(polys)
    tree = shapely.STRtree(polys)
    outer, inner = tree.query(polys, predicate="contains_properly")
    for j, k in zip(outer.tolist(), inner.tolist(), strict=True):
        if j == k or not (valid[j] and valid[k]):
            continue
        if rule == "evenodd" or (_winding(rings[j]) > 0) != (_winding(rings[k]) > 0):
            raise InputError(
                name,
                f"subpath {k} lies inside subpath {j} and cuts a hole in it (fill-rule "
                f"{rule}): obstacles have no holes; draw the material round the hole "
                "as separate shapes",
            )


def _obstacle_rings(element: Any, tol: float, name: str) -> list[tuple[str, list[list[float]]]]:
    """Return the obstacle polygons of one shape element, each with its name."""
    rings = _rings(element, tol)
    if len(rings) > 1:
        _refuse_holes(element, [ring for ring, _ in rings], name)
    out = []
    for k, (ring, curved) in enumerate(rings):
        where = name + (f" subpath {k}" if len(rings) > 1 else "")
        _check_points(ring, where)
        if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
            ring = ring[:-1]
        if len(np.unique(ring, axis=0)) < 3:
            raise InputError(where, "is degenerate: fewer than 3 distinct points")
        if not curved:
            out.append((where, ring.tolist()))
            continue
        # Everything the flattened ring encloses: the faces of its noded line work,
        # united.  Buffering the ring as a polygon kept only some of a ring that
        # touches or crosses itself (a figure 8 lost a lobe, and a robot drove through
        # it, certified), and flattening makes such touches of a drawing that has none
        # (a rounded rect whose radius is half its height).
        closed = shapely.LineString(np.vstack([ring, ring[:1]]))
        faces = list(shapely.polygonize([shapely.unary_union(closed)]).geoms)
        region = shapely.unary_union(faces) if faces else Polygon()
        grown = region.buffer(tol, join_style="mitre")
        parts = [g for g in getattr(grown, "geoms", [grown]) if not g.is_empty]
        if not parts:
            raise InputError(where, "is degenerate after flattening its curves")
        for j, part in enumerate(parts):
            edge = np.asarray(shapely.get_exterior_ring(part).coords)[:-1]
            _check_points(edge, where)
            out.append((where + (f" part {j}" if len(parts) > 1 else ""), edge.tolist()))
    return out


def load_svg_map(
    text: str,
    *,
    units: str = "user",
    tolerance: float | None = None,
    max_obstacles: int | None = None,
    max_vertices: int | None = None,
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
    max_obstacles, max_vertices : int, optional
        Stop with an error as soon as the map has more obstacles or vertices than this.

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
        For a document that is too large or expands to too much, is not well-formed,
        hostile (DTD, entities), has no obstacle, or has an open, degenerate or
        out-of-range shape (named by tag and id).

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
    if len(text) > MAX_SVG_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_SVG_BYTES:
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
    # First: every later reader, nipath's and svgelements', sees only canonical text.
    canonical_document(root)
    _hoist_templates(root)
    _check_expansion(root)
    _nested_viewports(root)
    if max_obstacles is not None or max_vertices is not None:
        _check_size(*_drawn_minimum(root), max_obstacles, max_vertices)
    ppi = _UNITS[units]
    if ppi is None:
        _user_viewport(root)
        ppi = 96.0
    _check_transforms(root)
    data = ET.tostring(root)
    try:
        svg = SVG.parse(io.BytesIO(data), reify=False, ppi=ppi)
        elements = list(svg.elements())
    except Exception as err:  # svgelements raises many kinds on malformed input
        raise InputError(_WHERE, f"cannot be read: {type(err).__name__}: {err}") from err
    shapes = _shapes(elements)
    if tolerance is not None:
        tol = float(tolerance)
    else:
        boxes = np.array([box for _, _, box in shapes], dtype=float).reshape(-1, 4)
        extent = max(
            float((boxes[:, 2].max() - boxes[:, 0].min()) if len(boxes) else 0.0),
            float((boxes[:, 3].max() - boxes[:, 1].min()) if len(boxes) else 0.0),
        )
        tol = 1e-3 * (extent if extent > 0 else 1.0)
    obstacles: list[list[list[float]]] = []
    names: list[str] = []
    points = 0
    for element, name, _ in shapes:
        try:
            rings = _obstacle_rings(element, tol, name)
        except InputError:
            raise
        except Exception as err:  # geometry of hostile numbers: GEOS, overflow, zero division
            raise InputError(
                name, f"cannot be converted to a polygon: {type(err).__name__}: {err}"
            ) from err
        for where, ring in rings:
            obstacles.append(ring)
            names.append(where)
            points += len(ring)
        if points > MAX_SVG_POINTS:
            raise InputError(
                name, f"the map flattens to more than {MAX_SVG_POINTS} points; simplify it"
            )
        _check_size(len(obstacles), points, max_obstacles, max_vertices)
    if not obstacles:
        raise InputError(
            _WHERE,
            "has no usable obstacle (polygon, rect, circle, ellipse, "
            "closed polyline or closed path)",
        )
    return obstacles, names, None


def _check_size(
    obstacles: int, vertices: int, max_obstacles: int | None, max_vertices: int | None
) -> None:
    """Stop reading a map as soon as it is over the caller's size limits."""
    if max_obstacles is not None and obstacles > max_obstacles:
        raise InputError("map", f"has more than {max_obstacles} obstacles, the limit")
    if max_vertices is not None and vertices > max_vertices:
        raise InputError("map", f"has more than {max_vertices} vertices, the limit")
