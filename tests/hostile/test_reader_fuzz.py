"""The SVG and GeoJSON readers, fuzzed for time as well as for exceptions (issue 28).

Every generated document and every input of the hostile corpus is read, or refused
with an ``InputError``, within 1 s, with the service's default size limits (what a
worker reads with).  Any other exception is a bug.
"""

import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nipath import InputError
from nipath.io import load_geojson_map, load_svg_map
from tests.hostile.corpus import NS, geojson_maps, svg_maps

LIMITS = {"max_obstacles": 1600, "max_vertices": 10_000}
LIMIT_S = 1.0

# Text that backtracking patterns like: runs of digits, signs, dots, letters, brackets.
RUNS = st.tuples(st.sampled_from(list("1.-e ,(/*{:;x%#")), st.integers(0, 3000)).map(
    lambda p: p[0] * p[1]
)
NUMBER = st.one_of(
    st.integers(-1000, 1000).map(str),
    st.floats(-1e6, 1e6, allow_nan=False).map(repr),
    st.sampled_from(["1e400", "-0", ".5.5", "1e", "--1", "inf", "NaN", "+.e1"]),
)
TEXT = st.one_of(
    NUMBER,
    RUNS,
    st.lists(NUMBER, max_size=40).map(" ".join),
    st.text(st.sampled_from(list("0123456789.,-+eE MLHVCSQTAZmlhvcsqtaz()%")), max_size=400),
)
ATTRIBUTES = [
    "x", "y", "width", "height", "rx", "ry", "cx", "cy", "r", "points", "d", "transform",
    "viewBox", "style", "fill-rule", "display", "class", "preserveAspectRatio", "id",
]  # fmt: skip
TAGS = ["rect", "circle", "ellipse", "polygon", "polyline", "path", "g", "svg", "use", "line"]


def escape(text):
    return text.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")


@st.composite
def elements(draw, depth=0):
    tag = draw(st.sampled_from(TAGS))
    attrs = draw(st.dictionaries(st.sampled_from(ATTRIBUTES), TEXT, max_size=4))
    if tag == "use":
        attrs["href"] = "#" + draw(st.sampled_from(["a", "b", "c"]))
    inner = ""
    if tag in ("g", "svg") and depth < 3:
        inner = "".join(draw(st.lists(elements(depth + 1), max_size=3)))
    text = " ".join(f'{k}="{escape(v)}"' for k, v in attrs.items())
    return f"<{tag} {text}>{inner}</{tag}>"


@st.composite
def documents(draw):
    body = "".join(draw(st.lists(elements(), min_size=1, max_size=5)))
    sheet = draw(st.one_of(st.just(""), TEXT.map(lambda t: f"<style>{escape(t)}</style>")))
    root = draw(st.dictionaries(st.sampled_from(["width", "height", "viewBox"]), TEXT, max_size=2))
    attrs = " ".join(f'{k}="{escape(v)}"' for k, v in root.items())
    return f"<svg {NS} {attrs}>{sheet}{body}</svg>"


def timed(read, value):
    """Return the seconds ``read(value)`` took; it must answer or raise InputError."""
    t0 = time.perf_counter()
    try:
        read(value, **LIMITS)
    except InputError:
        pass
    return time.perf_counter() - t0


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(documents())
def test_generated_svg_documents_are_read_or_refused_within_a_second(text):
    assert timed(load_svg_map, text) < LIMIT_S


COORD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.text(max_size=5)
)
GEOMETRY = st.fixed_dictionaries(
    {
        "type": st.sampled_from(["Polygon", "MultiPolygon", "Point", "LineString", "x"]),
        "coordinates": st.recursive(
            st.lists(COORD, max_size=3), lambda c: st.lists(c, max_size=6), max_leaves=60
        ),
    }
)
FEATURE = st.fixed_dictionaries(
    {"type": st.just("Feature"), "geometry": st.one_of(GEOMETRY, st.none())},
    optional={"properties": st.dictionaries(st.text(max_size=5), st.text(max_size=5), max_size=3)},
)


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.lists(FEATURE, max_size=20))
def test_generated_geojson_maps_are_read_or_refused_within_a_second(features):
    fc = {"type": "FeatureCollection", "features": features}
    assert timed(load_geojson_map, fc) < LIMIT_S


def best_of_three(read, value):
    return min(timed(read, value) for _ in range(3))


def test_the_hostile_corpus_is_read_or_refused_within_a_second():
    slow = {}
    for name, text in svg_maps().items():
        if (seconds := best_of_three(load_svg_map, text)) >= LIMIT_S:
            slow[name] = seconds
    for name, fc in geojson_maps().items():
        if (seconds := best_of_three(load_geojson_map, fc)) >= LIMIT_S:
            slow[name] = seconds
    assert not slow, slow
