"""Tolerances: the only place where nipath's epsilons live.

Every tolerance is relative to the *scale* of a problem (the largest extent of its
coordinates, not their magnitude), so that a map drawn in millimetres behaves exactly
like the same map drawn in metres, and a map far from the origin like the same map
near it.  Far from the origin a float coordinate carries an absolute rounding error of
about ``2**-52 * |x|``; the tolerances never go below a few hundred of those units, so
that rounding cannot decide what touches what.  No literal epsilon appears anywhere
else in the package.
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
#: Units in the last place of the largest coordinate below which no linear tolerance goes.
NOISE_ULPS = 64.0
#: Coordinates farther than this many extents from the origin are refused: the
#: rounding noise would then pass 1.4e-5 of the extent (and the margins 100 times that).
MAX_OFFSET_RATIO = 1e9
_EPS = 2.0**-52


@dataclass(frozen=True, slots=True)
class Tolerance:
    """Absolute tolerances derived from the scale of one problem.

    Parameters
    ----------
    scale : float
        Characteristic size of the problem in map units (its largest extent, > 0).
    magnitude : float, optional
        Largest absolute coordinate; sets the floor of rounding noise (default 0).

    Examples
    --------
    >>> tol = Tolerance(1000.0)
    >>> round(tol.linear, 12)
    1e-06
    >>> far = Tolerance(1000.0, magnitude=1e8)
    >>> far.linear > tol.linear, far.sample == tol.sample
    (True, True)
    """

    scale: float
    magnitude: float = 0.0

    @property
    def noise(self) -> float:
        """Absolute rounding noise of a coordinate of this problem, times a safety factor."""
        return NOISE_ULPS * _EPS * self.magnitude

    @property
    def noisy(self) -> bool:
        """Whether rounding noise, not the extent, sets the linear tolerance (far out).

        There a shrink by the tolerances is a few dozen units in the last place of the
        coordinates, which GEOS cannot always do in place (see
        :func:`nipath.geometry.shrink`).
        """
        return self.noise > LINEAR_REL * self.scale

    @property
    def linear(self) -> float:
        """Distance below which a point lies on a line or boundary."""
        return max(LINEAR_REL * self.scale, self.noise)

    @property
    def separation(self) -> float:
        """Smallest gap the verifier accepts between two paths (and obstacle depth)."""
        return max(SEPARATION_REL * self.scale, self.noise)

    @property
    def snap(self) -> float:
        """Distance below which two points are the same point."""
        return max(SNAP_REL * self.scale, self.noise / 64.0)

    @property
    def sample(self) -> float:
        """Chord error of the planner's arc sampling."""
        return max(SAMPLE_REL * self.scale, 100.0 * self.linear)

    @property
    def margin(self) -> float:
        """Extra outward shift of each turning point."""
        return max(MARGIN_REL * self.scale, 100.0 * self.linear)

    @property
    def curvature(self) -> float:
        """Relative slack on the turning radius."""
        return CURVATURE_REL

    @property
    def rounding(self) -> float:
        """Absolute rounding error of a stored coordinate."""
        return max(ROUNDING_REL * self.scale, 2.0 * _EPS * self.magnitude)

    @property
    def angle(self) -> float:
        """Angle below which a turn counts as straight on."""
        return ANGLE_ABS
