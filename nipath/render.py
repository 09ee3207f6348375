"""Pictures of plans: an SVG document of the map, the paths and the discarded robots.

The picture is drawn in pixel coordinates (the map is transformed point by point), so
that text, axes and the legend are never mirrored whichever way the map's y axis points:

* maps given as obstacles or GeoJSON are drawn **y up** (a point with a larger y is
  drawn higher), as a floor plan in metres usually is;
* SVG maps are drawn **as drawn**, y down, so the picture looks like the drawing.

Every string that comes from the request (robot ids, reasons) is escaped for the
attribute or text it lands in, and characters XML 1.0 forbids are replaced, so the
document is well-formed whatever the ids contain.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from nipath._types import FloatArray
from nipath.io import load_problem, resolve_map
from nipath.io.svg_page import svg_page
from nipath.problem import Problem, check_map

__all__ = [
    "PALETTE",
    "REASON_TEXT",
    "map_outline",
    "place_labels",
    "reason_text",
    "render_svg",
    "robot_colours",
]

#: The first colours of the robots, one per robot: Okabe and Ito's colour-blind-safe
#: set (without its yellow, too faint on white) and Paul Tol's dark ones.  Robots past
#: these get colours of their own from :func:`robot_colours`.
PALETTE = (
    "#0072b2",
    "#e69f00",
    "#009e73",
    "#cc79a7",
    "#56b4e9",
    "#d55e00",
    "#332288",
    "#117733",
    "#882255",
    "#44aa99",
    "#999933",
    "#aa4499",
)


def _hsl_hex(hue: float, sat: float, light: float) -> str:
    """Return the ``#rrggbb`` of an HSL colour (hue in degrees, the others in 0..1)."""
    c = (1 - abs(2 * light - 1)) * sat
    h = (hue % 360) / 60
    x = c * (1 - abs(h % 2 - 1))
    r, g, b = [(c, x, 0), (x, c, 0), (0, c, x), (0, x, c), (x, 0, c), (c, 0, x)][int(h) % 6]
    m = light - c / 2
    # floor(v + 0.5), not round(): JavaScript's Math.round, so both give the same hex
    return "#" + "".join(f"{math.floor((v + m) * 255 + 0.5):02x}" for v in (r, g, b))


def robot_colours(n: int) -> list[str]:
    """Return ``n`` distinct colours, one per robot, the same for the same ``n``.

    The first are :data:`PALETTE`; then hues step by the golden angle (so that
    neighbours in the list are far apart on the colour wheel) at three lightnesses.
    The viewer (``service/static/viewer.js``) computes the same list.

    Parameters
    ----------
    n : int
        How many robots.

    Returns
    -------
    list of str
        ``#rrggbb`` colours, all different.

    Examples
    --------
    >>> robot_colours(2)
    ['#0072b2', '#e69f00']
    >>> len(set(robot_colours(500)))
    500
    """
    out = list(PALETTE[:n])
    seen = set(out)
    for i in range(len(PALETTE), n):
        hue, light = i * 137.508, (0.32, 0.45, 0.58)[i % 3]
        while True:
            colour = _hsl_hex(hue, 0.7, light)
            if colour not in seen:
                break
            # the same hex after rounding (a few thousand robots): move on the wheel and
            # in lightness, so that the search always reaches a colour not yet used
            hue += 7.3
            light = 0.25 + (light - 0.25 + 0.013) % 0.4
        seen.add(colour)
        out.append(colour)
    return out


#: Why a robot was discarded, in words (the response carries the codes).
REASON_TEXT = {
    "no_path": "no route left in the visibility graph",
    "attempts_exhausted": "every attempt collided; its attempt budget is spent",
    "turning_radius_unmet": "no attempt could meet the turning radius at its corners",
    "not_certified": "the verifier rejected its path, so it was taken out",
}

_MAP_PX = 640  # the map's longer side, in pixels
_LEFT, _TOP, _BOTTOM, _GAP, _PANEL = 64, 62, 46, 24, 300
_KEY_ROWS = 40  # robots listed in the picture's colour key
_FONT = 'font-family="DejaVu Sans, Arial, sans-serif"'
_DISCARD = "#d00000"
# Characters XML 1.0 does not allow anywhere in a document (section 2.2 of the standard).
_NOT_XML = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


