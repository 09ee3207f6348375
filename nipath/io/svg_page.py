"""The page of an SVG map: the root ``viewBox`` in map units.

The VDA 5050 map frame of an SVG map puts its origin at the page's bottom-left corner,
and the viewer frames a drawing's page before any robot is placed on it.
"""

from __future__ import annotations

import re

import defusedxml.ElementTree as SafeET

__all__ = ["svg_page"]

_NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")
_LENGTH = re.compile(r"\s*([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-z]*)\s*")
# Map units per unit of an SVG length, as svgelements (which reads the obstacles) counts
# them at ``ppi`` units an inch: 96 for map.units "px", 25.4 for "mm".  A unitless
# length or px is one unit either way, and a mm is 0.0393701 in, not 1 / 25.4: the page
# lands where the obstacles do.
_IN_PER = {"in": 1.0, "cm": 0.393701, "mm": 0.0393701, "pt": 1 / 72, "pc": 1 / 6}
_PPI = {"px": 96.0, "mm": 25.4}


def _units_per(unit: str, ppi: float) -> float:
    return 1.0 if unit in ("", "px") else ppi * _IN_PER[unit]


def svg_page(text: str, *, units: str = "user") -> tuple[float, float, float, float] | None:
    """Return the drawing's page, ``(x0, y0, x1, y1)`` in map units, as SVG draws it (y down).

    The page is the root ``viewBox``: with ``units="user"`` as written, with ``"px"``
    or ``"mm"`` mapped through the root ``width`` / ``height`` as the obstacles are.
    Without a ``viewBox`` it is ``0, 0, width, height``.

    Parameters
    ----------
    text : str
        The SVG document.
    units : {"user", "px", "mm"}, default "user"
        The request's ``map.units``.

    Returns
    -------
    tuple of float or None
        None when the root gives neither a ``viewBox`` nor both ``width`` and ``height``
        (or the document cannot be read: :func:`load_svg_map` says why).

    Examples
    --------
    >>> svg_page('<svg xmlns="http://www.w3.org/2000/svg" width="20mm" height="10mm" '
    ...          'viewBox="0 0 200 100"/>')
    (0.0, 0.0, 200.0, 100.0)
    >>> svg_page('<svg xmlns="http://www.w3.org/2000/svg" width="400" height="200" '
    ...          'viewBox="0 0 200 100"/>', units="px")
    (0.0, 0.0, 400.0, 200.0)
    """
    try:
        root = SafeET.fromstring(text.encode("utf-8"), forbid_dtd=True)
    except Exception:  # the map's reader says what is wrong with the document
        return None
    numbers = [float(v) for v in _NUMBER.findall(root.get("viewBox", ""))]
    box = tuple(numbers) if len(numbers) == 4 and numbers[2] > 0 and numbers[3] > 0 else None
    w, h = (_LENGTH.fullmatch(root.get(a, "")) for a in ("width", "height"))
    size = None
    ppi = _PPI.get(units, 96.0)
    known = ("", "px", *_IN_PER)
    if w and h and w.group(2) in known and h.group(2) in known:
        size = (
            float(w.group(1)) * _units_per(w.group(2), ppi),
            float(h.group(1)) * _units_per(h.group(2), ppi),
        )
    if units == "user":
        # user units ignore the root viewport; without a viewBox a user unit is a px
        if box is not None:
            return box[0], box[1], box[0] + box[2], box[1] + box[3]
        return None if size is None else (0.0, 0.0, size[0], size[1])
    if box is None:
        page = None if size is None else (0.0, 0.0, size[0], size[1])
    elif size is None:
        page = (0.0, 0.0, box[2], box[3])  # the viewport is the viewBox's size, 1:1
    else:
        sx, sy = size[0] / box[2], size[1] / box[3]
        align, *rule = (root.get("preserveAspectRatio") or "xMidYMid meet").split()
        tx = ty = 0.0
        if align != "none":
            sx = sy = max(sx, sy) if rule == ["slice"] else min(sx, sy)
            fx = {"xMin": 0.0, "xMid": 0.5, "xMax": 1.0}.get(align[:4], 0.5)
            fy = {"YMin": 0.0, "YMid": 0.5, "YMax": 1.0}.get(align[4:], 0.5)
            tx, ty = fx * (size[0] - sx * box[2]), fy * (size[1] - sy * box[3])
        page = (tx, ty, tx + sx * box[2], ty + sy * box[3])
    return page
