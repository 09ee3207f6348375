"""Hostile maps (issue 10, items 2 and 4): bounded work, and an InputError naming the element.

Each test reproduces one finding of the hostile review against the library, which is
what every service worker runs.
"""

import time

import numpy as np
import pytest

import nipath
from nipath import InputError
from nipath.io import load_geojson_map, load_svg_map

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def doc(body, root=""):
    return f"<svg {NS} {root}>{body}</svg>"


def use_bomb(levels=8, fan=10):
    """Eight nested groups, each with ten <use> of the one below: 10**8 rects (2.2 KB)."""
    parts = ['<g id="g0"><rect width="1" height="1"/></g>']
    for i in range(1, levels + 1):
        uses = "".join(f'<use xlink:href="#g{i - 1}"/>' for _ in range(fan))
        parts.append(f'<g id="g{i}">{uses}</g>')
    return doc(f"<defs>{''.join(parts)}</defs><use xlink:href='#g{levels}'/>")


def test_use_bomb_is_refused_before_expansion():
    text = use_bomb()
    assert len(text) < 3000
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"expands to more than \d+ <use> instances"):
        load_svg_map(text)
    # Refused from a linear count: nowhere near the minutes the expansion took.
    assert time.perf_counter() - t0 < 5


def test_small_use_trees_still_expand():
    obstacles, _, _ = load_svg_map(use_bomb(levels=2, fan=3).replace('width="1"', 'width="0.5"'))
    assert len(obstacles) == 9  # every instance at the same place: merged by make_problem


def test_elements_after_expansion_are_capped():
    rects = "".join(f'<rect x="{2 * k}" width="1" height="1"/>' for k in range(100))
    text = doc(f'<defs><g id="row">{rects}</g></defs>' + '<use xlink:href="#row"/>' * 600)
    with pytest.raises(InputError, match="expands to more than 50000 elements"):
        load_svg_map(text)


def test_path_values_after_expansion_are_capped():
    d = "M0 0 " + " ".join(f"L{k} {k % 2}" for k in range(1, 20_000)) + " Z"
    text = doc(f'<defs><path id="p" d="{d}"/></defs>' + '<use xlink:href="#p"/>' * 60)
    with pytest.raises(InputError, match="numbers in d and points"):
        load_svg_map(text)


def test_a_use_cycle_is_refused():
    with pytest.raises(InputError, match="refers to itself"):
        load_svg_map(doc('<g id="g"><rect width="1" height="1"/><use href="#g"/></g>'))


@pytest.mark.parametrize(
    ("body", "element"),
    [
        ('<circle id="c" r="1e300"/>', "<circle id='c'>"),
        ('<path id="p" d="M0 0 Q 1 1e200 2 0 Z"/>', "<path id='p'>"),
        ('<rect id="r" width="1" height="1" transform="scale(1e300)"/>', "<rect id='r'>"),
    ],
)
def test_huge_numbers_are_input_errors_naming_the_element(body, element):
    request = {
        "map": {"svg": doc(body)},
        "robots": [{"id": "a", "source": [-5, -5], "destination": [-9, -9]}],
    }
    with pytest.raises(InputError) as err:
        nipath.plan_json(request)
    assert element in err.value.location and "finite" in err.value.message


def test_a_root_that_only_ends_in_svg_is_refused():
    with pytest.raises(InputError, match="root element"):
        load_svg_map(f"<notsvg {NS}/>")
    with pytest.raises(InputError, match="root element"):
        load_svg_map('<svg xmlns="http://example.com/not-svg"><rect width="1" height="1"/></svg>')


@pytest.mark.parametrize("template", ["symbol", "mask", "marker", "clipPath", "pattern"])
def test_template_contents_are_not_obstacles_unless_used(template):
    body = (
        f'<g><{template} id="t"><rect id="inside" width="1" height="1"/></{template}></g>'
        '<rect id="kept" x="5" width="1" height="1"/>'
    )
    _, names, _ = load_svg_map(doc(body))
    assert names == ["map.svg <rect id='kept'>"]


