"""Geometry kernels: tolerances, measurements, Bezier arcs, constructions, spatial indexes."""

from nipath.geometry.bezier import (
    quad_chord_error,
    quad_depth,
    quad_length,
    quad_min_radius,
    quad_points,
)
from nipath.geometry.constructive import (
    EnvelopeIndex,
    MergedObstacle,
    Region,
    boundary_segments,
    convex_hull,
    erode,
    grow_obstacles,
    hull_hits,
    merge_obstacles,
    obstacles_from_geometry,
    polygons,
    shrink,
)
from nipath.geometry.index import (
    PointIndex,
    SegmentIndex,
    distinct,
    near_segments,
    segment_lines,
)
from nipath.geometry.measurement import cross, point_segment_distance, segment_distance
from nipath.geometry.tolerance import Tolerance

__all__ = [
    "EnvelopeIndex",
    "MergedObstacle",
    "PointIndex",
    "Region",
    "SegmentIndex",
    "Tolerance",
    "boundary_segments",
    "convex_hull",
    "cross",
    "distinct",
    "erode",
    "grow_obstacles",
    "hull_hits",
    "merge_obstacles",
    "near_segments",
    "obstacles_from_geometry",
    "point_segment_distance",
    "polygons",
    "quad_chord_error",
    "quad_depth",
    "quad_length",
    "quad_min_radius",
    "quad_points",
    "segment_distance",
    "shrink",
    "segment_lines",
]
