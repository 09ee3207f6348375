"""Pictures: they render in a real renderer, read the right way up, explain themselves,
and stay well-formed XML whatever the robot ids contain."""

import re
import struct
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nipath
from nipath.cli import demo_request, main
from nipath.render import REASON_TEXT, place_labels, reason_text, robot_colours

cairosvg = pytest.importorskip("cairosvg")

NS = "{http://www.w3.org/2000/svg}"


def png_of(svg_text):
    data = cairosvg.svg2png(bytestring=svg_text.encode())

    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    return data, width, height


def pixels(data):
    # the raw scanlines of the PNG (zlib inside IDAT chunks): enough to see ink
    chunks, pos = [], 8
    while pos < len(data):
        length = int.from_bytes(data[pos : pos + 4], "big")
        kind = data[pos + 4 : pos + 8]
        if kind == b"IDAT":
            chunks.append(data[pos + 8 : pos + 8 + length])
        pos += 12 + length
    return zlib.decompress(b"".join(chunks))


def texts(root, where=None):
    scope = root if where is None else root.find(f".//*[@id='{where}']")
    return [t.text or "" for t in scope.iter(f"{NS}text")]


def robot_group(root, rid):
    for g in root.iter(f"{NS}g"):
        if g.get("data-robot") == rid:
            return g
    raise AssertionError(f"no group for {rid!r}")


def centre_y(group, cls):
    el = next(e for e in group.iter() if e.get("class") == cls)
    if el.tag == f"{NS}circle":
        return float(el.get("cy"))
    return float(el.get("y")) + float(el.get("height")) / 2


TWO_ROBOTS = {
    "map": {"obstacles": [[[4, 4], [6, 4], [6, 6], [4, 6]]], "bounds": [0, 0, 10, 10]},
    "robots": [
        {"id": "low", "source": [1, 1], "destination": [9, 1]},
        {"id": "high", "source": [1, 9], "destination": [9, 9]},
    ],
}
SVG_MAP = (
    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
    '<rect x="4" y="4" width="2" height="2"/></svg>'
)


def test_demo_picture_renders_non_blank_at_declared_size():
    req = demo_request()
    out = nipath.plan_json(req)
    svg = nipath.render_svg(req, out)
    root = ET.fromstring(svg)
    declared = (int(root.get("width")), int(root.get("height")))
    data, width, height = png_of(svg)
    assert (width, height) == declared
    raw = np.frombuffer(pixels(data), dtype=np.uint8)
    # many distinct byte values: paths, obstacles, labels, not a blank page
    assert len(np.unique(raw)) > 20
    assert (raw < 200).mean() > 0.01
    planned = [f for f in out["features"] if f["properties"]["status"] == "planned"]
    routes = [p for p in root.iter(f"{NS}path") if p.get("class") == "route"]
    assert len(routes) == len(planned) == out["summary"]["planned"]


def test_json_maps_are_drawn_y_up_and_svg_maps_as_drawn():
    json_root = ET.fromstring(nipath.render_svg(TWO_ROBOTS, nipath.plan_json(TWO_ROBOTS)))
    # pixel y grows downward: the robot at y = 9 must sit above the one at y = 1
    assert centre_y(robot_group(json_root, "high"), "source") < centre_y(
        robot_group(json_root, "low"), "source"
    )
    svg_req = {**TWO_ROBOTS, "map": {"svg": SVG_MAP, "bounds": [0, 0, 10, 10]}}
    svg_root = ET.fromstring(nipath.render_svg(svg_req, nipath.plan_json(svg_req)))
    assert centre_y(robot_group(svg_root, "high"), "source") > centre_y(
        robot_group(svg_root, "low"), "source"
    )
    assert any("y (up)" in t for t in texts(json_root, "axes"))
    assert any("y (down" in t for t in texts(svg_root, "axes"))


def test_axes_ticks_are_in_map_units_and_increase_upward_for_y_up():
    root = ET.fromstring(nipath.render_svg(TWO_ROBOTS, nipath.plan_json(TWO_ROBOTS)))
    ticks = [
        (float(t.get("y")), float(t.text))
        for t in root.iter(f"{NS}text")
        if t.get("class") == "tick-y"
    ]
    assert len(ticks) >= 3
    assert {0.0, 10.0} <= {v for _, v in ticks}
    by_pixel = [v for _, v in sorted(ticks)]
    assert by_pixel == sorted(by_pixel, reverse=True)  # top of the picture = largest y


