"""Geometry kernels: tolerances, measurements, predicates, Bezier arcs, constructions."""

from nipath.geometry.bezier import (
    quad_chord_error,
    quad_length,
    quad_min_radius,
    quad_points,
    quad_subcurve,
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
)
from nipath.geometry.index import SegmentIndex
from nipath.geometry.measurement import cross, point_segment_distance, segment_distance
from nipath.geometry.predicates import points_strictly_inside
from nipath.geometry.tolerance import Tolerance

__all__ = [
    "EnvelopeIndex",
    "MergedObstacle",
    "Region",
    "SegmentIndex",
    "Tolerance",
    "boundary_segments",
    "convex_hull",
    "cross",
    "erode",
    "grow_obstacles",
    "hull_hits",
    "merge_obstacles",
    "point_segment_distance",
    "points_strictly_inside",
    "quad_chord_error",
    "quad_length",
    "quad_min_radius",
    "quad_points",
    "quad_subcurve",
    "segment_distance",
]