#: How a robot closes another's way, in words (``blocked_by[].as``).
BLOCKER_TEXT = {
    "parked": "parked at",
    "source": "at its source",
    "corridor": "in the corridor at",
    "path": "whose path meets it at",
}


def blocked_text(blocked_by: Any) -> str:
    """Say what closed a robot's way (``properties.blocked_by``) in a short sentence.

    Parameters
    ----------
    blocked_by : list of dict or None
        ``{"robot_id", "as", "at"}`` items of a response feature.

    Returns
    -------
    str
        ``""`` when there is nothing to say.

    Examples
    --------
    >>> blocked_text([{"robot_id": "in-6", "as": "parked", "at": [10.2, 1.85]}])
    'blocked by in-6, parked at (10.2, 1.85)'
    >>> blocked_text([])
    ''
    """
    if not isinstance(blocked_by, list) or not blocked_by:
        return ""
    parts = []
    for b in blocked_by[:3]:
        if not isinstance(b, dict):
            continue
        x, y = (b.get("at") or [0.0, 0.0])[:2]
        how = BLOCKER_TEXT.get(str(b.get("as")), str(b.get("as")))
        parts.append(f"{b.get('robot_id')}, {how} ({x:.3g}, {y:.3g})")
    more = f" and {len(blocked_by) - 3} more" if len(blocked_by) > 3 else ""
    return "blocked by " + "; ".join(parts) + more if parts else ""


def reason_text(reason: str | None) -> str:
    """Say a discard reason in words.

    Parameters
    ----------
    reason : str or None
        A ``reason`` code of the response.

    Returns
    -------
    str
        The sentence of ``REASON_TEXT``, the code itself when it is unknown, or ``""``.

    Examples
    --------
    >>> reason_text("no_path")
    'no route left in the visibility graph'
    >>> reason_text(None)
    ''
    """
    if reason is None:
        return ""
    return REASON_TEXT.get(reason, reason)


def _clean(value: object) -> str:
    return _NOT_XML.sub("\ufffd", str(value))


def _text(value: object) -> str:
    """Escape for element content."""
    return _clean(value).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _attr(value: object) -> str:
    """Escape for a double- or single-quoted attribute value."""
    return (
        _text(value)
        .replace('"', "&quot;")
        .replace("'", "&apos;")
        # a literal newline or tab in an attribute is normalised to a space by parsers
        .replace("\n", "&#10;")
        .replace("\r", "&#13;")
        .replace("\t", "&#9;")
    )


def _fmt(v: float) -> str:
    text = f"{v:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _nice_step(span: float, target: int = 6) -> float:
    """Return a 1-2-5 step giving about ``target`` ticks over ``span``."""
    raw = span / target
    mag = 10 ** math.floor(math.log10(raw))
    for mult in (1, 2, 5, 10):
        if mult * mag >= raw:
            return float(mult * mag)
    return float(10 * mag)  # pragma: no cover - the loop always returns


def _tick_label(v: float, step: float) -> str:
    decimals = max(0, -math.floor(math.log10(step))) if step < 1 else 0
    text = f"{v:.{decimals}f}"
    return "0" if float(text) == 0 else text


