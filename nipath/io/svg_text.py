r"""Linear-time readers of SVG attribute syntax, the only text svgelements gets to read.

svgelements reads attributes with regular expressions that backtrack on hostile text:
its float pattern ``[0-9]*\.?[0-9]+`` splits a run of digits in every way, so the
coordinate-pair pattern of ``points`` takes cubic time on a long run of digits that
does not end as a pair (10 KB ran for minutes), and its CSS and transform patterns
rescan to the end of the text from every opening bracket.  Every attribute it would
read is first read here, by patterns that never try more than one way to match a
character, and replaced by a canonical form (numbers as Python writes floats, one
space between them); text that is not that syntax is kept only when it is short
(:data:`MAX_RAW_ATTRIBUTE` characters, where any pattern's worst case is cheap), else
refused by name.  Attributes that do not change the geometry (paint, fonts, clipping,
other namespaces) are dropped, and so are the declarations of ``style`` attributes
and ``<style>`` sheets that set them.
"""

from __future__ import annotations

import functools
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable

from nipath.errors import InputError

__all__ = [
    "MAX_RAW_ATTRIBUTE",
    "NUMBER",
    "canonical_document",
    "count_numbers",
    "numbers",
    "path_segments",
    "split_length",
]

#: Longest attribute text handed on as written when it is not the attribute's syntax.
MAX_RAW_ATTRIBUTE = 64
_WHERE = "map.svg"
_SVG_NS = "http://www.w3.org/2000/svg"
_XLINK_HREF = "{http://www.w3.org/1999/xlink}href"
# One way to match any number: the integer part, then a fraction only after its dot.
_NUMBER_TEXT = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
NUMBER = re.compile(_NUMBER_TEXT)
_LENGTH = re.compile(f"({_NUMBER_TEXT})([A-Za-z]*|%)")
# Separators between numbers: whitespace and at most one comma (SVG's comma-wsp).
_SEPARATOR = re.compile(r"[ \t\n\r\f]*,?[ \t\n\r\f]*")
_FUNCTION = re.compile(r"[ \t\n\r\f,]*([A-Za-z]+)[ \t\n\r\f]*\(([^()]*)\)")
_TRANSFORMS = frozenset(
    {"matrix", "translate", "translatex", "translatey", "scale", "scalex", "scaley"}
    | {"rotate", "skew", "skewx", "skewy"}
)
_TRANSFORM_UNITS = frozenset({"", "deg", "grad", "rad", "turn", "px", "mm", "cm", "in", "pt"})
_TRANSFORM_UNITS |= {"pc", "%"}
_LENGTHS = frozenset({"x", "y", "width", "height", "rx", "ry", "cx", "cy", "r"})
_LENGTHS |= {"x1", "y1", "x2", "y2"}
# Read as plain words or ids by svgelements and nipath (split, compared): kept as sent.
_WORDS = frozenset({"id", "class", "display", "visibility", "fill-rule", "href", _XLINK_HREF})
_WORDS |= {"preserveAspectRatio"}


def _short(text: str) -> str:
    return repr(text) if len(text) <= 40 else repr(text[:40]) + f"... ({len(text)} characters)"


def numbers(text: str, *, units: bool = False) -> list[tuple[float, str]] | None:
    """Return the numbers of a comma-wsp list (each with its unit), or None if it is not one.

    Parameters
    ----------
    text : str
    units : bool, default False
        Allow a unit (letters or ``%``) right after each number.

    Returns
    -------
    list of (float, str) or None

    Examples
    --------
    >>> numbers("1,2 -3.5e1")
    [(1.0, ''), (2.0, ''), (-35.0, '')]
    >>> numbers("10deg", units=True), numbers("1 x") is None
    ([(10.0, 'deg')], True)
    """
    pattern = _LENGTH if units else NUMBER
    # Whole-text passes in C (one match per number, then plain string tests), not a
    # Python loop over numbers: 100 000 characters are read in milliseconds.
    rest = "".join(pattern.sub("\x00", text).split())
    if rest.replace("\x00", "").replace(",", "") or rest[:1] == "," or rest[-1:] == ",":
        return None
    if ",," in rest:
        return None
    if units:
        return [(float(v), u) for v, u in pattern.findall(text)]
    return [(float(v), "") for v in pattern.findall(text)]


