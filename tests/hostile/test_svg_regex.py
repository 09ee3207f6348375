"""Regular-expression bombs in every attribute the SVG reader parses (issue 28, item 1).

A 30 KB ``width`` of digits made ``POST /map`` take 27 s on the event loop (the length
pattern split the digits in every way), and 10 KB of digits in ``points`` ran for
minutes inside svgelements.  Each case here is 10 000 or 100 000 characters of text
made to backtrack, and must be read or refused by name within 100 ms.
"""

import time

import pytest

from nipath import InputError
from nipath.io import load_svg_map

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'
LIMIT_S = 0.1


def payloads(n):
    """Texts that make a backtracking pattern try many ways, each ``n`` characters long."""
    return {
        "digits then junk": "1" * (n - 1) + "!",
        "digits then e": "1" * (n - 1) + "e",
        "digits with a dot": "1" * (n // 2) + "." + "1" * (n // 2) + "x",
        "dots": "." * n,
        "signs": "-" * n,
        "exponents": "1e" * (n // 2),
        "spaces then junk": " " * (n - 1) + "x",
        "commas": "," * n,
        "open brackets": "(" * n,
        "letters then bracket": "a" * (n - 1) + "(",
        "function names": "scale(" * (n // 6),
        "urls": "url(" * (n // 4),
        "comments": "/*" * (n // 2),
        "braces": "{" * n,
        "colons": ":" * n,
        "pairs then junk": "1," * (n // 2 - 1) + "1!",
    }


# Where each attribute sits: "{v}" is replaced by the payload.
SLOTS = {
    "svg width": '<svg {ns} width="{v}"><rect width="1" height="1"/></svg>',
    "svg height": '<svg {ns} height="{v}"><rect width="1" height="1"/></svg>',
    "svg viewBox": '<svg {ns} viewBox="{v}"><rect width="1" height="1"/></svg>',
    "svg preserveAspectRatio": (
        '<svg {ns} viewBox="0 0 9 9" preserveAspectRatio="{v}"><rect width="1" height="1"/></svg>'
    ),
    "nested svg width": (
        '<svg {ns} viewBox="0 0 9 9"><svg width="{v}"><rect width="1" height="1"/></svg></svg>'
    ),
    "nested svg x": '<svg {ns}><svg x="{v}"><rect width="1" height="1"/></svg></svg>',
    "nested svg viewBox": '<svg {ns}><svg viewBox="{v}"><rect width="1" height="1"/></svg></svg>',
    "rect x": '<svg {ns}><rect x="{v}" width="1" height="1"/></svg>',
    "rect width": '<svg {ns}><rect width="{v}" height="1"/></svg>',
    "rect rx": '<svg {ns}><rect rx="{v}" width="1" height="1"/></svg>',
    "circle r": '<svg {ns}><circle r="{v}"/></svg>',
    "circle cx": '<svg {ns}><circle cx="{v}" r="1"/></svg>',
    "ellipse ry": '<svg {ns}><ellipse rx="1" ry="{v}"/></svg>',
    "line x2": '<svg {ns}><rect width="1" height="1"/><line x2="{v}"/></svg>',
    "polygon points": '<svg {ns}><polygon points="{v}"/></svg>',
    "polyline points": '<svg {ns}><polyline points="{v}"/></svg>',
    "path d": '<svg {ns}><path d="M0 0 L{v}"/></svg>',
    "path d start": '<svg {ns}><path d="{v}"/></svg>',
    "transform": '<svg {ns}><rect transform="{v}" width="1" height="1"/></svg>',
    "transform argument": (
        '<svg {ns}><rect transform="translate({v})" width="1" height="1"/></svg>'
    ),
    "group transform": '<svg {ns}><g transform="{v}"><rect width="1" height="1"/></g></svg>',
    "style": '<svg {ns}><rect style="{v}" width="1" height="1"/></svg>',
    "style value": '<svg {ns}><rect style="display:{v}" width="1" height="1"/></svg>',
    "style transform": '<svg {ns}><rect style="transform:{v}" width="1" height="1"/></svg>',
    "style sheet": '<svg {ns}><style>{v}</style><rect width="1" height="1"/></svg>',
    "style sheet rule": (
        '<svg {ns}><style>rect {{ display: {v} }}</style><rect width="1" height="1"/></svg>'
    ),
    "class": '<svg {ns}><style>.a{{}}</style><rect class="{v}" width="1" height="1"/></svg>',
    "id": '<svg {ns}><rect id="{v}" width="1" height="1"/></svg>',
    "fill-rule": '<svg {ns}><path fill-rule="{v}" d="M0 0h1v1z"/></svg>',
    "display": '<svg {ns}><rect display="{v}" width="1" height="1"/></svg>',
    "fill": '<svg {ns}><rect fill="rgb({v})" width="1" height="1"/></svg>',
    "clip-path": '<svg {ns}><rect clip-path="{v}" width="1" height="1"/></svg>',
    "font": '<svg {ns}><rect font="{v}" width="1em" height="1"/></svg>',
    "use href": '<svg {ns}><rect width="1" height="1"/><use xlink:href="#{v}"/></svg>',
    "use x": (
        '<svg {ns}><defs><rect id="s" width="1" height="1"/></defs><use href="#s" x="{v}"/></svg>'
    ),
    "symbol use width": (
        '<svg {ns}><defs><symbol id="s" viewBox="0 0 1 1"><rect width="1" height="1"/>'
        '</symbol></defs><use href="#s" width="{v}"/></svg>'
    ),
    "symbol viewBox": (
        '<svg {ns}><defs><symbol id="s" viewBox="{v}"><rect width="1" height="1"/>'
        '</symbol></defs><use href="#s" width="1" height="1"/></svg>'
    ),
    "text x": '<svg {ns}><rect width="1" height="1"/><text x="{v}">a</text></svg>',
}


def escape(text):
    return text.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")


def read_time(text):
    """Best of three: the reader's own time, not the other processes' on a shared core."""
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        try:
            load_svg_map(text)
        except InputError:
            pass
        best = min(best, time.perf_counter() - t0)
        if best < LIMIT_S:
            break
    return best


@pytest.mark.parametrize("n", [10_000, 100_000])
@pytest.mark.parametrize("slot", sorted(SLOTS))
def test_every_attribute_is_read_or_refused_in_linear_time(slot, n):
    slow = {}
    for name, value in payloads(n).items():
        text = SLOTS[slot].format(ns=NS, v=escape(value))
        seconds = read_time(text)
        if seconds > LIMIT_S:
            slow[name] = round(seconds, 3)
    assert not slow, f"{slot}: over {LIMIT_S} s: {slow}"


def test_a_long_length_that_is_not_one_is_refused_by_name():
    with pytest.raises(InputError) as err:
        load_svg_map(f'<svg {NS}><rect id="shelf" width="{"1" * 30_000}!" height="1"/></svg>')
    assert "<rect id='shelf'>" in err.value.location
    # The message shows the start of the text and its length, not 30 KB of digits.
    assert "(30001 characters)" in err.value.message and len(err.value.message) < 200


def test_long_numbers_that_are_numbers_still_read():
    x = "0." + "0" * 20_000 + "1"
    obstacles, _, _ = load_svg_map(f'<svg {NS}><rect x="{x}" width="2" height="3"/></svg>')
    assert obstacles == [[[0.0, 0.0], [2.0, 0.0], [2.0, 3.0], [0.0, 3.0]]]


def test_many_points_are_read_and_mean_what_they_did():
    pts = " ".join(f"{k},{(k * 7) % 13}" for k in range(20_000))
    text = f'<svg {NS}><polygon points="{pts} 20000,-50 0,-50"/></svg>'
    obstacles, _, _ = load_svg_map(text)
    assert len(obstacles[0]) == 20_002
    assert obstacles[0][:3] == [[0.0, 0.0], [1.0, 7.0], [2.0, 1.0]]


def test_style_sheets_keep_the_geometry_they_set():
    # display:none from a sheet (by class, id and tag) still hides; paint is dropped.
    text = (
        f"<svg {NS}><style>/* a comment {{ display: none }} */ .gone {{ display: none; fill: red }}"
        " #also { display:none } circle { fill: blue }</style>"
        '<rect class="gone" width="1" height="1"/><rect id="also" width="1" height="1"/>'
        '<circle cx="5" cy="5" r="1"/><rect x="9" width="1" height="1"/></svg>'
    )
    obstacles, names, _ = load_svg_map(text)
    assert len(obstacles) == 2
    assert "circle" in names[0] and "rect" in names[1]