def _overlaps(a: Sequence[float], b: Sequence[float]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


#: Where a label may go round its point: first beside it, then further out (a leader
#: line joins a label placed away from its point).  Directions are tried right first.
_LABEL_RINGS = (7.0, 16.0, 28.0, 44.0, 64.0)
_LABEL_DIRECTIONS = ((1, -1), (1, 1), (-1, -1), (-1, 1), (1, 0), (-1, 0), (0, -1), (0, 1))


class _BoxGrid:
    """Boxes in a uniform grid of cells, so that each overlap test reads a few of them."""

    def __init__(self, cell: float) -> None:
        self.cell = cell
        self.cells: dict[tuple[int, int], list[tuple[float, float, float, float]]] = {}

    def _keys(self, box: Sequence[float]) -> Iterable[tuple[int, int]]:
        c = self.cell
        for i in range(math.floor(box[0] / c), math.floor(box[2] / c) + 1):
            for j in range(math.floor(box[1] / c), math.floor(box[3] / c) + 1):
                yield i, j

    def add(self, box: tuple[float, float, float, float]) -> None:
        for key in self._keys(box):
            self.cells.setdefault(key, []).append(box)

    def hits(self, box: Sequence[float]) -> bool:
        return any(
            _overlaps(box, other) for key in self._keys(box) for other in self.cells.get(key, ())
        )


def place_labels(
    points: Sequence[tuple[float, float]],
    widths: Sequence[float],
    height: float,
    area: tuple[float, float, float, float],
    *,
    marker: float = 5.0,
) -> list[tuple[float, float, float, float] | None]:
    """Place one label box next to each point so that no two boxes overlap.

    Each label tries the places round its point nearest first (:data:`_LABEL_RINGS`
    pixels out, eight directions each), and takes the first that stays inside ``area``
    and overlaps no label placed before it and no point's marker.  A label that finds
    no place is left out (its robot's tooltip still names it).

    Parameters
    ----------
    points : sequence of (x, y)
        The labelled points, in pixels, in the order they are placed.
    widths : sequence of float
        Each label's width in pixels.
    height : float
        The labels' height in pixels.
    area : (x0, y0, x1, y1)
        Where labels may go.
    marker : float, default 5
        Half the size of the square kept free round every point.

    Returns
    -------
    list of (x0, y0, x1, y1) or None
        Each label's box, or None when it has no place.

    Examples
    --------
    >>> a, b = place_labels([(50, 50), (52, 50)], [30, 30], 10, (0, 0, 200, 200))
    >>> a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
    True
    """
    grid = _BoxGrid(max(32.0, 2 * height))
    for x, y in points:
        grid.add((x - marker, y - marker, x + marker, y + marker))
    out: list[tuple[float, float, float, float] | None] = []
    for (x, y), w in zip(points, widths, strict=True):
        chosen = None
        for ring in _LABEL_RINGS:
            for dx, dy in _LABEL_DIRECTIONS:
                # the box's corner or side nearest the point sits ``ring`` px from it
                x0 = x + ring if dx > 0 else x - ring - w if dx < 0 else x - w / 2
                y0 = y + ring if dy > 0 else y - ring - height if dy < 0 else y - height / 2
                box = (x0, y0, x0 + w, y0 + height)
                inside = box[0] >= area[0] and box[1] >= area[1]
                if inside and box[2] <= area[2] and box[3] <= area[3] and not grid.hits(box):
                    chosen = box
                    break
            if chosen is not None:
                break
        if chosen is not None:
            grid.add(chosen)
        out.append(chosen)
    return out


def _leader(x: float, y: float, box: Sequence[float]) -> tuple[float, float] | None:
    """Return the point of ``box`` nearest (x, y) when the box is far enough to need a line."""
    nx, ny = min(max(x, box[0]), box[2]), min(max(y, box[1]), box[3])
    return (nx, ny) if math.hypot(nx - x, ny - y) > _LABEL_RINGS[0] * 1.5 else None


def _wrap(text: str, width: int) -> list[str]:
    lines: list[str] = []
    for word in text.split():
        if lines and len(lines[-1]) + 1 + len(word) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines or [""]


def _short(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "\u2026"


class _Frame:
    """Map coordinates to pixels: the plot area and the y orientation."""

    def __init__(self, lo: FloatArray, hi: FloatArray, *, y_up: bool) -> None:
        span = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-9))
        pad = 0.04 * span
        self.x0, self.y0 = float(lo[0] - pad), float(lo[1] - pad)
        self.x1, self.y1 = float(hi[0] + pad), float(hi[1] + pad)
        self.scale = _MAP_PX / max(self.x1 - self.x0, self.y1 - self.y0)
        self.width = (self.x1 - self.x0) * self.scale
        self.height = (self.y1 - self.y0) * self.scale
        self.y_up = y_up

    def px(self, x: float, y: float) -> tuple[float, float]:
        u = _LEFT + (x - self.x0) * self.scale
        v = (self.y1 - y) if self.y_up else (y - self.y0)
        return u, _TOP + v * self.scale

    def pts(self, points: Iterable[Sequence[float]]) -> str:
        return " ".join("{},{}".format(*map(_fmt, self.px(p[0], p[1]))) for p in points)