def split_length(text: str) -> tuple[float, str] | None:
    """Return ``(value, unit)`` of an SVG length (unit ``""``, letters or ``%``), or None.

    Examples
    --------
    >>> split_length(" 20mm "), split_length("50%"), split_length("1" * 9 + "!")
    ((20.0, 'mm'), (50.0, '%'), None)
    """
    m = _LENGTH.fullmatch(text.strip(" \t\n\r\f"))
    return None if m is None else (float(m.group(1)), m.group(2))


def _fmt(value: float, unit: str = "") -> str:
    return f"{value!r}{unit}"


class _Refused(Exception):
    """An attribute that is neither its syntax nor short."""


def _finite(values: list[tuple[float, str]]) -> list[tuple[float, str]]:
    if not all(math.isfinite(v) for v, _ in values):
        raise _Refused("has a number that is not finite")
    return values


def _canon_length(text: str) -> str:
    parsed = split_length(text)
    if parsed is None:
        raise _Refused("not a length")
    return _fmt(*_finite([parsed])[0])


def _canon_points(text: str) -> str:
    values = numbers(text)
    if values is None:
        raise _Refused("not a list of numbers")
    flat = [v for v, _ in _finite(values)]
    # An odd number is an error SVG renders up to the last pair: drop the lone number.
    return " ".join(f"{flat[k]!r},{flat[k + 1]!r}" for k in range(0, len(flat) - 1, 2))


def _canon_view_box(text: str) -> str:
    values = numbers(text)
    if values is None:
        raise _Refused("not a list of numbers")
    return " ".join(_fmt(v) for v, _ in _finite(values))


def _canon_transform(text: str) -> str:
    parts = []
    pos, end = 0, len(text)
    while True:
        m = _FUNCTION.match(text, pos)
        if m is None:
            break
        args = numbers(m.group(2), units=True)
        if args is None:
            raise _Refused("cannot be read")
        name = m.group(1).lower()
        if len(args) > 6 or any(unit not in _TRANSFORM_UNITS for _, unit in args):
            raise _Refused("cannot be read")  # matrix() has the most arguments: six
        if name in _TRANSFORMS and args:  # unknown or empty: ignored, as browsers do
            parts.append(f"{name}({' '.join(_fmt(v, u) for v, u in _finite(args))})")
        pos = m.end()
    if text[pos:end].strip(" \t\n\r\f,"):
        raise _Refused("cannot be read")
    return " ".join(parts)


_DRAWING = "LlHhVvCcSsQqTtAa"
# Every character path data may have; anything else makes it not path data.
_PATH_CHARACTERS = str.maketrans("", "", "0123456789.eE+- \t\n\r\f,MmZz" + _DRAWING)


@functools.lru_cache(maxsize=64)
def count_numbers(text: str) -> int:
    """Return how many numbers a text holds (one C pass; kept for the next caller).

    Examples
    --------
    >>> count_numbers("M0 0h1.5v-2e3z")
    4
    """
    return len(NUMBER.findall(text))


