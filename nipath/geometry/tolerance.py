"""Tolerances: the only place where nipath's epsilons live.

Every tolerance is relative to the *scale* of a problem (the largest extent of its
coordinates), so that a map drawn in millimetres behaves exactly like the same map
drawn in metres.  No literal epsilon appears anywhere else in the package.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerance"]

#: Points closer than this (times scale) to a line count as on it.
LINEAR_REL = 1e-9
#: Verifier: two paths must be farther apart than this (times scale), and a path may
#: not go deeper than this into an obstacle.
SEPARATION_REL = 1e-9
#: Planner: chord error allowed when a Bezier arc is sampled for collision checks.
SAMPLE_REL = 1e-5
#: Planner: extra outward shift of every turning point, so that the smoothed arc
#: clears the obstacle corner by a margin the verifier can certify cheaply.
MARGIN_REL = 1e-5
#: Relative slack on curvature: an arc with radius >= R * (1 - CURVATURE_REL) meets R.
CURVATURE_REL = 1e-9
#: Points closer than this (times scale) are one point: pieces shorter are not emitted.
SNAP_REL = 1e-12
#: Rounding of stored coordinates, relative to scale (a few units in the last place).
ROUNDING_REL = 1e-15
#: Angles (radians) below this count as "straight on".
ANGLE_ABS = 1e-9


@dataclass(frozen=True, slots=True)
class Tolerance:
    """Absolute tolerances derived from the scale of one problem.

    Parameters
    ----------
    scale : float
        Characteristic size of the problem in map units (at least 1).

    Examples
    --------
    >>> tol = Tolerance(1000.0)
    >>> round(tol.linear, 12)
    1e-06
    """

    scale: float

    @property
    def linear(self) -> float:
        """Distance below which a point lies on a line or boundary."""
        return LINEAR_REL * self.scale

    @property
    def separation(self) -> float:
        """Smallest gap the verifier accepts between two paths (and obstacle depth)."""
        return SEPARATION_REL * self.scale

    @property
    def snap(self) -> float:
        """Distance below which two points are the same point."""
        return SNAP_REL * self.scale

    @property
    def sample(self) -> float:
        """Chord error of the planner's arc sampling."""
        return SAMPLE_REL * self.scale

    @property
    def margin(self) -> float:
        """Extra outward shift of each turning point."""
        return MARGIN_REL * self.scale

    @property
    def curvature(self) -> float:
        """Relative slack on the turning radius."""
        return CURVATURE_REL

    @property
    def rounding(self) -> float:
        """Absolute rounding error of a stored coordinate."""
        return ROUNDING_REL * self.scale

    @property
    def angle(self) -> float:
        """Angle below which a turn counts as straight on."""
        return ANGLE_ABS