def _is_svg_map(request: Any) -> bool:
    return (
        isinstance(request, dict)
        and isinstance(request.get("map"), dict)
        and ("svg" in request["map"])
    )


def map_outline(map_: dict[str, Any]) -> dict[str, Any]:
    """Read a map (any format) into the polygons and bounds a picture draws.

    Parameters
    ----------
    map_ : dict
        The ``map`` of a request: obstacles, a GeoJSON FeatureCollection or
        ``{"svg": ...}``.

    Returns
    -------
    dict
        ``{"obstacles": [[[x, y], ...], ...], "bounds": [...] or None, "y_up": bool,
        "page": [x0, y0, x1, y1] or None}``; ``y_up`` is False for SVG maps (drawn as
        in the drawing, y down), and ``page`` is an SVG map's page (its root
        ``viewBox``, :func:`nipath.io.svg_page.svg_page`), None for other maps.

    Raises
    ------
    InputError
        If the map cannot be read, or a plan would refuse it (see
        :func:`nipath.problem.check_map`).

    Examples
    --------
    >>> out = map_outline({"svg": '<svg xmlns="http://www.w3.org/2000/svg">'
    ...                    '<rect x="1" y="2" width="3" height="4"/></svg>'})
    >>> out["y_up"], len(out["obstacles"])
    (False, 1)
    """
    resolved, names = resolve_map({"map": map_})
    # Validated as a plan's map is: what /plan refuses is refused here too, and each
    # ring is the one the planner reads (no closing point, no repeated vertex).
    obstacles, bounds = check_map(resolved["map"], obstacle_names=names)
    page = None
    if _is_svg_map({"map": map_}) and isinstance(map_.get("svg"), str):
        page = svg_page(map_["svg"], units=str(map_.get("units", "user")))
    return {
        "obstacles": [o.tolist() for o in obstacles],
        "bounds": None if bounds is None else list(bounds),
        "y_up": not _is_svg_map({"map": map_}),
        "page": None if page is None else list(page),
    }


def _segments_d(frame: _Frame, segments: list[dict[str, Any]]) -> str:
    # A Bezier curve maps to the Bezier curve of its mapped control points (the
    # transform is affine), so the drawn arcs are the exact ones.
    first = segments[0]["points"][0]
    cmds = ["M {} {}".format(*map(_fmt, frame.px(*first)))]
    for seg in segments:
        p = [frame.px(*q) for q in seg["points"]]
        if seg["type"] == "line":
            cmds.append("L {} {}".format(*map(_fmt, p[1])))
        elif seg["type"] == "quadratic":
            cmds.append("Q {} {} {} {}".format(*map(_fmt, (*p[1], *p[2]))))
        else:
            cmds.append("C {} {} {} {} {} {}".format(*map(_fmt, (*p[1], *p[2], *p[3]))))
    return " ".join(cmds)


def _title_lines(summary: dict[str, Any], prob: Problem) -> tuple[str, str]:
    verified = "verified" if summary.get("verified") else "NOT verified"
    head = (
        f"{summary.get('planned', 0)} / {summary.get('robots', len(prob.robots))} robots "
        f"planned \u00b7 {verified}"
    )
    opts = prob.options
    parts = []
    if summary.get("strategy"):
        parts.append(f"strategy {summary['strategy']}")
    if summary.get("order"):
        parts.append(f"order {summary['order']}")
    if summary.get("waves") is not None:
        n = summary["waves"]
        parts.append(f"{n} wave{'s' if n != 1 else ''}")
    parts.append(f"turning radius {_fmt(opts.turning_radius)}")
    parts.append(f"robot radius {_fmt(opts.robot_radius)}")
    if opts.clearance:
        parts.append(f"clearance {_fmt(opts.clearance)}")
    parts.append(f"smoothing {opts.smoothing.value}")
    return head, " \u00b7 ".join(parts)


