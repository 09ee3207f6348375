"""SVG maps: where obstacles end up, planning through them, and hostile documents."""

import math
import time

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

import nipath
from nipath import InputError
from nipath.io import load_svg_map

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"'


def doc(body, root=""):
    return f"<svg {NS} {root}>{body}</svg>"


def polys(text, **kw):
    obstacles, names, _ = load_svg_map(text, **kw)
    return [np.array(o) for o in obstacles], names


def same_ring(got, want, tol=1e-6):
    a, b = Polygon(got), Polygon(want)
    return a.symmetric_difference(b).area <= tol * max(b.area, 1.0)


def test_translated_inkscape_layer():
    text = doc(
        '<g inkscape:groupmode="layer" id="layer1" transform="translate(10,5)">'
        '<rect id="r" x="1" y="2" width="3" height="4"/></g>'
    )
    (got,), names = polys(text)
    assert same_ring(got, [[11, 7], [14, 7], [14, 11], [11, 11]])
    assert names == ["map.svg <rect id='r'>"]


def test_rotated_rect_and_nested_groups():
    text = doc(
        '<g transform="translate(100,0)"><g transform="scale(2)">'
        '<rect id="r" x="0" y="0" width="10" height="10" transform="rotate(90)"/></g></g>'
    )
    (got,), _ = polys(text)
    # rotate(90) maps (x, y) -> (-y, x); then scale 2; then +100 in x
    assert same_ring(got, [[100, 0], [100, 20], [80, 20], [80, 0]])


def test_relative_path_commands_and_hv():
    text = doc('<path id="p" d="m 10,10 h 5 v 5 l -5,0 z M 30 30 H 40 V 40 H 30 Z"/>')
    got, names = polys(text)
    assert len(got) == 2
    assert same_ring(got[0], [[10, 10], [15, 10], [15, 15], [10, 15]])
    assert same_ring(got[1], [[30, 30], [40, 30], [40, 40], [30, 40]])
    assert names[0].endswith("subpath 0")


def test_mm_units_with_viewbox():
    text = doc(
        '<rect id="r" x="10" y="10" width="20" height="5"/>',
        'width="210mm" height="297mm" viewBox="0 0 210 297"',
    )
    (user,), _ = polys(text)
    assert same_ring(user, [[10, 10], [30, 10], [30, 15], [10, 15]])
    (px,), _ = polys(text, units="px")
    k = 96 / 25.4
    # svgelements rounds its mm -> px factor to 7 digits
    want = [[10 * k, 10 * k], [30 * k, 10 * k], [30 * k, 15 * k], [10 * k, 15 * k]]
    assert same_ring(px, want, tol=1e-4)
    (mm,), _ = polys(text, units="mm")
    assert same_ring(mm, user, tol=1e-4)


def test_curves_are_flattened_to_contain_the_true_shape():
    text = doc(
        '<circle id="c" cx="50" cy="50" r="10"/><path id="q" d="M 0 0 Q 10 20 20 0 Z"/>',
        'viewBox="0 0 100 100"',
    )
    (circle, bump), _ = polys(text, tolerance=0.05)
    poly = Polygon(circle)
    angles = np.linspace(0, 2 * np.pi, 2000)
    on_circle = [Point(50 + 10 * math.cos(a), 50 + 10 * math.sin(a)) for a in angles]
    assert all(poly.buffer(1e-9).contains(p) for p in on_circle)
    assert poly.area == pytest.approx(math.pi * 100, rel=0.02)
    t = np.linspace(0, 1, 500)
    curve = np.stack([20 * t, 40 * t * (1 - t)], axis=1)  # the quadratic through (10, 20)
    assert all(Polygon(bump).buffer(1e-9).contains(Point(p)) for p in curve)


def test_hidden_layers_defs_and_metadata_are_skipped():
    text = doc(
        '<defs><rect id="tpl" width="5" height="5"/></defs>'
        '<g style="display:none"><rect id="hidden" width="5" height="5"/></g>'
        '<rect id="hidden2" width="5" height="5" display="none"/>'
        '<rect id="kept" x="20" y="20" width="5" height="5"/>'
    )
    _got, names = polys(text)
    assert names == ["map.svg <rect id='kept'>"]


