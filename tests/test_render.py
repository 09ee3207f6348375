"""Pictures: the SVG renders in a real renderer, non-blank and at the declared size."""

import struct
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest

import nipath
from nipath.cli import demo_request, main

cairosvg = pytest.importorskip("cairosvg")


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
    # every robot is labelled; the discarded one carries its reason
    text = " ".join(t.text or "" for t in root.iter("{http://www.w3.org/2000/svg}text"))
    for r in req["robots"]:
        assert r["id"] in text
    assert "picker-3: no_path" in text
    paths = list(root.iter("{http://www.w3.org/2000/svg}path"))
    assert len(paths) == out["summary"]["planned"]


def test_cli_writes_the_picture(tmp_path, capsys):
    target = tmp_path / "plan.svg"
    assert main(["demo", "--svg", str(target), "-o", str(tmp_path / "o.json")]) == 0
    _, w, h = png_of(target.read_text())
    assert w == 800 and h > 0
