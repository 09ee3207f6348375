"""The service's side of dispatch in motion: ``committed``/``parked`` and ``/plan/advance``."""

from __future__ import annotations

MOTION = {"max_speed": 1.5, "max_accel": 0.5, "max_decel": 0.5, "max_lateral_accel": 0.5}
FLOOR = {"map": {"obstacles": [], "bounds": [0, 0, 20, 10]}, "strategy": "timed",
         "robot_radius": 0.3, "motion": MOTION}  # fmt: skip


def test_plan_advance_and_plan_again_over_http(client):
    first = {**FLOOR, "robots": [
        {"id": "a", "source": [1, 5], "destination": [19, 5]},
        {"id": "b", "source": [10, 1], "destination": [10, 9]}]}  # fmt: skip
    r = client.post("/plan", json=first)
    assert r.status_code == 200, r.text
    state = client.post("/plan/advance", json={"request": first, "response": r.json(), "t": 3.0})
    assert state.status_code == 200, state.text
    fleet = state.json()
    assert sorted(c["id"] for c in fleet["committed"]) == ["a", "b"]
    assert all(c["distance"] > 0 for c in fleet["committed"])
    again = {**FLOOR, **fleet, "robots": [{"id": "n", "source": [3, 9], "destination": [17, 1]}]}
    r2 = client.post("/plan", json=again)
    assert r2.status_code == 200, r2.text
    body = r2.json()
    assert body["summary"]["verified"] and body["summary"]["committed"] == 2
    assert [f["properties"]["status"] for f in body["features"]] == [
        "planned", "committed", "committed"]  # fmt: skip


ROBOTS = [{"id": "a", "source": [1, 5], "destination": [19, 5]}]


def test_bad_fleets_and_bad_advances_are_422_with_a_location(client):
    lanes = {**FLOOR, "strategy": "lanes", "robots": ROBOTS}
    r = client.post("/plan", json={**lanes, "parked": [{"id": "p", "position": [5, 5]}]})
    assert r.status_code == 422 and r.json()["errors"][0]["location"] == "parked"
    r = client.post("/plan", json={**FLOOR, "robots": ROBOTS,
                                   "parked": [{"id": "a", "position": [5, 5]}]})  # fmt: skip
    assert r.status_code == 422 and r.json()["errors"][0]["location"] == "parked[0].id"
    r = client.post("/plan/advance", json={"request": FLOOR, "response": {}, "t": -1})
    assert r.status_code == 422 and r.json()["errors"][0]["location"] == "t"
    nomotion = {k: v for k, v in FLOOR.items() if k != "motion"}
    r = client.post("/plan/advance", json={"request": nomotion, "response": {}, "t": 1})
    assert r.status_code == 422 and r.json()["errors"][0]["location"] == "request.motion"


def test_the_documented_schemas_take_what_the_routes_answer(client):
    from service.schemas import FleetState, PlanResponse

    first = {**FLOOR, "robots": [*ROBOTS, {"id": "b", "source": [10, 1], "destination": [10, 9]}]}
    body = client.post("/plan", json=first).json()
    state = client.post("/plan/advance", json={"request": first, "response": body, "t": 2.0})
    FleetState.model_validate(state.json())
    fleet = state.json()
    again = {**FLOOR, **fleet, "robots": [{"id": "n", "source": [3, 9], "destination": [17, 1]}],
             "parked": [{"id": "p", "position": [15, 8]}]}  # fmt: skip
    PlanResponse.model_validate(client.post("/plan", json=again).json())
    doc = client.get("/openapi.json").json()
    assert {"AdvanceRequest", "FleetState", "CommittedRobot", "ParkedRobot"} <= set(
        doc["components"]["schemas"]
    )
    ok = doc["paths"]["/plan/advance"]["post"]["responses"]["200"]["content"]
    assert ok["application/json"]["schema"] == {"$ref": "#/components/schemas/FleetState"}