def test_polygon_and_closed_polyline():
    text = doc(
        '<polygon id="a" points="0,0 4,0 2,3"/><polyline id="b" points="10,0 14,0 12,3 10,0"/>'
    )
    got, _ = polys(text)
    assert len(got) == 2 and same_ring(got[1], [[10, 0], [14, 0], [12, 3]])


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ('<polyline id="open" points="0,0 4,0 2,3"/>', "<polyline id='open'> has an open"),
        ('<path id="p" d="M 0 0 L 5 0 L 5 5"/>', "<path id='p'> has an open"),
        ('<line id="l" x1="0" y1="0" x2="5" y2="5"/>', "<line id='l'> is a line"),
        ('<text x="1" y="1">only text</text>', "no usable obstacle"),
        ('<polygon id="flat" points="0,0 1,1 2,2"/>', "zero area"),
        # A hole cut by the fill rule was filled, and a robot in it refused as inside.
        (
            '<path id="yard" style="fill-rule:evenodd" '
            'd="M 10,5 H 30 V 25 H 10 Z M 12,7 H 28 V 23 H 12 Z"/>',
            "subpath 1 lies inside subpath 0 and cuts a hole in it (fill-rule evenodd)",
        ),
        (
            '<path id="yard" d="M 10,5 H 30 V 25 H 10 Z M 12,7 V 23 H 28 V 7 Z"/>',
            "subpath 1 lies inside subpath 0 and cuts a hole in it (fill-rule nonzero)",
        ),
        # Once a bare "IndexError: list index out of range" of the whole document.
        (
            '<rect id="shelf-3" width="2" height="2" transform="rotate(abc)"/>',
            "<rect id='shelf-3'>: has a transform that cannot be read: 'rotate(abc)'",
        ),
        (
            '<g id="layer" transform="matrix(1 0 0 1 2)"><rect width="2" height="2"/></g>',
            "<g id='layer'>: has a transform that cannot be read",
        ),
    ],
)
def test_unusable_documents_name_the_element(body, words):
    text = doc(body)
    req = {
        "map": {"svg": text},
        "robots": [{"id": "r", "source": [-5, -5], "destination": [-9, -9]}],
    }
    with pytest.raises(InputError) as err:
        nipath.plan_json(req)
    assert words in str(err.value)


def test_planning_through_an_svg_map_verifies_against_the_intended_polygons():
    text = doc(
        '<g transform="translate(40,20)"><rect id="a" width="20" height="20"/></g>'
        '<rect id="b" x="20" y="0" width="10" height="10" transform="rotate(30 25 5)"/>'
        '<circle id="c" cx="75" cy="40" r="6"/>',
        'width="100mm" viewBox="0 0 100 60"',
    )
    robots = [
        {"id": "a", "source": [5, 30], "destination": [95, 30]},
        {"id": "b", "source": [5, 55], "destination": [95, 55]},
    ]
    out = nipath.plan_json({"map": {"svg": text}, "robots": robots, "turning_radius": 2})
    assert out["summary"]["planned"] == 2 and out["summary"]["verified"]
    rot = [
        [
            25 + dx * math.cos(math.pi / 6) - dy * math.sin(math.pi / 6),
            5 + dx * math.sin(math.pi / 6) + dy * math.cos(math.pi / 6),
        ]
        for dx, dy in ((-5, -5), (5, -5), (5, 5), (-5, 5))
    ]
    circle = [[75 + 6 * math.cos(a), 40 + 6 * math.sin(a)] for a in np.linspace(0, 6.28, 400)]
    intended = {
        "map": {"obstacles": [[[40, 20], [60, 20], [60, 40], [40, 40]], rot, circle]},
        "robots": robots,
        "turning_radius": 2,
    }
    assert nipath.verify(intended, out).ok


@pytest.mark.parametrize(
    "text",
    [
        '<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;">'
        '<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;">]><svg xmlns="http://www.w3.org/2000/svg">'
        "<text>&lol3;</text></svg>",
        '<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>'
        '<svg xmlns="http://www.w3.org/2000/svg"><text>&xxe;</text></svg>',
        '<?xml version="1.0"?><!DOCTYPE svg SYSTEM "http://127.0.0.1:9/evil.dtd">'
        '<svg xmlns="http://www.w3.org/2000/svg"><rect width="1" height="1"/></svg>',
    ],
)
def test_entity_bombs_and_external_entities_are_refused_quickly(text):
    t = time.perf_counter()
    with pytest.raises(InputError, match="refused"):
        load_svg_map(text)
    assert time.perf_counter() - t < 2.0


