"""Errors about a merged floor name the nearest one or two parts, briefly."""

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nipath
from nipath import InputError
from nipath.errors import MESSAGE_LIMIT


def hall(wall_id="wall-w"):
    # a 30 x 10 hall: four walls, five racks hanging from the north wall and five
    # standing on the south one, and two columns against the east wall: 16 parts, all
    # touching (and the bounds, which they touch too)
    rects = [
        (wall_id, 0, 0, 0.3, 10),
        ("wall-e", 29.7, 0, 0.3, 10),
        ("wall-s", 0, 0, 30, 0.3),
        ("wall-n", 0, 9.7, 30, 0.3),
    ]
    rects += [(f"rack-n{i}", 3 + 4 * i, 6.5, 1.2, 3.2) for i in range(5)]
    rects += [(f"rack-s{i}", 3 + 4 * i, 0.3, 1.2, 3.2) for i in range(5)]
    rects += [("column-1", 28.7, 4, 1.0, 0.8), ("column-2", 28.7, 5.5, 1.0, 0.8)]
    body = "".join(
        f'<rect id="{i}" x="{x}" y="{y}" width="{w}" height="{h}"/>' for i, x, y, w, h in rects
    )
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 30 10">{body}</svg>'


def refused(svg, source, **options):
    request = {
        "map": {"svg": svg, "bounds": [0, 0, 30, 10]},
        "robots": [{"id": "a", "source": source, "destination": [15, 5]}],
        **options,
    }
    with pytest.raises(InputError) as err:
        nipath.plan_json(request)
    return err.value


def named(message):
    return re.findall(r"<rect id='([^']*)'>", message)


def test_a_source_near_the_west_wall_names_the_wall_and_its_distance():
    err = refused(hall(), [0.5, 5.0], robot_radius=0.35)
    assert err.location == "robots[0].source"
    assert len(err.message) < MESSAGE_LIMIT, err.message
    parts = named(err.message)
    assert 1 <= len(parts) <= 2 and parts[0] == "wall-w", err.message
    assert "0.2 " in err.message  # 0.5 - 0.3 from the wall's face, in map units
    assert "column-1" not in err.message and "column-2" not in err.message
    # every merged part is kept, outside the message
    assert len(err.merged) == 17 and "map.bounds" in err.merged
    assert {n for n in err.merged if "wall-w" in n or "column-1" in n} and (
        "map.svg <rect id='column-2'>" in err.merged
    )


def test_a_point_inside_the_merged_floor_names_two_parts_at_most():
    # robot_radius 0: where a rack meets the south wall is inside the merged obstacle
    err = refused(hall(), [3.6, 0.3])
    assert len(err.message) < MESSAGE_LIMIT, err.message
    parts = named(err.message)
    assert 1 <= len(parts) <= 2 and set(parts) <= {"rack-s0", "wall-s"}, err.message
    assert "merged" in err.message and len(err.merged) == 17


@settings(max_examples=25, deadline=None)
@given(wall_id=st.text(alphabet="abcdefghijklmnopqrstuvwxyz-0123456789", min_size=1, max_size=400))
def test_long_ids_are_shortened_and_the_message_stays_short(wall_id):
    err = refused(hall(wall_id), [0.5, 5.0], robot_radius=0.35)
    assert len(err.message) < MESSAGE_LIMIT, err.message
    assert len(named(err.message.replace("\u2026", ""))) <= 2
    # the id's own text is in the message, whole or with its middle left out
    assert wall_id[:8] in err.message


def test_the_service_answers_with_the_short_message():
    from fastapi.testclient import TestClient

    from service.main import create_app

    with TestClient(create_app()) as client:
        r = client.post(
            "/plan",
            json={
                "map": {"svg": hall(), "bounds": [0, 0, 30, 10]},
                "robots": [{"id": "a", "source": [0.5, 5.0], "destination": [15, 5]}],
                "robot_radius": 0.35,
            },
        )
    assert r.status_code == 422
    body = r.json()
    assert len(body["detail"]) < MESSAGE_LIMIT + 40
    assert all(len(e["detail"]) < MESSAGE_LIMIT for e in body["errors"])
    # every merged part, outside the detail
    (error,) = body["errors"]
    assert len(error["merged"]) == 17 and "map.svg <rect id='column-2'>" in error["merged"]


def test_a_map_blown_up_by_nested_transforms_is_named_not_the_robot():
    # 60 nested scale(1.5) groups: the rack is 1e11 across, and a robot moving 70
    # units is within the tolerance.  The message names the map's size, not a robot
    # whose destination "equals its source".
    group = '<rect x="1" y="1" width="2" height="2"/>'
    for _ in range(60):
        group = f'<g transform="scale(1.5)">{group}</g>'
    svg = f'<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100">{group}</svg>'
    robot = {"id": "a", "source": [0.5, 0.5], "destination": [50, 50]}
    req = {"map": {"svg": svg}, "robots": [robot]}
    with pytest.raises(InputError) as err:
        nipath.plan_json(req)
    assert err.value.location == "robots[0].destination"
    assert "equals" not in str(err.value) and "far too large" in str(err.value)
    assert "transforms" in str(err.value) and len(str(err.value)) < 250