def _tooltip(rid: str, props: dict[str, Any]) -> str:
    parts = [rid, str(props.get("status", ""))]
    if props.get("status") == "planned" and props.get("length") is not None:
        parts.append(f"length {props['length']:.2f}")
    if props.get("reason"):
        parts.append(reason_text(props["reason"]))
    if props.get("blocked_by"):
        parts.append(blocked_text(props["blocked_by"]))
    if props.get("success_class"):
        parts.append(f"class {props['success_class']}")
    if props.get("attempts") is not None:
        parts.append(f"attempts {props['attempts']}/{props.get('attempt_budget', '?')}")
    if props.get("wave") is not None:
        parts.append(f"wave {props['wave']}")
    return " \u00b7 ".join(parts)


def _axes(frame: _Frame) -> list[str]:
    left, top = _LEFT, _TOP
    bottom = _TOP + frame.height
    out = [
        f'<g id="axes" stroke="#444" stroke-width="1" fill="#333" font-size="11" {_FONT}>',
        f'<rect x="{_fmt(left)}" y="{_fmt(top)}" width="{_fmt(frame.width)}" '
        f'height="{_fmt(frame.height)}" fill="none"/>',
    ]
    for axis in ("x", "y"):
        lo, hi = (frame.x0, frame.x1) if axis == "x" else (frame.y0, frame.y1)
        step = _nice_step(hi - lo)
        v = math.ceil(lo / step) * step
        while v <= hi + 1e-9 * step:
            label = _tick_label(v, step)
            if axis == "x":
                u = frame.px(v, frame.y0)[0]
                out.append(
                    f'<line x1="{_fmt(u)}" y1="{_fmt(bottom)}" x2="{_fmt(u)}" '
                    f'y2="{_fmt(bottom + 5)}"/>'
                )
                out.append(
                    f'<text class="tick-x" x="{_fmt(u)}" y="{_fmt(bottom + 17)}" '
                    f'text-anchor="middle" stroke="none">{label}</text>'
                )
            else:
                w = frame.px(frame.x0, v)[1]
                out.append(
                    f'<line x1="{_fmt(left - 5)}" y1="{_fmt(w)}" x2="{_fmt(left)}" y2="{_fmt(w)}"/>'
                )
                out.append(
                    f'<text class="tick-y" x="{_fmt(left - 8)}" y="{_fmt(w + 4)}" '
                    f'text-anchor="end" stroke="none">{label}</text>'
                )
            v += step
    ydir = "y (up)" if frame.y_up else "y (down, as in the SVG drawing)"
    out.append(
        f'<text x="{_fmt(left + frame.width / 2)}" y="{_fmt(bottom + 36)}" '
        f'text-anchor="middle" stroke="none">x (map units)</text>'
    )
    out.append(
        f'<text x="14" y="{_fmt(top + frame.height / 2)}" text-anchor="middle" '
        f'stroke="none" transform="rotate(-90 14 {_fmt(top + frame.height / 2)})">'
        f"{ydir}</text>"
    )
    out.append("</g>")
    return out


