"""The hostile corpus of issue 28: map texts and request bodies that once cost minutes.

Shared by the hostile tests, the reader time fuzz and ``bench/soak.py``.
"""

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'
RECT = '<rect width="1" height="1"/>'


def svg(body, root=""):
    return f"<svg {NS} {root}>{body}</svg>"


def svg_maps():
    """Hostile SVG documents by name, each under the 8 MB body limit."""
    digits = "1" * 30_000
    nested = '<g transform="scale(1.5)">' * 60 + RECT + "</g>" * 60
    uses = "".join(f'<g id="g{i}">' + f'<use href="#g{i - 1}"/>' * 10 + "</g>" for i in range(1, 9))
    return {
        "30 KB width": svg(RECT, f'width="{digits}x"'),
        "30 KB points": svg(f'<polygon points="{digits}!"/>'),
        "30 KB transform": svg(f'<rect transform="translate({digits}!)" width="1" height="1"/>'),
        "2 MB path h1v1": svg('<path d="M0 0' + "h1v1" * 500_000 + 'z"/>'),
        "100 KB comments in a sheet": svg(f"<style>{'/*' * 50_000}</style>{RECT}"),
        "100 KB of braces in a sheet": svg(f"<style>{'{' * 100_000}</style>{RECT}"),
        "60 nested scale(1.5)": svg(nested),
        "use bomb": svg(f'<defs><g id="g0">{RECT}</g>{uses}</defs><use href="#g8"/>'),
        "50 000 rects": svg(
            "".join(f'<rect x="{2 * k}" width="1" height="1"/>' for k in range(50_000))
        ),
        "deep groups": svg("<g>" * 63 + RECT + "</g>" * 63),
    }


def geojson_maps():
    """Hostile GeoJSON maps by name."""
    square = [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]
    many = [
        {
            "type": "Feature",
            "geometry": {"type": "Polygon", "coordinates": [[[x + 3 * k, y] for x, y in square]]},
        }
        for k in range(40_000)
    ]
    ring = [[float(k), float(k % 2)] for k in range(200_000)] + [[0.0, 0.0]]
    return {
        "40 000 features": {"type": "FeatureCollection", "features": many},
        "one 200 000-vertex ring": {
            "type": "FeatureCollection",
            "features": [
                {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}}
            ],
        },
        "deep nesting": {
            "type": "FeatureCollection",
            "features": [
                {
                    "type": "Feature",
                    "geometry": {"type": "Polygon", "coordinates": [[[[[[0, 0]]]]]]},
                }
            ],
        },
    }
