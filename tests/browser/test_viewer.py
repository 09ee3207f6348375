"""The viewer and the API browsers in a real, headless Chromium, against a real server.

The browser is Debian's ``chromium`` package (``.ci/run`` installs it), driven by
playwright over its ``executable_path``: no browser is downloaded.  Without chromium
these tests fail under CI (``CI`` set) and are skipped elsewhere.
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from playwright.sync_api import expect, sync_playwright

from nipath.render import REASON_TEXT, robot_colours
from tests.e2e.server import Server
from tests.scenes import closed_corridor

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# Free points of examples/warehouse.svg (its shelves span x 30..151, y 20..98).
CLICKS = [
    ((22, 15), (158, 15)),
    ((22, 40), (158, 40)),
    ((22, 70), (158, 70)),
    ((22, 103), (158, 104)),
]


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        message = "chromium is not installed: apt-get install -y chromium (.ci/run does)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)

    with sync_playwright() as pw:
        # --no-sandbox: CI runs as root, where Chromium's sandbox cannot start; a small
        # /dev/shm (containers) would crash tabs without --disable-dev-shm-usage.
        b = pw.chromium.launch(
            executable_path=CHROMIUM,
            headless=True,
            args=["--no-sandbox", "--disable-dev-shm-usage"],
        )
        yield b
        b.close()


@pytest.fixture(scope="module")
def server():
    s = Server(workers=1, api_keys="viewer-key")
    yield s
    s.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    p = context.new_page()
    errors: list[str] = []
    p.on("pageerror", lambda exc: errors.append(str(exc)))
    # Offline: any request that leaves the loopback server is refused and recorded.
    outside: list[str] = []

    def route(r):
        if r.request.url.startswith("http://127.0.0.1:"):
            r.continue_()
        else:
            outside.append(r.request.url)
            r.abort()

    p.route("**/*", route)
    yield p
    context.close()
    assert not errors, errors
    assert not outside, outside


def non_blank(png: bytes) -> None:
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    assert img.shape[0] > 100 and img.shape[1] > 100
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert len(colours) > 30, "the screenshot is (almost) one colour"
    dark = (img.sum(axis=2) < 300).mean()
    assert dark > 0.002, "no ink on the screenshot"


def click_map(page, x, y):
    # map units -> the page's pixels, through the viewer's own frame and the SVG's CTM
    u, v = page.evaluate(
        """([x, y]) => {
            const svg = document.getElementById('canvas');
            const [px, py] = svg.__frame.px(x, y);
            const pt = svg.createSVGPoint(); pt.x = px; pt.y = py;
            const s = pt.matrixTransform(svg.getScreenCTM());
            return [s.x, s.y];
        }""",
        [x, y],
    )
    page.mouse.click(u, v)


def test_viewer_plans_the_warehouse_from_clicks(page, server, tmp_path):
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#map-file", str(ROOT / "examples" / "warehouse.svg"))
    expect(page.locator("#map-status")).to_contain_text("obstacles")
    assert "y down" in page.text_content("#map-status")
    assert page.locator("#obstacles polygon").count() == 8
    for source, destination in CLICKS:
        click_map(page, *source)
        click_map(page, *destination)
    assert page.locator("#robots li").count() == 4
    # the clicks landed where they were aimed, in map units
    first = page.text_content("#robots li")
    numbers = [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", first.split(":", 1)[1])]
    assert numbers == pytest.approx([22, 15, 158, 15], abs=0.5), first
    page.fill("#turning_radius", "3")
    page.click("#plan")
    expect(page.locator("#summary")).to_have_attribute("data-planned", re.compile(r"^\d+$"))
    summary = page.text_content("#summary")
    planned = int(page.get_attribute("#summary", "data-planned"))
    assert f"{planned} / 4 planned" in summary and "verified" in summary
    assert planned >= 1
    assert page.locator("#robots-layer path.route").count() == planned
    discarded = page.locator("#discarded li:not(.none)").count()
    assert discarded == 4 - planned
    # hovering a robot shows its length, class and attempts
    page.locator("#robots-layer .robot.planned path.route").first.hover(force=True)
    info = page.text_content("#info")
    assert "length" in info and "class" in info and "attempts" in info
    shot = tmp_path / "viewer.png"
    page.screenshot(path=str(shot), full_page=True)
    non_blank(shot.read_bytes())
    # the picture download asks the service for the SVG
    with page.expect_download() as dl:
        page.click("#download-svg")
    svg = Path(dl.value.path()).read_text()
    assert svg.startswith("<?xml") and "robots planned" in svg
    with page.expect_download() as dl:
        page.click("#download-response")
    saved = json.loads(Path(dl.value.path()).read_text())
    assert saved["summary"]["planned"] == planned
    # the service has POST /plan/vda5050, so the viewer offers the orders
    with page.expect_download() as dl:
        page.click("#download-vda")
    orders = json.loads(Path(dl.value.path()).read_text())
    assert len(orders["orders"]) == planned


WALLED = {
    # a wall from bound to bound: "walled" cannot be planned, whatever the planner
    "map": {"obstacles": [[[4, 0], [6, 0], [6, 10], [4, 10]]], "bounds": [0, 0, 10, 10]},
    "robots": [
        {"id": "walled", "source": [1, 5], "destination": [9, 5]},
        {"id": "free", "source": [1, 1], "destination": [3, 1]},
    ],
    "robot_radius": 0.2,
}


def test_viewer_loads_a_request_file_and_shows_reasons_in_words(page, server, tmp_path):
    path = tmp_path / "walled.json"
    path.write_text(json.dumps(WALLED))
    page.goto(server.url + "/viewer")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(2)
    assert "y up" in page.text_content("#map-status")
    assert page.input_value("#robot_radius") == "0.2"
    page.click("#plan")
    expect(page.locator("#summary")).to_have_attribute("data-planned", re.compile(r"^\d+$"))
    assert "1 / 2 planned" in page.text_content("#summary")
    items = page.locator("#discarded li:not(.none)")
    expect(items).to_have_count(1)
    rid, why = items.first.text_content().split(": ", 1)
    assert rid == "walled"
    assert why in REASON_TEXT.values(), why  # words, not a reason code
    # the planned robot is drawn over its footprint band
    assert page.locator("#robots-layer path.footprint").count() == 1
    # y up: the source at y = 5 is drawn above the one at y = 1
    ys = page.locator("#robots-layer circle.source").evaluate_all(
        "cs => cs.map(c => Number(c.getAttribute('cy')))"
    )
    assert ys[0] < ys[1]


def test_viewer_without_the_key_says_why(page, server):
    page.goto(server.url + "/")
    page.set_input_files("#map-file", str(ROOT / "examples" / "warehouse.svg"))
    expect(page.locator("#error")).to_contain_text("401")
    assert "Authorization" in page.text_content("#error")


def test_docs_work_offline_and_list_post_plan(page, server, tmp_path):
    page.goto(server.url + "/docs")
    page.wait_for_selector(".opblock-summary-path", timeout=30_000)
    paths = page.locator(".opblock-post .opblock-summary-path").all_text_contents()
    assert any(p.strip().replace("\u200b", "") == "/plan" for p in paths), paths
    shot = tmp_path / "docs.png"
    page.screenshot(path=str(shot), full_page=False)
    non_blank(shot.read_bytes())


def test_redoc_works_offline(page, server):
    page.goto(server.url + "/redoc")
    expect(page.locator("h2", has_text="Plan paths").first).to_be_visible(timeout=30_000)
    assert "turning_radius" in page.content()


def test_dropping_a_map_on_the_page_loads_it(page, server):
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    text = (ROOT / "examples" / "floor.geojson").read_text()
    # a real drop event carrying a File, as a file manager would send it
    transfer = page.evaluate_handle(
        """(text) => {
            const dt = new DataTransfer();
            dt.items.add(new File([text], 'floor.geojson', {type: 'application/json'}));
            return dt;
        }""",
        text,
    )
    page.dispatch_event("#drop", "drop", {"dataTransfer": transfer})
    expect(page.locator("#map-status")).to_contain_text("floor.geojson")
    assert "y up" in page.text_content("#map-status")
    assert page.locator("#obstacles polygon").count() > 0


def test_every_robot_has_its_own_colour_the_same_as_the_picture(page, server, tmp_path):
    request = {
        "map": {"obstacles": [[[20, 10], [30, 10], [30, 20], [20, 20]]], "bounds": [0, 0, 50, 30]},
        "robots": [
            {"id": "a", "source": [2, 15], "destination": [48, 15]},
            {"id": "b", "source": [25, 2], "destination": [25, 28]},
            {"id": "c", "source": [2, 2], "destination": [10, 2]},
        ],
        "turning_radius": 1,
        "waves": True,
    }
    path = tmp_path / "waves.json"
    path.write_text(json.dumps(request))
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(3)
    assert page.is_checked("#waves")
    page.click("#plan")
    expect(page.locator("#summary")).to_have_attribute("data-planned", re.compile(r"^\d+$"))
    colours = robot_colours(3)
    index = {r["id"]: i for i, r in enumerate(request["robots"])}
    for group in page.locator("#robots-layer .robot").all():
        rid = group.get_attribute("data-robot")
        assert group.locator("circle.source").get_attribute("fill") == colours[index[rid]]
    for group in page.locator("#robots-layer .robot.planned").all():
        rid = group.get_attribute("data-robot")
        assert group.locator("path.route").get_attribute("stroke") == colours[index[rid]]
    # the wave is a number in the robot list and in the tooltip
    waves = dict(page.evaluate("state.response.features.map(f => [f.id, f.properties.wave])"))
    for rid, wave in waves.items():
        item = page.locator(f"#robots li[data-robot='{rid}']")
        if wave is not None:
            expect(item).to_contain_text(f"wave {wave}")
            title = page.locator(f"#robots-layer .robot[data-robot='{rid}'] title").text_content()
            assert f"wave {wave}" in title


def test_twenty_robots_get_the_colours_of_the_picture(page, server, tmp_path):
    request = {
        "map": {"obstacles": [], "bounds": [0, 0, 40, 12]},
        "robots": [
            {"id": f"amr-{i}", "source": [1 + 2 * i, 1], "destination": [1 + 2 * i, 11]}
            for i in range(20)
        ],
    }
    path = tmp_path / "twenty.json"
    path.write_text(json.dumps(request))
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(20)
    fills = page.locator("#robots-layer circle.source").evaluate_all(
        "cs => cs.map(c => c.getAttribute('fill'))"
    )
    # the viewer's colours are the picture's: nipath.render.robot_colours, all different
    assert fills == robot_colours(20)
    assert page.evaluate("robotColours(400)") == robot_colours(400)


def label_boxes(page):
    return page.locator("#labels text.label").evaluate_all(
        """ts => ts.map(t => { const b = t.getBBox();
            return [b.x, b.y, b.x + b.width, b.y + b.height, t.dataset.robot, t.dataset.end]; })"""
    )


def test_no_two_labels_overlap_on_a_crowded_floor(page, server, tmp_path):
    # eight chargers side by side, closer together than a label is wide
    request = {
        "map": {"obstacles": [[[10, 4], [20, 4], [20, 6], [10, 6]]], "bounds": [0, 0, 30, 10]},
        "robots": [
            {"id": f"chg-{i}", "source": [1 + 0.2 * i, 1], "destination": [28, 2 + 0.9 * i]}
            for i in range(8)
        ],
    }
    path = tmp_path / "crowded.json"
    path.write_text(json.dumps(request))
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(8)
    boxes = label_boxes(page)
    assert {(b[4], b[5]) for b in boxes} == {
        (f"chg-{i}", end) for i in range(8) for end in ("source", "destination")
    }
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]), (a, b)
    assert page.locator("#labels line.leader").count() > 0


def frame_extent(page):
    return page.evaluate(
        "(() => { const e = document.getElementById('canvas').__frame.e;"
        " return [e.x0, e.y0, e.x1, e.y1]; })()"
    )


def test_the_first_view_holds_the_drawing_and_every_robot(page, server, tmp_path):
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#map-file", str(ROOT / "examples" / "warehouse.svg"))
    expect(page.locator("#map-status")).to_contain_text("obstacles")
    # before any robot: the drawing's whole page (viewBox 0 0 200 120), docks included
    x0, y0, x1, y1 = frame_extent(page)
    assert x0 < 0 and y0 < 0 and x1 > 200 and y1 > 120
    # a dock at x = 5 can be clicked where it is
    click_map(page, 5, 10)
    click_map(page, 195, 30)
    first = page.text_content("#robots li")
    numbers = [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", first.split(":", 1)[1])]
    assert numbers == pytest.approx([5, 10, 195, 30], abs=0.5), first
    # a request whose robots stand outside the map's bounds: the view holds them too
    request = dict(WALLED, robots=[*WALLED["robots"]])
    request["map"] = {"obstacles": WALLED["map"]["obstacles"]}
    request["robots"] = [
        {"id": "far", "source": [-30, 5], "destination": [1, 1]},
        {"id": "up", "source": [9, 40], "destination": [3, 3]},
    ]
    path = tmp_path / "outside.json"
    path.write_text(json.dumps(request))
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(2)
    x0, y0, x1, y1 = frame_extent(page)
    assert x0 < -30 and y1 > 40 and x1 > 9 and y0 < 0
    for c in page.locator("#robots-layer circle, #robots-layer rect").all():
        box = c.bounding_box()
        wrap = page.locator("#canvas").bounding_box()
        assert (
            box is not None
            and wrap["x"] <= box["x"]
            and box["x"] + box["width"] <= wrap["x"] + wrap["width"]
        )


def test_zoom_with_the_wheel_and_pan_with_a_drag(page, server):
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#map-file", str(ROOT / "examples" / "warehouse.svg"))
    expect(page.locator("#map-status")).to_contain_text("obstacles")
    before = frame_extent(page)
    box = page.locator("#canvas").bounding_box()
    # whole pixels: the events carry the pointer's position in whole pixels
    cx, cy = round(box["x"] + box["width"] / 2), round(box["y"] + box["height"] / 2)
    page.mouse.move(cx, cy)
    page.mouse.wheel(0, -400)  # wheel up: zoom in round the pointer
    zoomed = frame_extent(page)
    assert zoomed[2] - zoomed[0] < 0.7 * (before[2] - before[0])

    # the map point under the pointer stays under it
    def under(u, v):
        return page.evaluate(
            """([u, v]) => { const svg = document.getElementById('canvas');
                const pt = svg.createSVGPoint(); pt.x = u; pt.y = v;
                const l = pt.matrixTransform(svg.getScreenCTM().inverse());
                return svg.__frame.map(l.x, l.y); }""",
            [u, v],
        )

    here = under(cx, cy)
    page.mouse.wheel(0, -200)
    assert under(cx, cy) == pytest.approx(here, abs=1e-6 * (before[2] - before[0]))
    # a drag pans: the point under the pointer follows it, and no robot is placed
    grabbed = under(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + 120, cy + 60, steps=6)
    page.mouse.up()
    assert under(cx + 120, cy + 60) == pytest.approx(grabbed, abs=1e-6 * (before[2] - before[0]))
    assert page.locator("#robots li").count() == 0
    assert page.locator("#pending-source").count() == 0
    page.click("#fit")
    assert frame_extent(page) == pytest.approx(before)


TIMED = {
    "map": {"obstacles": [], "bounds": [-2, -12, 22, 12]},
    "robots": [
        {"id": "a", "source": [0, 0], "destination": [20, 0]},
        {"id": "b", "source": [10, -10], "destination": [10, 10]},
    ],
    "robot_radius": 0.5,
    "strategy": "timed",
    "motion": {"max_speed": 2.0, "max_accel": 1.0},
    "vda5050": {"manufacturer": "acme"},
}


def test_the_time_slider_moves_the_robots_and_shows_who_holds(page, server, tmp_path):
    path = tmp_path / "timed.json"
    path.write_text(json.dumps(TIMED))
    page.goto(server.url + "/viewer")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(2)
    expect(page.locator("#strategy")).to_have_value("timed")
    expect(page.locator("#timing")).to_be_checked()  # the loaded request's motion is kept
    page.click("#plan")
    expect(page.locator("#summary")).to_have_attribute("data-planned", "2")
    expect(page.locator("#clock")).to_be_visible()
    movers = page.locator("#moving circle.robot-now")
    expect(movers).to_have_count(2)

    def centres():
        return movers.evaluate_all(
            "cs => cs.map(c => [c.dataset.robot, Number(c.getAttribute('cx')),"
            " Number(c.getAttribute('cy')), c.classList.contains('holding')])"
        )

    start = centres()
    makespan = float(page.get_attribute("#time", "max"))
    assert makespan > 0
    # one of the two holds short of the crossing while the other passes
    holding = []
    for k in range(1, 20):
        page.eval_on_selector(
            "#time",
            "(el, v) => { el.value = v; el.dispatchEvent(new Event('input')); }",
            makespan * k / 20,
        )
        holding += [c[0] for c in centres() if c[3]]
    assert len(set(holding)) == 1
    page.eval_on_selector(
        "#time", "(el, v) => { el.value = v; el.dispatchEvent(new Event('input')); }", makespan
    )
    end = centres()
    assert all(abs(a[1] - b[1]) + abs(a[2] - b[2]) > 10 for a, b in zip(start, end, strict=True))
    assert "of" in page.text_content("#time-label")
    # the request that was sent kept the fields the form does not show
    sent = page.evaluate("JSON.stringify(state.requestBody)")
    assert json.loads(sent)["vda5050"] == {"manufacturer": "acme"}


FLEET = {
    "map": {"obstacles": [[[8, -3], [12, -3], [12, 3], [8, 3]]], "bounds": [-2, -12, 22, 12]},
    "robots": [
        {"id": "a", "source": [0, 0], "destination": [20, 0]},
        {"id": "b", "source": [0, 6], "destination": [20, 6]},
    ],
    "robot_radius": 0.4,
    "turning_radius": 1,
    "motion": {"max_speed": 1.2, "max_accel": 0.4, "max_decel": 0.8, "units_per_meter": 1},
    "vda5050": {
        "manufacturer": "acme",
        "map_id": "hall-3",
        "serial_numbers": {"a": "SN-A", "b": "SN-B"},
    },
}


def test_a_loaded_request_keeps_motion_and_vda5050_to_the_orders(page, server, tmp_path):
    path = tmp_path / "fleet.json"
    path.write_text(json.dumps(FLEET))
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(2)
    # the motion is shown, as loaded
    expect(page.locator("#motion")).to_be_visible()
    assert page.input_value("#motion-max_speed") == "1.2"
    assert page.input_value("#motion-max_decel") == "0.8"
    page.click("#plan")
    expect(page.locator("#summary")).to_have_attribute("data-planned", "2")
    sent = json.loads(page.evaluate("JSON.stringify(state.requestBody)"))
    assert sent["motion"] == FLEET["motion"] and sent["vda5050"] == FLEET["vda5050"]
    response = page.evaluate("state.response")
    assert response["summary"]["makespan_s"] > 0
    assert all(f["properties"]["start_s"] is not None for f in response["features"])
    with page.expect_download() as dl:
        page.click("#download-vda")
    orders = json.loads(Path(dl.value.path()).read_text())["orders"]
    assert {o["order"]["serialNumber"] for o in orders} == {"SN-A", "SN-B"}
    for o in orders:
        assert o["order"]["manufacturer"] == "acme"
        assert o["order"]["nodes"][0]["nodePosition"]["mapId"] == "hall-3"
        assert all(e["maxSpeed"] == pytest.approx(1.2) for e in o["order"]["edges"])
    # a field changed in the form is sent as changed, the others as loaded
    page.fill("#motion-max_speed", "0.9")
    page.click("#plan")
    # (the page's CSP allows no eval, so no wait_for_function: ask until it is sent)
    for _ in range(200):
        if page.evaluate("state.requestBody.motion.max_speed") == 0.9:
            break
        page.wait_for_timeout(100)
    sent = json.loads(page.evaluate("JSON.stringify(state.requestBody)"))
    assert sent["motion"] == {**FLEET["motion"], "max_speed": 0.9}


def test_discarded_robots_say_what_closed_their_way(page, server, tmp_path):
    request = closed_corridor()  # one of the two must stay home, blocked by the other
    path = tmp_path / "corridor.json"
    path.write_text(json.dumps(request))
    page.goto(server.url + "/")
    page.fill("#api-key", "viewer-key")
    page.set_input_files("#request-file", str(path))
    expect(page.locator("#robots li")).to_have_count(len(request["robots"]))
    page.click("#plan")
    expect(page.locator("#summary")).to_have_attribute("data-planned", re.compile(r"^\d+$"))
    features = page.evaluate("state.response.features")
    blocked = {
        f["id"]: f["properties"]["blocked_by"]
        for f in features
        if f["properties"]["status"] == "discarded" and f["properties"].get("blocked_by")
    }
    assert blocked
    lines = dict(t.split(": ", 1) for t in page.locator("#discarded li").all_text_contents())
    for rid, items in blocked.items():
        assert lines[rid].split("; ", 1)[1].startswith("blocked by " + items[0]["robot_id"]), lines[
            rid
        ]
