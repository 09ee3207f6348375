import pytest

import nipath
from nipath import InputError


def fc(*features, **extra):
    return {"type": "FeatureCollection", "features": list(features), **extra}


def feature(geometry, fid=None):
    f = {"type": "Feature", "geometry": geometry, "properties": {}}
    if fid is not None:
        f["id"] = fid
    return f


SQUARE = [[[40, 20], [60, 20], [60, 40], [40, 40], [40, 20]]]
ROBOTS = [{"id": "a", "source": [5, 30], "destination": [95, 30]}]


def test_polygons_and_multipolygons_plan_and_verify():
    tri = [[[70, 50], [80, 50], [75, 58], [70, 50]]]
    body = {
        "map": fc(
            feature({"type": "Polygon", "coordinates": SQUARE}, "rack"),
            feature({"type": "MultiPolygon", "coordinates": [tri]}, 7),
            bounds=[0, 0, 100, 60],
        ),
        "robots": ROBOTS,
        "turning_radius": 2,
    }
    out = nipath.plan_json(body)
    assert out["summary"]["planned"] == 1 and out["summary"]["verified"]
    ref = out["features"][0]["properties"]["reference_path"]
    assert len(ref) > 2  # it went around the rack


def test_feature_ids_in_errors():
    body = {
        "map": fc(feature({"type": "Polygon", "coordinates": SQUARE}, "rack-7")),
        "robots": [{"id": "a", "source": [50, 30], "destination": [95, 30]}],
    }
    with pytest.raises(InputError, match=r"inside map.features\[0\] \(id 'rack-7'\)"):
        nipath.plan_json(body)


@pytest.mark.parametrize(
    ("geometry", "words"),
    [
        (
            {
                "type": "Polygon",
                "coordinates": [SQUARE[0], [[45, 25], [50, 25], [50, 30], [45, 25]]],
            },
            "holes",
        ),
        ({"type": "LineString", "coordinates": [[0, 0], [1, 1]]}, "LineString geometry"),
        ({"type": "Polygon", "coordinates": [[[0, 0], [1, 1]]]}, "3 distinct"),
        ({"type": "Polygon", "coordinates": "nope"}, "malformed"),
    ],
)
def test_unsupported_geometry_is_a_clear_error(geometry, words):
    body = {"map": fc(feature(geometry, "f1")), "robots": ROBOTS}
    with pytest.raises(InputError) as err:
        nipath.plan_json(body)
    assert words in str(err.value) and "map.features[0] (id 'f1')" in str(err.value)


def test_a_foreign_member_that_would_be_another_map_is_refused():
    # An "obstacles" member beside the features was ignored, and the path ran through
    # the rack it gave; GIS tools' own members still pass.
    body = {
        "map": fc(feature({"type": "Polygon", "coordinates": SQUARE}), obstacles=[SQUARE[0]]),
        "robots": ROBOTS,
    }
    with pytest.raises(InputError, match=r"^map\.obstacles: unknown member"):
        nipath.plan_json(body)
    body["map"] = fc(
        feature({"type": "Polygon", "coordinates": SQUARE}),
        name="floor 2",
        bbox=[40, 20, 60, 40],
        crs={"type": "name", "properties": {"name": "local"}},
    )
    assert nipath.plan_json(body)["summary"]["planned"] == 1
