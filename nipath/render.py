"""Pictures of plans: an SVG document of the map, the paths and the discarded robots."""

from __future__ import annotations

from typing import Any
from xml.sax.saxutils import escape

import numpy as np

from nipath.io import load_problem
from nipath.problem import Problem

__all__ = ["render_svg"]

#: Colours of the paths, in robot order (a colour-blind-safe palette, then repeated).
PALETTE = (
    "#0072b2",
    "#e69f00",
    "#009e73",
    "#cc79a7",
    "#56b4e9",
    "#d55e00",
    "#f0e442",
    "#000000",
)
_IMAGE_PX = 800


def _fmt(v: float) -> str:
    return f"{v:.4f}".rstrip("0").rstrip(".")


def render_svg(problem: Problem | dict[str, Any], response: dict[str, Any]) -> str:
    """Draw a plan as a standalone SVG document.

    Parameters
    ----------
    problem : Problem or dict
        The problem, or the request body it came from.
    response : dict
        The response body of :func:`nipath.plan_json`.

    Returns
    -------
    str
        An SVG 1.1 document ``800`` pixels on its longer side, with the obstacles in
        grey, each planned path in its own colour, the reference paths dashed, sources
        (circles) and destinations (squares) labelled with the robot ids, and each
        discarded robot's straight line crossed out with its reason.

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
    pts = [np.asarray(o) for o in prob.obstacles]
    pts += [np.array([r.source, r.destination]) for r in prob.robots]
    if prob.bounds is not None:
        pts.append(np.array([prob.bounds[:2], prob.bounds[2:]]))
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-9))
    pad = 0.05 * span
    x0, y0 = lo - pad
    w, h = (hi - lo) + 2 * pad
    scale = _IMAGE_PX / max(w, h)
    unit = span / 200.0  # marker size in map units
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{round(w * scale)}" '
        f'height="{round(h * scale)}" viewBox="{_fmt(x0)} {_fmt(y0)} {_fmt(w)} {_fmt(h)}">',
        f'<rect x="{_fmt(x0)}" y="{_fmt(y0)}" width="{_fmt(w)}" height="{_fmt(h)}" fill="white"/>',
    ]
    if prob.bounds is not None:
        bx0, by0, bx1, by1 = prob.bounds
        out.append(
            f'<rect x="{_fmt(bx0)}" y="{_fmt(by0)}" width="{_fmt(bx1 - bx0)}" '
            f'height="{_fmt(by1 - by0)}" fill="none" stroke="#888" '
            f'stroke-width="{_fmt(unit * 0.3)}"/>'
        )
    out.append(f'<g id="obstacles" fill="#bbbbbb" stroke="#666" stroke-width="{_fmt(unit * 0.2)}">')
    for o in prob.obstacles:
        coords = " ".join(f"{_fmt(x)},{_fmt(y)}" for x, y in o)
        out.append(f'<polygon points="{coords}"/>')
    out.append("</g>")
    features = response.get("features", [])
    for i, (robot, feat) in enumerate(zip(prob.robots, features, strict=False)):
        colour = PALETTE[i % len(PALETTE)]
        props = feat.get("properties") or {}
        rid = escape(robot.id)
        out.append(f'<g id="robot-{rid}">')
        ref = props.get("reference_path")
        if ref:
            d = " ".join(f"{_fmt(x)},{_fmt(y)}" for x, y in ref)
            out.append(
                f'<polyline points="{d}" fill="none" stroke="{colour}" '
                f'stroke-width="{_fmt(unit * 0.25)}" '
                f'stroke-dasharray="{_fmt(unit * 1.5)} {_fmt(unit)}" opacity="0.6"/>'
            )
        if props.get("status") == "planned" and props.get("segments"):
            segs = props["segments"]
            cmds = [f"M {_fmt(segs[0]['points'][0][0])} {_fmt(segs[0]['points'][0][1])}"]
            for s in segs:
                p = s["points"]
                if s["type"] == "line":
                    cmds.append(f"L {_fmt(p[1][0])} {_fmt(p[1][1])}")
                else:
                    cmds.append(
                        f"Q {_fmt(p[1][0])} {_fmt(p[1][1])} {_fmt(p[2][0])} {_fmt(p[2][1])}"
                    )
            out.append(
                f'<path d="{" ".join(cmds)}" fill="none" stroke="{colour}" '
                f'stroke-width="{_fmt(unit * 0.6)}"/>'
            )
        else:
            (sx, sy), (dx, dy) = robot.source, robot.destination
            out.append(
                f'<line x1="{_fmt(sx)}" y1="{_fmt(sy)}" x2="{_fmt(dx)}" y2="{_fmt(dy)}" '
                f'stroke="#d00" stroke-width="{_fmt(unit * 0.3)}" '
                f'stroke-dasharray="{_fmt(unit * 0.5)} {_fmt(unit * 0.5)}"/>'
            )
            mx, my = (sx + dx) / 2, (sy + dy) / 2
            reason = escape(str(props.get("reason")))
            out.append(
                f'<text x="{_fmt(mx)}" y="{_fmt(my)}" font-size="{_fmt(unit * 3)}" '
                f'fill="#d00" font-family="sans-serif">{rid}: {reason}</text>'
            )
        sx, sy = robot.source
        dx, dy = robot.destination
        out.append(
            f'<circle cx="{_fmt(sx)}" cy="{_fmt(sy)}" r="{_fmt(unit * 1.2)}" fill="{colour}"/>'
        )
        out.append(
            f'<rect x="{_fmt(dx - unit * 1.2)}" y="{_fmt(dy - unit * 1.2)}" '
            f'width="{_fmt(unit * 2.4)}" height="{_fmt(unit * 2.4)}" fill="{colour}"/>'
        )
        for x, y in ((sx, sy), (dx, dy)):
            out.append(
                f'<text x="{_fmt(x + unit * 1.6)}" y="{_fmt(y - unit * 1.6)}" '
                f'font-size="{_fmt(unit * 2.5)}" font-family="sans-serif">{rid}</text>'
            )
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"