WALLED = {
    # a wall from bound to bound: "walled" cannot be planned, whatever the planner
    "map": {"obstacles": [[[4, 0], [6, 0], [6, 10], [4, 10]]], "bounds": [0, 0, 10, 10]},
    "robots": [
        {"id": "walled", "source": [1, 5], "destination": [9, 5]},
        {"id": "free", "source": [1, 1], "destination": [3, 1]},
    ],
}


def test_title_legend_and_discarded_reasons_in_words():
    req = WALLED
    out = nipath.plan_json(req)
    assert out["summary"]["discarded"] >= 1
    root = ET.fromstring(nipath.render_svg(req, out))
    s = out["summary"]
    title = root.find(".//*[@id='title']").text
    assert f"{s['planned']} / {s['robots']} robots planned" in title
    assert ("NOT verified" not in title) == s["verified"]
    legend = " ".join(texts(root, "legend"))
    for words in ("source", "destination", "last attempt", "discarded", "obstacle"):
        assert words in legend
    panel = " ".join(texts(root, "discarded"))
    for f in out["features"]:
        if f["properties"]["status"] == "discarded":
            assert f["id"] in panel
            assert reason_text(f["properties"]["reason"]) in panel
            assert f["properties"]["reason"] not in panel  # words, not the code


def discarded_everywhere(n):
    # a fabricated response: n discarded robots whose straight lines all cross at (5, 5)
    robots = []
    for i in range(n):
        a = np.pi * i / n
        robots.append(
            {
                "id": f"amr-{i}",
                "source": [5 + 4 * np.cos(a), 5 + 4 * np.sin(a)],
                "destination": [5 - 4 * np.cos(a), 5 - 4 * np.sin(a)],
            }
        )
    req = {"map": {"obstacles": [], "bounds": [0, 0, 10, 10]}, "robots": robots}
    reasons = list(REASON_TEXT)
    feats = [
        {
            "type": "Feature",
            "id": r["id"],
            "geometry": None,
            "properties": {"status": "discarded", "reason": reasons[i % len(reasons)]},
        }
        for i, r in enumerate(robots)
    ]
    resp = {"features": feats, "summary": {"robots": n, "planned": 0, "verified": True}}
    return req, resp


def boxes(root):
    # an independent, generous estimate of each text's extent (0.65 em per character)
    out = []
    for t in root.iter(f"{NS}text"):
        if t.get("class") not in ("label", "discarded-id", "discarded-reason"):
            continue
        size = 11.0 if t.get("class") == "label" else 12.0
        x, y = float(t.get("x")), float(t.get("y"))
        out.append((x, y - 0.8 * size, x + 0.55 * size * len(t.text), y, t.text))
    return out


def test_labels_never_overlap_even_when_straight_lines_cross():
    req, resp = discarded_everywhere(12)
    root = ET.fromstring(nipath.render_svg(req, resp))
    found = boxes(root)
    assert sum(t[-1].startswith("amr-") for t in found) >= 12  # panel ids at least
    for i, a in enumerate(found):
        for b in found[i + 1 :]:
            overlap = a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]
            assert not overlap, (a[-1], b[-1])
    # every reason is said in words in the side panel, none as a raw code
    panel = " ".join(texts(root, "discarded"))
    for words in REASON_TEXT.values():
        assert words.split()[0] in panel
    assert "no_path" not in panel and "attempts_exhausted" not in panel


def test_panel_grows_the_picture_instead_of_overlapping():
    req, resp = discarded_everywhere(40)
    svg = nipath.render_svg(req, resp)
    root = ET.fromstring(svg)
    last = max(float(t.get("y")) for t in root.iter(f"{NS}text"))
    assert float(root.get("height")) > last
    _, _, height = png_of(svg)
    assert height == int(root.get("height"))