def render_svg(
    problem: Problem | dict[str, Any],
    response: dict[str, Any],
    *,
    y_up: bool | None = None,
) -> str:
    """Draw a plan as a standalone SVG document.

    Parameters
    ----------
    problem : Problem or dict
        The problem, or the request body it came from.
    response : dict
        The response body of :func:`nipath.plan_json`.
    y_up : bool, optional
        Draw larger y higher.  Default: True, except for a request whose map is an SVG
        document (drawn as in the drawing, y down).

    Returns
    -------
    str
        An SVG 1.1 document: a title line (planned / total, verified, strategy, waves),
        axes with ticks in map units, the obstacles in grey, each planned path in its
        robot's own colour (:func:`robot_colours`) over a faint band of its footprint,
        the last attempt's reference paths dashed, sources (circles) and destinations
        (squares) labelled with the robot's id (no two labels overlap; a leader line
        joins a label placed away from its point), and a side panel with the legend,
        the key of the colours (each robot's id and wave) and each discarded robot and
        why, in words.  Each robot's group carries ``data-robot`` and a ``<title>``
        tooltip; its labels, leader lines and key entry carry ``data-for``.

    Examples
    --------
    >>> from nipath.api import plan_json
    >>> req = {"map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    ...        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}]}
    >>> svg = render_svg(req, plan_json(req))
    >>> svg.startswith("<?xml") and "<path" in svg
    True
    """
    prob = problem if isinstance(problem, Problem) else load_problem(problem)
    if y_up is None:
        y_up = not _is_svg_map(problem)
    features: list[dict[str, Any]] = list(response.get("features", []))
    summary: dict[str, Any] = response.get("summary") or {}

    pts = [np.asarray(o, dtype=float)[:, :2] for o in prob.obstacles]
    pts += [np.array([r.source, r.destination], dtype=float) for r in prob.robots]
    for feat in features:
        for seg in (feat.get("properties") or {}).get("segments") or []:
            pts.append(np.asarray(seg["points"], dtype=float))
    if prob.bounds is not None:
        pts.append(np.array([prob.bounds[:2], prob.bounds[2:]], dtype=float))
    allp = np.concatenate(pts)
    frame = _Frame(allp.min(axis=0), allp.max(axis=0), y_up=y_up)
    colours = robot_colours(len(prob.robots))
    waves = [w for w in ((f.get("properties") or {}).get("wave") for f in features) if w]
    radius, clearance = prob.options.robot_radius, prob.options.clearance
    half_sep = radius + clearance / 2

    body: list[str] = []
    head, sub = _title_lines(summary, prob)
    body.append(
        f'<text id="title" x="{_LEFT}" y="24" font-size="17" font-weight="bold" '
        f"{_FONT}>{_text(head)}</text>"
    )
    body.append(
        f'<text id="subtitle" x="{_LEFT}" y="44" font-size="12" fill="#444" '
        f"{_FONT}>{_text(sub)}</text>"
    )
    body += _axes(frame)
    if prob.bounds is not None:
        bx0, by0, bx1, by1 = prob.bounds
        corners = [(bx0, by0), (bx1, by0), (bx1, by1), (bx0, by1)]
        body.append(
            f'<polygon id="bounds" points="{frame.pts(corners)}" fill="none" '
            'stroke="#888" stroke-width="1.5" stroke-dasharray="6 3"/>'
        )
    body.append('<g id="obstacles" fill="#bdbdbd" stroke="#666" stroke-width="1">')
    body += [f'<polygon points="{frame.pts(np.asarray(o)[:, :2])}"/>' for o in prob.obstacles]
    body.append("</g>")

    plot_box = (_LEFT, _TOP, _LEFT + frame.width, _TOP + frame.height)
    discarded: list[tuple[str, str]] = []
    ends: list[tuple[float, float]] = []
    for i, (robot, feat) in enumerate(zip(prob.robots, features, strict=False)):
        props = feat.get("properties") or {}
        colour = colours[i]
        planned = props.get("status") == "planned" and bool(props.get("segments"))
        body.append(
            f'<g id="robot-{i}" class="robot {"planned" if planned else "discarded"}" '
            f'data-robot="{_attr(robot.id)}">'
        )
        body.append(f"<title>{_text(_tooltip(robot.id, props))}</title>")
        ref = props.get("reference_path")
        if ref:
            body.append(
                f'<polyline class="reference" points="{frame.pts(ref)}" fill="none" '
                f'stroke="{colour}" stroke-width="1.2" stroke-dasharray="6 4" '
                'opacity="0.6"/>'
            )
        if planned:
            d = _segments_d(frame, props["segments"])
            # Round caps and joins make the stroke the Minkowski sum with a disk: the
            # band is exactly what the robot's footprint (or its corridor) sweeps.
            if half_sep > 0:
                body.append(
                    f'<path class="corridor" d="{d}" fill="none" stroke="{colour}" '
                    f'stroke-width="{_fmt(2 * half_sep * frame.scale)}" '
                    'stroke-linecap="round" stroke-linejoin="round" opacity="0.12"/>'
                )
            if radius > 0:
                body.append(
                    f'<path class="footprint" d="{d}" fill="none" stroke="{colour}" '
                    f'stroke-width="{_fmt(2 * radius * frame.scale)}" '
                    'stroke-linecap="round" stroke-linejoin="round" opacity="0.25"/>'
                )
            body.append(
                f'<path class="route" d="{d}" fill="none" stroke="{colour}" stroke-width="2.5"/>'
            )
        else:
            line = frame.pts([robot.source, robot.destination])
            body.append(
                f'<polyline class="straight" points="{line}" fill="none" '
                f'stroke="{_DISCARD}" stroke-width="1.5" stroke-dasharray="2 3"/>'
            )
            why = reason_text(props.get("reason")) or "not planned"
            blocker = blocked_text(props.get("blocked_by"))
            discarded.append((robot.id, f"{why}; {blocker}" if blocker else why))
        sx, sy = frame.px(*robot.source)
        dx, dy = frame.px(*robot.destination)
        ends += [(sx, sy), (dx, dy)]
        body.append(
            f'<circle class="source" cx="{_fmt(sx)}" cy="{_fmt(sy)}" r="4.5" '
            f'fill="{colour}" stroke="white" stroke-width="1"/>'
        )
        body.append(
            f'<rect class="destination" x="{_fmt(dx - 4)}" y="{_fmt(dy - 4)}" '
            f'width="8" height="8" fill="{colour}" stroke="white" stroke-width="1"/>'
        )
        body.append("</g>")
    body += _labels(prob.robots, ends, plot_box)

    keys = [
        (robot.id, colours[i], (feat.get("properties") or {}))
        for i, (robot, feat) in enumerate(zip(prob.robots, features, strict=False))
    ]
    panel, panel_height = _panel(frame, keys, bool(waves), radius, half_sep, clearance, discarded)
    width = _LEFT + frame.width + _GAP + _PANEL
    height = max(_TOP + frame.height + _BOTTOM, panel_height)
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{round(width)}" '
        f'height="{round(height)}" viewBox="0 0 {round(width)} {round(height)}">',
        f'<rect width="{round(width)}" height="{round(height)}" fill="white"/>',
        *body,
        *panel,
        "</svg>",
    ]
    return "\n".join(out) + "\n"


