"""Canonical scenes and random-problem strategies shared by the tests."""

from __future__ import annotations

import math
from typing import Any

import networkx as nx
import numpy as np
import shapely
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon


def square(x0: float, y0: float, size: float) -> list[list[float]]:
    return [[x0, y0], [x0 + size, y0], [x0 + size, y0 + size], [x0, y0 + size]]


def closed_corridor() -> dict[str, Any]:
    """A single-lane corridor closed at both ends by the bounds, two robots, ``timed``.

    Each robot's destination lies on the other's only route, so one of them must stay
    home, blocked by the other.
    """
    return {
        "map": {
            "obstacles": [
                [[-6, 0.7], [26, 0.7], [26, 3], [-6, 3]],
                [[-6, -3], [26, -3], [26, -0.7], [-6, -0.7]],
            ],
            "bounds": [-6, -3, 26, 3],
        },
        "robots": [
            {"id": "a", "source": [-4, 0], "destination": [15, 0]},
            {"id": "b", "source": [24, 0], "destination": [5, 0]},
        ],
        "robot_radius": 0.3,
        "strategy": "timed",
    }


def request(obstacles: list[Any], robots: list[tuple[Any, Any]], **opts: Any) -> dict[str, Any]:
    body: dict[str, Any] = {
        "map": {"obstacles": obstacles},
        "robots": [
            {"id": f"r{i}", "source": list(s), "destination": list(d)}
            for i, (s, d) in enumerate(robots)
        ],
    }
    body.update(opts)
    return body


@st.composite
def convex_scenes(
    draw: Any,
    *,
    max_robots: int = 4,
    cells: int = 4,
    radii: tuple[float, ...] = (0.0, 0.5, 2.0),
    smoothings: tuple[str, ...] = ("curvature", "thesis"),
    footprints: bool = False,
) -> dict[str, Any]:
    """Random non-overlapping convex polygons in a jittered grid, endpoints in free space."""
    size = 100.0
    cell = size / cells
    obstacles = []
    discs = []
    for row in range(cells):
        for col in range(cells):
            if not draw(st.booleans()):
                continue
            r = draw(st.floats(0.15 * cell, 0.42 * cell))
            cx = cell * (col + 0.5) + draw(st.floats(-0.05, 0.05)) * cell
            cy = cell * (row + 0.5) + draw(st.floats(-0.05, 0.05)) * cell
            n = draw(st.integers(3, 7))
            angles = sorted(
                draw(
                    st.lists(
                        st.floats(0, 2 * math.pi, exclude_max=True),
                        min_size=n,
                        max_size=n,
                        unique=True,
                    )
                )
            )
            pts = [[cx + r * math.cos(a), cy + r * math.sin(a)] for a in angles]
            poly = Polygon(pts)
            if not poly.is_valid or poly.area < 0.05 * r * r:
                continue
            obstacles.append(pts)
            discs.append((cx, cy, r))
    robot_radius = draw(st.sampled_from([0.5, 1.5])) if footprints else 0.0
    clearance = draw(st.sampled_from([0.0, 1.0])) if footprints else 0.0
    n_robots = draw(st.integers(1, max_robots))
    robots = []
    used: list[tuple[float, float]] = []

    def free_point() -> tuple[float, float]:
        for _ in range(50):
            x = draw(st.floats(1.0 + robot_radius, size - 1.0 - robot_radius))
            y = draw(st.floats(1.0 + robot_radius, size - 1.0 - robot_radius))
            away = robot_radius + 0.5
            apart = 2.0 + 2 * robot_radius + clearance
            if all(math.hypot(x - cx, y - cy) > r + away for cx, cy, r in discs) and all(
                math.hypot(x - u, y - v) > apart for u, v in used
            ):
                used.append((x, y))
                return (x, y)
        raise AssertionError("unreachable in practice")

    from hypothesis import assume

    for _ in range(n_robots):
        try:
            s, d = free_point(), free_point()
        except AssertionError:
            assume(False)
        robots.append((s, d))
    radius = draw(st.sampled_from(radii))
    smoothing = draw(st.sampled_from(smoothings))
    body = request(obstacles, robots, turning_radius=radius, smoothing=smoothing)
    if footprints:
        body.update(robot_radius=robot_radius, clearance=clearance)
    body["map"]["bounds"] = [0.0, 0.0, size, size]
    return body


def brute_force_length(body: dict[str, Any], robot: int) -> float | None:
    """Shortest obstacle-avoiding length for one robot, by an O(n^2) shapely-only graph."""
    polys = [Polygon(o) for o in body["map"]["obstacles"]]
    union = shapely.unary_union(polys) if polys else None
    pts = [tuple(p) for o in body["map"]["obstacles"] for p in o]
    r = body["robots"][robot]
    s, d = tuple(r["source"]), tuple(r["destination"])
    nodes = [s, d, *pts]
    g = nx.Graph()
    g.add_nodes_from(range(len(nodes)))
    for i in range(len(nodes)):
        for j in range(i + 1, len(nodes)):
            line = LineString([nodes[i], nodes[j]])
            if line.length == 0:
                continue
            if union is not None and line.relate_pattern(union, "T********"):
                continue
            g.add_edge(i, j, weight=line.length)
    try:
        return float(nx.dijkstra_path_length(g, 0, 1))
    except nx.NetworkXNoPath:
        return None


def point_inside(body: dict[str, Any], xy: Any) -> bool:
    return any(Polygon(o).contains(Point(xy)) for o in body["map"]["obstacles"])


def as_array(points: Any) -> np.ndarray:
    return np.asarray(points, dtype=float)


def path_line(props: dict[str, Any], samples: int = 200) -> LineString:
    """A planned feature's exact path, its arcs densely sampled, as a LineString."""
    pts: list[Any] = []
    for seg in props["segments"]:
        c = np.array(seg["points"], dtype=float)
        if len(c) == 2:
            pts += [c[0], c[1]]
        else:
            t = np.linspace(0, 1, samples)[:, None]
            pts += list((1 - t) ** 2 * c[0] + 2 * t * (1 - t) * c[1] + t**2 * c[2])
    return LineString(pts)