def test_footprint_band_is_the_robot_radius_in_pixels():
    req = {
        "map": {"obstacles": [], "bounds": [-2, -5, 12, 5]},
        "robots": [{"id": "r", "source": [0, 0], "destination": [10, 0]}],
        "robot_radius": 0.5,
        "clearance": 0.4,
    }
    out = nipath.plan_json(req)
    assert out["features"][0]["properties"]["status"] == "planned"
    root = ET.fromstring(nipath.render_svg(req, out))
    g = robot_group(root, "r")
    src = next(e for e in g.iter() if e.get("class") == "source")
    dst = next(e for e in g.iter() if e.get("class") == "destination")
    px_per_unit = (float(dst.get("x")) + float(dst.get("width")) / 2 - float(src.get("cx"))) / 10.0
    band = next(e for e in g.iter() if e.get("class") == "footprint")
    corridor = next(e for e in g.iter() if e.get("class") == "corridor")
    assert float(band.get("stroke-width")) == pytest.approx(2 * 0.5 * px_per_unit, rel=1e-2)
    assert float(corridor.get("stroke-width")) == pytest.approx(
        2 * (0.5 + 0.2) * px_per_unit, rel=1e-2
    )
    assert "robot radius 0.5" in " ".join(texts(root, "legend"))


def test_no_footprint_band_for_point_robots():
    root = ET.fromstring(nipath.render_svg(TWO_ROBOTS, nipath.plan_json(TWO_ROBOTS)))
    classes = {e.get("class") for e in root.iter()}
    assert "route" in classes
    assert "footprint" not in classes and "corridor" not in classes


def route_colours(root):
    return {
        g.get("data-robot"): next(e for e in g.iter() if e.get("class") == "route").get("stroke")
        for g in root.iter(f"{NS}g")
        if "planned" in (g.get("class") or "").split()
    }


def test_every_robot_has_its_own_colour_and_the_key_gives_its_wave():
    req = {
        "map": {"obstacles": [], "bounds": [0, 0, 10, 10]},
        "robots": [
            {"id": f"r{i}", "source": [1, 1 + 2 * i], "destination": [9, 1 + 2 * i]}
            for i in range(3)
        ],
    }
    out = nipath.plan_json(req)
    for f, wave in zip(out["features"], (1, 2, 1), strict=True):
        f["properties"]["wave"] = wave
    out["summary"].update(waves=2, strategy="lanes")
    root = ET.fromstring(nipath.render_svg(req, out))
    colours = route_colours(root)
    # two robots of one wave still differ
    assert len(set(colours.values())) == 3, colours
    key = texts(root, "robot-key")
    assert any(t.startswith("r1 ") and t.endswith("wave 2") for t in key), key
    assert "wave 2" in robot_group(root, "r1").find(f"{NS}title").text
    sub = root.find(".//*[@id='subtitle']").text
    assert "strategy lanes" in sub and "2 waves" in sub


def test_twenty_robots_without_waves_get_twenty_distinct_colours():
    # 20 robots in two rows, every one planned in the first wave (no waves asked)
    req = {
        "map": {"obstacles": [], "bounds": [0, 0, 40, 12]},
        "robots": [
            {"id": f"amr-{i}", "source": [1 + 2 * i, 1], "destination": [1 + 2 * i, 11]}
            for i in range(20)
        ],
    }
    out = nipath.plan_json(req)
    assert out["summary"]["planned"] == 20
    colours = route_colours(ET.fromstring(nipath.render_svg(req, out)))
    assert len(colours) == 20
    assert len(set(colours.values())) >= 12
    assert len(set(colours.values())) == 20


@settings(max_examples=30, deadline=None)
@given(n=st.integers(min_value=1, max_value=3000))
def test_robot_colours_are_distinct_hex_colours(n):
    colours = robot_colours(n)
    assert len(colours) == n and len(set(colours)) == n
    assert all(re.fullmatch("#[0-9a-f]{6}", c) for c in colours)


def label_boxes(root):
    # an independent estimate of each label's extent (0.6 em a character, ascent 0.8 em)
    out = []
    for t in root.iter(f"{NS}text"):
        if t.get("class") == "label":
            x, y = float(t.get("x")), float(t.get("y"))
            out.append((x, y - 0.8 * 11, x + 0.6 * 11 * len(t.text), y, t))
    return out