def test_a_used_symbol_is_an_obstacle_where_it_is_used():
    body = (
        '<g transform="translate(100,100)"><symbol id="s"><rect id="in" width="1" height="1"/>'
        '</symbol></g><use xlink:href="#s" x="10"/>'
    )
    (ring,), names, _ = load_svg_map(doc(body))
    assert names == ["map.svg <rect id='in'>"]
    # At the <use>, not under the transform of the group the symbol was written in.
    assert np.allclose(np.min(ring, axis=0), [10, 0]) and np.allclose(np.max(ring, axis=0), [11, 1])


@pytest.mark.parametrize(
    ("root", "units", "x0"),
    [
        # The nested viewport is 100 wide at x=100 and shows 10 units: a scale of 10.
        ("", "user", 110.0),
        ('viewBox="0 0 1000 1000"', "user", 110.0),
        ('width="1000" height="1000"', "px", 110.0),
        # The root maps 2000 user units onto 1000 px: everything halves.
        ('width="1000" height="1000" viewBox="0 0 2000 2000"', "px", 55.0),
    ],
)
def test_nested_svg_viewports(root, units, x0):
    body = (
        '<svg x="100" width="100" height="100" viewBox="0 0 10 10">'
        '<rect id="r" x="1" width="1" height="1"/></svg>'
    )
    (ring,), _, _ = load_svg_map(doc(body, root), units=units)
    assert np.min(ring, axis=0)[0] == pytest.approx(x0)


def test_nested_svg_width_in_percent_of_the_root_viewbox():
    body = '<svg x="100" width="50%" viewBox="0 0 10 10"><rect id="r" width="1" height="1"/></svg>'
    (ring,), _, _ = load_svg_map(doc(body, 'viewBox="0 0 200 200"'))
    # 50 % of the root's 200 user units shows 10 units: a scale of 10 from x = 100; the
    # height is 100 % (200), so the square viewBox is centred: y starts at 50.
    assert np.allclose(np.min(ring, axis=0), [100, 50]) and np.allclose(
        np.max(ring, axis=0), [110, 60]
    )


def test_geojson_limits_stop_at_the_first_excess():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    features = [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [square]}}
        for _ in range(50_000)
    ]
    fc = {"type": "FeatureCollection", "features": features}
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="more than 100 obstacles"):
        load_geojson_map(fc, max_obstacles=100)
    with pytest.raises(InputError, match="more than 1000 vertices"):
        load_geojson_map(fc, max_vertices=1000)
    assert time.perf_counter() - t0 < 1  # the 50 000 features are never all read


def test_svg_limits_stop_at_the_first_excess():
    rects = "".join(f'<rect x="{2 * k}" width="1" height="1"/>' for k in range(200))
    with pytest.raises(InputError, match="more than 10 obstacles"):
        load_svg_map(doc(rects), max_obstacles=10)


@pytest.mark.parametrize("bad", [float("nan"), 1e300, "1"])
def test_geojson_coordinates_are_checked_naming_the_feature(bad):
    ring = [[0, 0], [bad, 0], [1, 1]]
    fc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "id": "rack",
                "geometry": {"type": "Polygon", "coordinates": [ring]},
            }
        ],
    }
    with pytest.raises(InputError) as err:
        load_geojson_map(fc)
    assert err.value.location == "map.features[0] (id 'rack')"


@pytest.mark.parametrize(
    ("use", "low", "high"),
    [
        # The symbol shows 10 x 10 units; the <use> gives it 50 x 50 at (100, 0).
        ('x="100" width="50" height="50"', [100, 0], [105, 5]),
        # A wide viewport: the square viewBox is centred (xMidYMid meet).
        ('width="100" height="50"', [25, 0], [30, 5]),
        # No size: 100 % of the root viewBox (200 x 200), a scale of 20.
        ("", [0, 0], [20, 20]),
    ],
)
def test_a_symbol_with_a_viewbox_takes_the_size_of_its_use(use, low, high):
    body = (
        '<defs><symbol id="s" viewBox="0 0 10 10"><rect id="r" width="1" height="1"/></symbol>'
        f'</defs><use xlink:href="#s" {use}/>'
    )
    (ring,), names, _ = load_svg_map(doc(body, 'viewBox="0 0 200 200"'))
    assert names == ["map.svg <rect id='r'>"]
    assert np.allclose(np.min(ring, axis=0), low) and np.allclose(np.max(ring, axis=0), high)