def _labels(
    robots: Sequence[Any], ends: list[tuple[float, float]], area: tuple[float, float, float, float]
) -> list[str]:
    """Label every source and destination with its robot's id, no two labels overlapping."""
    size = 11.0
    texts = [_short(r.id, 24) for r in robots]
    # sources first (where robots start is what a reader looks for), then destinations
    order = [2 * i for i in range(len(robots))] + [2 * i + 1 for i in range(len(robots))]
    boxes = place_labels(
        [ends[k] for k in order],
        [0.62 * size * len(texts[k // 2]) for k in order],
        1.25 * size,
        area,
    )
    out = [f'<g id="labels" font-size="{_fmt(size)}" {_FONT}>']
    for k, box in zip(order, boxes, strict=True):
        if box is None:
            continue
        x, y = ends[k]
        end = "source" if k % 2 == 0 else "destination"
        rid = _attr(robots[k // 2].id)
        lead = _leader(x, y, box)
        if lead is not None:
            out.append(
                f'<line class="leader" x1="{_fmt(x)}" y1="{_fmt(y)}" x2="{_fmt(lead[0])}" '
                f'y2="{_fmt(lead[1])}" stroke="#777" stroke-width="0.8" data-for="{rid}"/>'
            )
        out.append(
            f'<text class="label" x="{_fmt(box[0])}" y="{_fmt(box[3] - 0.25 * size)}" '
            f'data-for="{rid}" data-end="{end}">{_text(texts[k // 2])}</text>'
        )
    out.append("</g>")
    return out


def _panel(
    frame: _Frame,
    keys: list[tuple[str, str, dict[str, Any]]],
    waves: bool,
    radius: float,
    half_sep: float,
    clearance: float,
    discarded: list[tuple[str, str]],
) -> tuple[list[str], float]:
    """Draw the legend and the discarded robots; return the elements and their bottom."""
    x = _LEFT + frame.width + _GAP
    y = float(_TOP + 12)
    out = [
        f'<g id="legend" font-size="12" {_FONT}>',
        f'<text x="{_fmt(x)}" y="{_fmt(y)}" font-weight="bold">Legend</text>',
    ]
    path_colour = PALETTE[0]

    def item(symbol: str, text: str) -> None:
        nonlocal y
        y += 20
        out.append(symbol.format(x=_fmt(x), y=_fmt(y - 4), x2=_fmt(x + 26), cx=_fmt(x + 13)))
        out.append(f'<text x="{_fmt(x + 34)}" y="{_fmt(y)}">{_text(text)}</text>')

    item('<circle cx="{cx}" cy="{y}" r="4.5" fill="#555"/>', "source (label: robot id)")
    item(
        '<rect x="{cx}" y="{y}" width="8" height="8" fill="#555" transform="translate(-4 -4)"/>',
        "destination",
    )
    item(
        f'<line x1="{{x}}" y1="{{y}}" x2="{{x2}}" y2="{{y}}" stroke="{path_colour}" '
        'stroke-width="2.5"/>',
        "planned path (one colour per robot, below)",
    )
    if radius > 0:
        item(
            f'<line x1="{{x}}" y1="{{y}}" x2="{{x2}}" y2="{{y}}" stroke="{path_colour}" '
            'stroke-width="9" opacity="0.25"/>',
            f"footprint: robot radius {_fmt(radius)}",
        )
    if half_sep > 0 and clearance > 0:
        item(
            f'<line x1="{{x}}" y1="{{y}}" x2="{{x2}}" y2="{{y}}" stroke="{path_colour}" '
            'stroke-width="12" opacity="0.12"/>',
            f"corridor: half the separation, {_fmt(half_sep)}",
        )
    item(
        f'<line x1="{{x}}" y1="{{y}}" x2="{{x2}}" y2="{{y}}" stroke="{path_colour}" '
        'stroke-width="1.2" stroke-dasharray="6 4" opacity="0.6"/>',
        "last attempt (reference path)",
    )
    item(
        f'<line x1="{{x}}" y1="{{y}}" x2="{{x2}}" y2="{{y}}" stroke="{_DISCARD}" '
        'stroke-width="1.5" stroke-dasharray="2 3"/>',
        "discarded (straight line)",
    )
    item(
        '<rect x="{x}" y="{y}" width="26" height="10" fill="#bdbdbd" stroke="#666" '
        'transform="translate(0 -5)"/>',
        "obstacle",
    )
    out.append("</g>")

    # The key of the colours: each robot's colour, id, and wave (or status).
    y += 34
    out.append(f'<g id="robot-key" font-size="12" {_FONT}>')
    out.append(f'<text x="{_fmt(x)}" y="{_fmt(y)}" font-weight="bold">Robots ({len(keys)})</text>')
    for rid, colour, props in keys[:_KEY_ROWS]:
        y += 16
        wave = props.get("wave")
        what = f"wave {wave}" if waves and isinstance(wave, int) else str(props.get("status", ""))
        out.append(
            f'<rect x="{_fmt(x)}" y="{_fmt(y - 9)}" width="14" height="10" fill="{colour}"/>'
        )
        out.append(
            f'<text class="key" x="{_fmt(x + 20)}" y="{_fmt(y)}" data-for="{_attr(rid)}">'
            f"{_text(_short(rid, 28))} \u00b7 {_text(what)}</text>"
        )
    if len(keys) > _KEY_ROWS:
        y += 16
        out.append(
            f'<text x="{_fmt(x)}" y="{_fmt(y)}" fill="#444">and {len(keys) - _KEY_ROWS} more '
            "(each robot's tooltip names it)</text>"
        )
    out.append("</g>")

    y += 34
    out.append(f'<g id="discarded" font-size="12" {_FONT}>')
    out.append(
        f'<text x="{_fmt(x)}" y="{_fmt(y)}" font-weight="bold">Discarded ({len(discarded)})</text>'
    )
    if not discarded:
        y += 18
        out.append(
            f'<text x="{_fmt(x)}" y="{_fmt(y)}" fill="#444">none: every robot planned</text>'
        )
    for rid, why in discarded:
        y += 18
        out.append(
            f'<text class="discarded-id" x="{_fmt(x)}" y="{_fmt(y)}" '
            f'fill="{_DISCARD}" font-weight="bold">{_text(_short(rid, 36))}</text>'
        )
        for line in _wrap(why, 40):
            y += 15
            out.append(
                f'<text class="discarded-reason" x="{_fmt(x + 10)}" y="{_fmt(y)}" '
                f'fill="#333">{_text(line)}</text>'
            )
    out.append("</g>")
    return out, y + 20
