"""Fuzz: any SVG document or JSON request gives a plan or an InputError, never a crash.

The documents are drawn from a small SVG grammar (shapes, paths with every command,
transforms, groups, ``<use>``, nested ``<svg>``, templates) whose numbers include the
hostile ones: 0, negatives, 1e300, 1e-300, ``nan``, ``inf`` and garbage.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nipath
from nipath import InputError

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'

FUZZ = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

HOSTILE_NUMBERS = st.sampled_from(
    ["0", "-0", "1e300", "-1e300", "1e-300", "1e200", "1e16", "nan", "inf", "-inf", "1e", "--1"]
)
# Mostly ordinary numbers, so that most documents reach the geometry.
NUMBER = st.one_of(
    st.integers(1, 50).map(str),
    st.integers(-50, 50).map(str),
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda v: f"{v:.6g}"),
    st.integers(1, 9).map(lambda k: f"{k}e{k * 4}"),
    HOSTILE_NUMBERS,
)


@st.composite
def path_data(draw: st.DrawFn) -> str:
    parts = [f"M {draw(NUMBER)} {draw(NUMBER)}"]
    arity = {"L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7}
    for _ in range(draw(st.integers(0, 6))):
        cmd = draw(st.sampled_from([*arity, "Z", "M"]))
        n = 2 if cmd == "M" else arity.get(cmd, 0)
        if cmd == "A":
            args = [draw(NUMBER), draw(NUMBER), draw(NUMBER)]
            args += [draw(st.sampled_from(["0", "1", "2"])) for _ in range(2)]
            args += [draw(NUMBER), draw(NUMBER)]
        else:
            args = [draw(NUMBER) for _ in range(n)]
        if draw(st.booleans()):
            cmd = cmd.lower()
        parts.append(" ".join([cmd, *args]))
    if draw(st.booleans()):
        parts.append("Z")
    return " ".join(parts)


TRANSFORM = st.one_of(
    st.builds(lambda a, b: f"translate({a},{b})", NUMBER, NUMBER),
    st.builds(lambda a: f"scale({a})", NUMBER),
    st.builds(lambda a: f"rotate({a})", NUMBER),
    st.builds(lambda a: f"skewX({a})", NUMBER),
    st.builds(lambda *v: "matrix({},{},{},{},{},{})".format(*v), *[NUMBER] * 6),
    st.just("scale(1e300)"),
    st.just("bogus(1)"),
)


def attrs(draw: st.DrawFn, names: list[str]) -> str:
    out = [f'{n}="{draw(NUMBER)}"' for n in names if draw(st.integers(0, 4))]
    if draw(st.integers(0, 2)) == 0:
        out.append(f'transform="{draw(TRANSFORM)}"')
    return " ".join(out)


@st.composite
def shape(draw: st.DrawFn) -> str:
    kind = draw(st.sampled_from(["rect", "circle", "ellipse", "polygon", "polyline", "path"]))
    eid = f'id="e{draw(st.integers(0, 5))}"'
    if kind == "rect":
        return f"<rect {eid} {attrs(draw, ['x', 'y', 'width', 'height', 'rx'])}/>"
    if kind == "circle":
        return f"<circle {eid} {attrs(draw, ['cx', 'cy', 'r'])}/>"
    if kind == "ellipse":
        return f"<ellipse {eid} {attrs(draw, ['cx', 'cy', 'rx', 'ry'])}/>"
    if kind == "path":
        return f'<path {eid} d="{draw(path_data())}" {attrs(draw, [])}/>'
    points = " ".join(f"{draw(NUMBER)},{draw(NUMBER)}" for _ in range(draw(st.integers(0, 6))))
    return f'<{kind} {eid} points="{points}" {attrs(draw, [])}/>'


def _node(children: list[str], draw: st.DrawFn) -> str:
    kind = draw(st.sampled_from(["g", "svg", "symbol", "defs", "mask", "clipPath"]))
    extra = ""
    if kind == "svg":
        extra = attrs(draw, ["x", "y", "width", "height"])
        if draw(st.booleans()):
            extra += f' viewBox="{draw(NUMBER)} {draw(NUMBER)} {draw(NUMBER)} {draw(NUMBER)}"'
    elif kind == "g":
        extra = attrs(draw, [])
    gid = f'id="g{draw(st.integers(0, 5))}"'
    return f"<{kind} {gid} {extra}>{''.join(children)}</{kind}>"


@st.composite
def svg_document(draw: st.DrawFn) -> str:
    use = st.builds(
        lambda t, x: f'<use xlink:href="#{t}" x="{x}"/>',
        st.sampled_from(["e0", "e1", "g0", "g1", "g2", "nowhere"]),
        NUMBER,
    )
    leaf = st.one_of(shape(), use)
    tree = st.recursive(
        leaf.map(lambda s: [s]),
        lambda kids: st.lists(kids, min_size=1, max_size=3).map(
            lambda groups: [e for g in groups for e in g]
        ),
        max_leaves=8,
    )
    body = draw(tree)
    if draw(st.booleans()):
        body = [_node(body, draw)]
    root = ""
    if draw(st.booleans()):
        root = f'width="{draw(NUMBER)}" viewBox="0 0 {draw(NUMBER)} {draw(NUMBER)}"'
    return f"<svg {NS} {root}>{''.join(body)}</svg>"


REQUEST_ROBOTS = [{"id": "a", "source": [-500, -500], "destination": [-400, -500]}]


@FUZZ
@given(svg_document(), st.sampled_from(["user", "px", "mm"]))
def test_svg_documents_give_a_problem_or_an_input_error(text, units):
    request = {"map": {"svg": text, "units": units}, "robots": REQUEST_ROBOTS}
    try:
        problem = nipath.load_problem(request)
    except InputError as err:
        assert err.location.startswith("map") or err.location == "robots[0].source"
        return
    for poly in problem.obstacles:
        assert poly.shape[1] == 2 and all(math.isfinite(v) for v in poly.ravel())


HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e300, -1e300, 1e-300, 1e16, 1e15, 0.0, -0.0, -1]),
    st.just("1"),
    st.none(),
    st.booleans(),
    st.lists(st.integers(-3, 3), max_size=4),
)


@st.composite
def json_request(draw: st.DrawFn, hostile: bool = True) -> dict[str, object]:
    """A valid request (boxes, robots left and right of them), then a hostile mutation.

    Half the requests stay valid so that the planner and the verifier run; the other
    half get one field replaced by a hostile value, found by a path of keys and indexes.
    """
    obstacles = []
    for _ in range(draw(st.integers(0, 3))):
        x, y = draw(st.integers(-10, 10)), draw(st.integers(-10, 10))
        w, h = draw(st.integers(1, 5)), draw(st.integers(1, 5))
        obstacles.append([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
    robots = [
        {
            "id": f"r{i}",
            "source": [-20, 3 * i],
            "destination": [20, 3 * i + draw(st.integers(0, 2))],
        }
        for i in range(draw(st.integers(1, 3)))
    ]
    request: dict[str, object] = {"map": {"obstacles": obstacles}, "robots": robots}
    if draw(st.booleans()):
        request["map"]["bounds"] = [-30, -30, 30, 30]  # type: ignore[index]
    for key, values in (
        ("turning_radius", st.floats(0, 2)),
        ("robot_radius", st.floats(0, 0.5)),
        ("clearance", st.floats(0, 0.5)),
        ("max_attempts", st.integers(1, 5)),
        ("smoothing", st.sampled_from(["curvature", "thesis"])),
    ):
        if draw(st.booleans()):
            request[key] = draw(values)
    if hostile and draw(st.booleans()):
        mutate(draw, request)
    return request


def mutate(draw: st.DrawFn, node: object) -> None:
    """Replace one value somewhere inside ``node`` by a hostile one."""
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))  # type: ignore[arg-type]
        if not keys:
            return
        key = draw(st.sampled_from(keys))
        child = node[key]  # type: ignore[index]
        if isinstance(child, dict | list) and child and draw(st.integers(0, 3)):
            node = child
            continue
        node[key] = draw(HOSTILE)  # type: ignore[index]
        return


@st.composite
def geojson_request(draw: st.DrawFn) -> dict[str, object]:
    request = draw(json_request(hostile=False))
    obstacles = request.pop("map")["obstacles"]  # type: ignore[index]
    kind = draw(st.sampled_from(["Polygon", "MultiPolygon"]))
    features = [
        {
            "type": "Feature",
            "id": i,
            "properties": {},
            "geometry": {"type": kind, "coordinates": [ring] if kind == "Polygon" else [[ring]]},
        }
        for i, ring in enumerate(obstacles)
    ]
    request["map"] = {"type": "FeatureCollection", "features": features}
    if draw(st.booleans()):
        mutate(draw, request)
    return request


@FUZZ
@given(st.one_of(json_request(), geojson_request()))
def test_json_requests_give_a_plan_or_an_input_error(request):
    try:
        body = nipath.plan_json(request)
    except InputError:
        return
    assert body["summary"]["verified"] is True


# Found by the fuzz above: grow_obstacles divided by a zero reach or buffered by a
# non-finite distance for a tiny positive robot_radius (fixed in the planner core).
@pytest.mark.parametrize("radius", [1.7628888041388124e-74, 1e-305, 5e-324])
def test_tiny_robot_radius_is_a_plan_or_an_input_error(radius):
    request = {
        "map": {"obstacles": [[[-1, 5], [0, 5], [0, 10], [-1, 10]]]},
        "robots": [{"id": "r0", "source": [-20, 0], "destination": [20, 0]}],
        "robot_radius": radius,
        "clearance": 0.12689273872286946,
    }
    try:
        nipath.plan_json(request)
    except InputError:
        pass


@pytest.mark.parametrize(
    "body",
    [
        '<rect id="r" width="1" height="1" transform="matrix(1e300,0,0,1e300,0,0)"/>',
        '<circle id="c" r="1e300"/>',
        '<path id="p" d="M0 0 Q 1 1e200 2 0 Z"/>',
        '<ellipse id="e" rx="1e-300" ry="1e300"/>',
        '<rect id="r" width="1" height="1" transform="scale(0)"/>',
        '<path id="p" d="M 0 0 A 1e300 1e300 0 1 1 1 0 Z"/>',
        '<polygon id="p" points="0,0 nan,1 1,1"/>',
        '<rect id="r" width="1e16" height="1"/>',
    ],
)
def test_hostile_numbers_are_input_errors_naming_the_element(body):
    request = {"map": {"svg": f"<svg {NS}>{body}</svg>"}, "robots": REQUEST_ROBOTS}
    with pytest.raises(InputError) as err:
        nipath.load_problem(request)
    assert "id=" in str(err.value) or "no usable obstacle" in str(err.value)