@functools.lru_cache(maxsize=64)
def path_segments(text: str) -> int | None:
    """Return at least how many segments path data draws, or None if it is not path data.

    Whole-text passes in C (``str.translate``, ``str.count``, one match per number):
    2 MB of path data is read in a fraction of a second, where a Python loop over its
    million numbers took seconds.  Each drawing command draws at least one segment,
    and each segment takes at most seven numbers (an arc's) beside the two of each
    explicit move.  Each segment ends at a new vertex (the last may close onto the
    start, the move's), so the count is a lower bound of the path's vertices.  Only
    the characters are checked; the grammar is left to svgelements, which reads path
    data one anchored token at a time up to its first error.

    Examples
    --------
    >>> path_segments("M0 0h1v1z"), path_segments("M0,0 L1,1 2,2 3,3"), path_segments("M0 0 x")
    (2, 1, None)
    """
    if text.translate(_PATH_CHARACTERS):
        return None
    letters = sum(text.count(c) for c in _DRAWING)
    if 7 * letters >= len(text):  # the numbers cannot give more (each takes a character)
        return letters
    moves = text.count("M") + text.count("m")
    return max(letters, (count_numbers(text) - 2 * moves) // 7)


def _canon_path(text: str) -> str:
    # svgelements reads path data with anchored matches, one token at a time (linear),
    # but only up to an error: path data that is not, and long, is refused.
    if path_segments(text) is None:
        raise _Refused("not path data")
    return text


_CANON: dict[str, Callable[[str], str]] = {
    **dict.fromkeys(_LENGTHS, _canon_length),
    "points": _canon_points,
    "viewBox": _canon_view_box,
    "transform": _canon_transform,
    "d": _canon_path,
    **dict.fromkeys(_WORDS, str),
}


def _canon(key: str, value: str, where: str) -> str:
    try:
        return _CANON[key](value)
    except _Refused as why:
        if len(value) <= MAX_RAW_ATTRIBUTE and "finite" not in str(why):
            return value  # short: svgelements and nipath read (or refuse) it quickly
        if key == "transform":
            what = f"has a transform that cannot be read: {_short(value)}"
            raise InputError(where, what) from None
        raise InputError(where, f"has {key}={_short(value)}: {why}") from None


def _declarations(style: str, where: str) -> str:
    """Keep the geometry declarations of a ``style`` text, each in canonical form.

    Split as svgelements splits them (on ``;``, then a single ``:``), so that what is
    kept is what it would have read.
    """
    kept = []
    for item in style.split(";"):
        pair = item.split(":")
        if len(pair) != 2:
            continue
        key, value = pair[0].strip(), pair[1].strip()
        if key in _CANON and key not in ("id", "href", _XLINK_HREF):
            kept.append(f"{key}:{_canon(key, value, where)}")
    return ";".join(kept)


def _sheet(text: str, where: str) -> str:
    """Return a ``<style>`` sheet as svgelements reads it, with geometry declarations only.

    Comments (``/* */`` and, as svgelements has it, ``//`` to the end of the line) are
    removed and rules split at braces by ``str.find``: linear whatever the text.
    """
    out: list[str] = []
    pos = 0
    plain: list[str] = []
    a = b = 0
    while True:
        # Searched again only once passed (-1: none left): one scan for each kind.
        if 0 <= a < pos or (a == 0 and pos == 0):
            a = text.find("/*", pos)
        if 0 <= b < pos or (b == 0 and pos == 0):
            b = text.find("//", pos)
        starts = [s for s in (a, b) if s >= 0]
        if not starts:
            plain.append(text[pos:])
            break
        start = min(starts)
        plain.append(text[pos:start])
        if start == a:
            close = text.find("*/", start + 2)
            pos = len(text) if close < 0 else close + 2
        else:
            close = text.find("\n", start + 2)
            pos = len(text) if close < 0 else close
    sheet = "".join(plain)
    pos = 0
    while True:
        brace = sheet.find("{", pos)
        if brace < 0:
            break
        close = sheet.find("}", brace + 1)
        if close < 0:
            break
        selector = sheet[pos:brace].strip()
        body = _declarations(sheet[brace + 1 : close], where)
        if selector and body:
            out.append(f"{selector}{{{body}}}")
        pos = close + 1
    return "\n".join(out)


def _label(node: ET.Element) -> str:
    tag = node.tag if isinstance(node.tag, str) else ""
    name = tag.rpartition("}")[2] if tag.startswith("{") else tag
    eid = node.get("id")
    shown = eid if eid is None or len(eid) <= 40 else eid[:40] + "..."
    return f"<{name} id={shown!r}>" if shown else f"<{name}> (no id)"


def canonical_document(root: ET.Element) -> None:
    """Rewrite every attribute svgelements would read in a canonical form, in place.

    Raises
    ------
    InputError
        For an attribute that is neither its syntax nor short, or a number that is not
        finite, naming the element.
    """
    for node in root.iter():
        if not isinstance(node.tag, str):
            continue
        where = f"{_WHERE} {_label(node)}"
        name = node.tag.rpartition("}")[2]
        attrib = {}
        for key, value in node.attrib.items():
            if name in ("text", "tspan") and key != "id":
                continue  # text is never an obstacle; its x and y may be lists
            if key == "style":
                value = _declarations(value, where)
            elif key in _CANON:
                value = _canon(key, value, where)
            else:
                continue  # paint, fonts, clipping, other namespaces: no geometry
            attrib[key] = value
        node.attrib.clear()
        node.attrib.update(attrib)
        if name == "style" and node.text:
            node.text = _sheet(node.text, where)