def test_huge_document_is_refused_before_parsing():
    text = doc('<rect width="1" height="1"/>' + "<!-- pad -->" * (2 * 1024 * 1024))
    assert len(text) > 20 * 1024 * 1024
    t = time.perf_counter()
    with pytest.raises(InputError, match="larger than"):
        load_svg_map(text)
    assert time.perf_counter() - t < 2.0


def test_deeply_nested_groups_are_refused():
    text = doc("<g>" * 5000 + '<rect width="1" height="1"/>' + "</g>" * 5000)
    with pytest.raises(InputError, match="deeper than"):
        load_svg_map(text)


def test_not_xml_and_not_svg():
    with pytest.raises(InputError, match="well-formed"):
        load_svg_map("<svg")
    with pytest.raises(InputError, match="not <svg>"):
        load_svg_map("<html/>")


@pytest.mark.parametrize(
    ("width", "user"),
    [("1in", 96), ("72pt", 96), ("2.54cm", 96), ("25.4mm", 96), ("96px", 96), ("96", 96)],
)
def test_element_lengths_with_units(width, user):
    (got,), _ = polys(doc(f'<rect id="r" width="{width}" height="10"/>'))
    assert got[:, 0].max() == pytest.approx(user, rel=1e-5)


def test_cubic_and_arc_commands_are_contained():
    text = doc(
        '<path id="c" d="M 0 0 C 0 20 20 20 20 0 Z"/><path id="a" d="M 40 0 A 10 10 0 0 1 60 0 Z"/>'
    )
    (cubic, arc), _ = polys(text, tolerance=0.02)
    t = np.linspace(0, 1, 400)[:, None]
    p0, p1, p2, p3 = (np.array(p, float) for p in ([0, 0], [0, 20], [20, 20], [20, 0]))
    curve = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
    assert all(Polygon(cubic).buffer(1e-9).contains(Point(p)) for p in curve)
    poly = Polygon(arc)
    side = -1.0 if poly.centroid.y < 0 else 1.0  # which way the sweep flag bent it
    semicircle = [
        Point(50 + 10 * math.cos(a), side * 10 * math.sin(a)) for a in np.linspace(0, np.pi, 200)
    ]
    assert all(poly.buffer(1e-9).contains(p) for p in semicircle)
    assert poly.area == pytest.approx(math.pi * 50, rel=0.02)


def _affine(name):
    """The 2 x 3 matrix of an SVG transform list (only what the tests below use)."""
    out = np.eye(3)
    for op, args in __import__("re").findall(r"(\w+)\(([^)]*)\)", name):
        v = [float(x) for x in args.replace(",", " ").split()]
        if op == "skewX":
            m = np.array([[1, math.tan(math.radians(v[0])), 0], [0, 1, 0], [0, 0, 1]])
        elif op == "skewY":
            m = np.array([[1, 0, 0], [math.tan(math.radians(v[0])), 1, 0], [0, 0, 1]])
        elif op == "scale":
            m = np.diag([v[0], v[-1], 1.0])
        elif op == "rotate":
            c, s_ = math.cos(math.radians(v[0])), math.sin(math.radians(v[0]))
            m = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
        else:
            raise AssertionError(op)
        out = out @ m
    return out


@pytest.mark.parametrize(
    "transform", ["skewX(40)", "skewY(30)", "scale(2,1) rotate(30)", "rotate(30) scale(2,1)"]
)
@pytest.mark.parametrize(
    "shape",
    [
        '<circle cx="5" cy="0" r="2"',
        '<ellipse cx="5" cy="0" rx="2" ry="2"',
        '<path d="M 3,0 A 2,2 0 1,0 7,0 A 2,2 0 1,0 3,0 Z"',
    ],
)
def test_curves_under_a_skew_or_stretch_contain_the_drawn_shape(shape, transform):
    # svgelements' own arcs under such transforms lost up to 16 % of the shape, and a
    # robot drove through the rest with the plan certified (stress run 2).
    (ring,), _ = polys(doc(f'{shape} transform="{transform}"/>'), tolerance=0.01)
    a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    drawn = np.c_[5 + 2 * np.cos(a), 2 * np.sin(a), np.ones(len(a))] @ _affine(transform).T
    poly = Polygon(ring).buffer(1e-9)
    assert all(poly.contains(Point(p)) for p in drawn[:, :2])
    assert Polygon(ring).area == pytest.approx(Polygon(drawn[:, :2]).area, rel=0.02)