def test_crowded_sources_and_destinations_are_all_labelled_apart():
    # eight chargers side by side, a robot each, far closer than a label is wide
    req = {
        "map": {"obstacles": [[[10, 4], [20, 4], [20, 6], [10, 6]]], "bounds": [0, 0, 30, 10]},
        "robots": [
            {"id": f"chg-{i}", "source": [1 + 0.2 * i, 1], "destination": [28, 2 + 0.9 * i]}
            for i in range(8)
        ],
    }
    out = nipath.plan_json(req)
    root = ET.fromstring(nipath.render_svg(req, out))
    found = label_boxes(root)
    ends = {(t.get("data-for"), t.get("data-end")) for *_, t in found}
    assert ends == {(f"chg-{i}", e) for i in range(8) for e in ("source", "destination")}
    for i, a in enumerate(found):
        for b in found[i + 1 :]:
            overlap = a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]
            assert not overlap, (a[-1].text, b[-1].text)
    # the sources are 0.2 apart (a few pixels): some labels sit away, joined by a line
    leaders = [e for e in root.iter(f"{NS}line") if e.get("class") == "leader"]
    assert leaders
    for line in leaders:
        # each leader runs from its robot's marker to the edge of that robot's label
        x2, y2 = float(line.get("x2")), float(line.get("y2"))
        assert any(
            b[-1].get("data-for") == line.get("data-for")
            and b[0] - 1 <= x2 <= b[0] + 0.7 * 11 * len(b[-1].text)
            and b[1] - 3 <= y2 <= b[3] + 3
            for b in found
        ), line.attrib


def test_place_labels_keeps_boxes_apart_and_inside():
    rng = np.random.default_rng(3)
    pts = [tuple(map(float, p)) for p in rng.uniform(100, 140, size=(30, 2))]
    area = (0.0, 0.0, 400.0, 300.0)
    boxes = [b for b in place_labels(pts, [40.0] * 30, 12.0, area) if b is not None]
    assert len(boxes) >= 25
    for i, a in enumerate(boxes):
        assert area[0] <= a[0] and a[2] <= area[2] and area[1] <= a[1] and a[3] <= area[3]
        for b in boxes[i + 1 :]:
            assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3])


HOSTILE = [
    'x" onmouseover="alert(document.domain)" style="pointer-events:all',
    "x' onload='alert(1)",
    "</text><script>alert(1)</script>",
    "a\u0001b",
    "tab\tnew\nline & <amp>",
    "\ud800lone",
]


@pytest.mark.parametrize("rid", HOSTILE)
def test_hostile_ids_stay_text(rid):
    req = {
        "map": {"obstacles": [], "bounds": [0, 0, 10, 10]},
        "robots": [
            {"id": rid, "source": [1, 1], "destination": [9, 1]},
            {"id": "other", "source": [1, 5], "destination": [1, 5.5]},
        ],
    }
    out = nipath.plan_json(req)
    svg = nipath.render_svg(req, out)
    root = ET.fromstring(svg)  # strict: raises on anything not well-formed
    for el in root.iter():
        assert not any(name.startswith("on") for name in el.attrib), el.attrib
        assert el.tag != f"{NS}script"
    assert "\u0001" not in svg
    png_of(svg)


@settings(max_examples=60, deadline=None)
@given(rid=st.text(min_size=1, max_size=30))
def test_any_id_gives_well_formed_xml_that_keeps_printable_ids(rid):
    req, resp = discarded_everywhere(2)
    req["robots"][0]["id"] = rid
    root = ET.fromstring(nipath.render_svg(req, resp))
    stored = root.find(".//*[@id='robot-0']").get("data-robot")
    expected = re.sub("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]", "\ufffd", rid)
    # attribute values are normalised by XML parsers only for literal whitespace, which
    # the renderer writes as character references: the id comes back as given
    assert stored == expected


def test_cli_writes_the_picture(tmp_path, capsys):
    target = tmp_path / "plan.svg"
    assert main(["demo", "--svg", str(target), "-o", str(tmp_path / "o.json")]) == 0
    _, w, h = png_of(target.read_text())
    assert w > 640 and h > 0
