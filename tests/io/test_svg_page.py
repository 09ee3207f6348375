"""The page of an SVG map lands where the map reader puts the drawing's corners."""

import pytest

from nipath.io import load_svg_map
from nipath.io.svg_page import svg_page

ROOTS = [
    'width="200mm" height="120mm" viewBox="0 0 200 120"',
    'width="50mm" height="40mm" viewBox="10 -5 100 80"',
    'width="300" height="100" viewBox="0 0 150 50"',
    # a viewBox of another aspect: centred in the viewport (xMidYMid meet)
    'width="400" height="100" viewBox="0 0 100 100"',
    'width="400" height="100" viewBox="0 0 100 100" preserveAspectRatio="xMinYMax meet"',
    'viewBox="-20 -10 40 20"',
]


@pytest.mark.parametrize("attrs", ROOTS)
@pytest.mark.parametrize("units", ["user", "px", "mm"])
def test_the_page_is_where_a_rect_filling_the_viewbox_is_read(attrs, units):
    vb = [float(v) for v in attrs.split('viewBox="')[1].split('"')[0].split()]
    doc = (
        f'<svg xmlns="http://www.w3.org/2000/svg" {attrs}>'
        f'<rect x="{vb[0]}" y="{vb[1]}" width="{vb[2]}" height="{vb[3]}"/></svg>'
    )
    (ring,), _, _ = load_svg_map(doc, units=units)
    xs, ys = [p[0] for p in ring], [p[1] for p in ring]
    page = svg_page(doc, units=units)
    assert page == pytest.approx((min(xs), min(ys), max(xs), max(ys)), rel=1e-9, abs=1e-9)


def test_without_a_viewbox_the_page_is_width_by_height():
    doc = (
        '<svg xmlns="http://www.w3.org/2000/svg" width="30" height="20">'
        '<rect width="1" height="1"/></svg>'
    )
    assert svg_page(doc) == (0.0, 0.0, 30.0, 20.0)
    assert svg_page('<svg xmlns="http://www.w3.org/2000/svg"/>') is None