def test_a_curved_path_that_crosses_itself_fills_both_lobes():
    # Buffered as a polygon, a figure 8 kept one lobe and a robot drove through the
    # other, certified (stress run 2).  Everything the path encloses is the obstacle.
    text = doc('<path id="s" d="M0,0 Q 5,10 10,0 Q 15,-10 20,0 z"/>')
    rings, _ = polys(text)
    region = shapely.unary_union([Polygon(r) for r in rings])
    for lobe in ((5, 2), (15, -2)):
        assert region.contains(Point(lobe))
    body = {
        "map": {"svg": text, "bounds": [-10, -10, 30, 10]},
        "robots": [{"id": "a", "source": [15, -8], "destination": [15, 8]}],
    }
    out = nipath.plan_json(body)
    assert out["summary"]["planned"] == 1 and out["summary"]["verified"]
    path = shapely.LineString(out["features"][0]["geometry"]["coordinates"])
    assert not path.intersects(Point(15, -2).buffer(1))


@pytest.mark.parametrize(
    "shape",
    [
        # A rounded rect whose radius is just over half its height (clamped), and a
        # circle of relative cubics: flattening makes them touch themselves.
        '<rect x="-9.36755" y="10.3009" width="8.74318" height="0.589777" rx="0.3"/>',
        '<path d="M 1,0.1 c 0,0.5523 -0.4477,1 -1,1 c -0.5523,0 -1,-0.4477 -1,-1 '
        'c 0,-0.5523 0.4477,-1 1,-1 c 0.5523,0 1,0.4477 1,1 z"/>',
    ],
)
def test_curved_shapes_that_flatten_onto_themselves_still_load(shape):
    rings, _ = polys(doc(shape))
    assert rings and all(Polygon(r).is_valid and Polygon(r).area > 0 for r in rings)


FIXTURES = {
    "translated layer": (
        '<g inkscape:groupmode="layer" transform="translate(40,20)">'
        '<rect id="r" width="20" height="20"/></g>',
        "",
        [[[40, 20], [60, 20], [60, 40], [40, 40]]],
    ),
    "rotated rect": (
        '<rect id="r" x="40" y="20" width="20" height="20" transform="rotate(45 50 30)"/>',
        "",
        [[[50, 30 - 14.1421356], [64.1421356, 30], [50, 44.1421356], [35.8578644, 30]]],
    ),
    "relative path": (
        '<path id="p" d="m 40,20 h 20 v 20 h -20 z"/>',
        "",
        [[[40, 20], [60, 20], [60, 40], [40, 40]]],
    ),
    "mm with viewBox": (
        '<rect id="r" x="40" y="20" width="20" height="20"/>',
        'width="100mm" height="60mm" viewBox="0 0 100 60"',
        [[[40, 20], [60, 20], [60, 40], [40, 40]]],
    ),
    "curved path": (
        '<path id="q" d="M 40 40 Q 50 10 60 40 Z"/>',
        "",
        [[[40 + 20 * s, 40 - 60 * s * (1 - s)] for s in np.linspace(0, 1, 60)]],
    ),
    "hidden layer": (
        '<g style="display:none"><rect width="100" height="60"/></g>'
        '<rect id="r" x="40" y="20" width="20" height="20"/>',
        "",
        [[[40, 20], [60, 20], [60, 40], [40, 40]]],
    ),
}


@pytest.mark.parametrize("name", list(FIXTURES))
def test_planning_through_each_fixture_verifies_against_the_intended_polygons(name):
    body, root, intended = FIXTURES[name]
    robots = [
        {"id": "a", "source": [5, 30], "destination": [95, 30]},
        {"id": "b", "source": [5, 5], "destination": [95, 8]},
    ]
    out = nipath.plan_json(
        {
            "map": {"svg": doc(body, root), "bounds": [0, 0, 100, 60]},
            "robots": robots,
            "turning_radius": 2,
        }
    )
    assert out["summary"]["verified"] and out["summary"]["planned"] >= 1
    intended_request = {
        "map": {"obstacles": [np.asarray(p).tolist() for p in intended], "bounds": [0, 0, 100, 60]},
        "robots": robots,
        "turning_radius": 2,
    }
    assert nipath.verify(intended_request, out).ok


def test_a_subpath_inside_another_wound_the_same_way_is_filled_not_a_hole():
    # Under nonzero, an inner subpath wound like the outer one adds material: no hole,
    # and the shape is the outer one.
    got, _ = polys(doc('<path id="solid" d="M 10,5 H 30 V 25 H 10 Z M 12,7 H 28 V 23 H 12 Z"/>'))
    assert Polygon(got[0]).area == pytest.approx(400.0)
