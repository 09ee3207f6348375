"""Motion timing: when each robot is where along its exact path, and when it arrives.

The request's optional ``motion`` object gives a robot's limits in SI units::

    max_speed           m/s      top speed
    max_accel           m/s^2    speeding up
    max_decel           m/s^2    braking (default: max_accel)
    max_lateral_accel   m/s^2    v^2 / radius on arcs (default: max_accel)
    units_per_meter     -        map units per metre (default 1)

:func:`speed_profile` computes the time-optimal speed along a path of ``line`` and
``quadratic`` pieces: the robot starts and ends at rest, never exceeds ``max_speed``
nor ``sqrt(max_lateral_accel * radius)`` anywhere on an arc, and speeds up and brakes
within the limits (the classic forward / backward pass).

How the arc limit is kept exactly.  The radius of a quadratic arc varies along it.
Each arc is cut into cells of equal parameter step; the speed cap of a cell is taken at
the *smallest* radius over the cell, found in closed form (``|B'|`` is the norm of an
affine function of the parameter, so its minimum over an interval is at the clipped
vertex).  The cap therefore holds at every point of the arc, not only at samples.  The
number of cells is chosen so that a cell's cap is within ``CAP_LOSS`` (1 %) of the
true limit anywhere in the cell (at most 4096 cells per arc; only a cusp-like arc needs
more, and is then slower than optimal, never faster than allowed): the profile is
time-optimal for a limit at most 1 % below the true one.  Within a cell the profile is
the exact optimum for that cell's cap and end speeds (accelerate, cruise, brake), so a
straight line gets the exact trapezoid or triangle.

:func:`timing` turns a response body into per-robot ``times`` (aligned with each
feature's ``geometry`` coordinates, seconds from the robot's own start), durations and
wave start times; :func:`add_timing` writes them into the body.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from nipath._types import BoolArray, FloatArray, IntArray
from nipath.errors import InputError
from nipath.pieces import Piece, steps_for

__all__ = [
    "CAP_LOSS",
    "MAX_LIMIT",
    "MIN_LIMIT",
    "MAX_SCALE",
    "Motion",
    "RobotTiming",
    "SpeedProfile",
    "Timing",
    "add_timing",
    "arc_positions",
    "parse_motion",
    "pieces_from_segments",
    "profile_stations",
    "speed_profile",
    "split_at",
    "timing",
]

#: Largest relative shortfall of a cell's speed cap below the true arc limit.
CAP_LOSS = 0.01
#: Bounds on the number of cells per arc (a cusp-like arc would otherwise ask for more).
_MIN_CELLS = 4
_MAX_CELLS = 4096
#: Speeds (m/s) and accelerations (m/s^2) accepted: beyond these, squares and
#: durations would overflow or underflow.
MIN_LIMIT, MAX_LIMIT = 1e-6, 1e6
#: ``units_per_meter`` must lie in ``[1 / MAX_SCALE, MAX_SCALE]``.
MAX_SCALE = 1e9
_MOTION_KEYS = {"max_speed", "max_accel", "max_decel", "max_lateral_accel", "units_per_meter"}


@dataclass(frozen=True, slots=True)
class Motion:
    """A robot's motion limits (SI units) and the map's scale.

    Attributes
    ----------
    max_speed : float
        m/s.
    max_accel, max_decel : float
        m/s^2.
    max_lateral_accel : float
        m/s^2; on an arc of radius ``r`` metres the speed is at most ``sqrt(a * r)``.
    units_per_meter : float
        Map units per metre.
    """

    max_speed: float
    max_accel: float
    max_decel: float
    max_lateral_accel: float
    units_per_meter: float = 1.0


def _positive(raw: Any, where: str, low: float = MIN_LIMIT, high: float = MAX_LIMIT) -> float:
    if not isinstance(raw, int | float) or isinstance(raw, bool) or not math.isfinite(raw):
        raise InputError(where, f"must be a finite number, got {raw!r}")
    if raw <= 0:
        raise InputError(where, f"must be > 0, got {raw!r}")
    if raw < low:
        raise InputError(where, f"must be >= {low:g}, got {raw!r}")
    if raw > high:
        raise InputError(where, f"must be <= {high:g}, got {raw!r}")
    return float(raw)


def parse_motion(value: Any, where: str = "motion") -> Motion | None:
    """Validate the request's ``motion`` object.

    Parameters
    ----------
    value : dict or None
        The ``motion`` member of a request; ``None`` means no timing.
    where : str, default "motion"
        Location used in error messages.

    Returns
    -------
    Motion or None

    Raises
    ------
    InputError
        If a field is missing, unknown, not a finite number or not positive; its
        ``location`` is e.g. ``motion.max_speed``.

    Examples
    --------
    >>> parse_motion({"max_speed": 2, "max_accel": 0.5})
    Motion(max_speed=2.0, max_accel=0.5, max_decel=0.5, max_lateral_accel=0.5, units_per_meter=1.0)
    >>> parse_motion({"max_speed": 0, "max_accel": 1})
    Traceback (most recent call last):
    ...
    nipath.errors.InputError: motion.max_speed: must be > 0, got 0
    """
    if value is None:
        return None
    if not isinstance(value, dict):
        raise InputError(where, "must be an object with max_speed and max_accel")
    unknown = sorted(set(value) - _MOTION_KEYS)
    if unknown:
        raise InputError(
            f"{where}.{unknown[0]}", f"unknown field; allowed: {', '.join(sorted(_MOTION_KEYS))}"
        )
    for key in ("max_speed", "max_accel"):
        if key not in value:
            raise InputError(f"{where}.{key}", "is required")
    accel = _positive(value["max_accel"], f"{where}.max_accel")

    def opt(key: str, default: float) -> float:
        return default if value.get(key) is None else _positive(value[key], f"{where}.{key}")

    return Motion(
        max_speed=_positive(value["max_speed"], f"{where}.max_speed"),
        max_accel=accel,
        max_decel=opt("max_decel", accel),
        max_lateral_accel=opt("max_lateral_accel", accel),
        units_per_meter=(
            1.0
            if value.get("units_per_meter") is None
            else _positive(
                value["units_per_meter"], f"{where}.units_per_meter", 1.0 / MAX_SCALE, MAX_SCALE
            )
        ),
    )


def pieces_from_segments(segments: Sequence[dict[str, Any]]) -> tuple[Piece, ...]:
    """Return the pieces of a response feature's ``properties.segments``.

    Parameters
    ----------
    segments : list of dict
        ``{"type": "line" | "quadratic", "points": [[x, y], ...]}``.

    Returns
    -------
    tuple of Piece

    Raises
    ------
    ValueError
        For a segment of another type or size: its timing and NURBS would be wrong.

    Examples
    --------
    >>> pieces_from_segments([{"type": "line", "points": [[0, 0], [3, 4]]}])[0].length()
    5.0
    """
    out = []
    for s in segments:
        points = np.asarray(s["points"], dtype=float)
        size = {"line": 2, "quadratic": 3}.get(s["type"])
        if size is None or points.shape != (size, 2):
            raise ValueError(f"segment {s['type']!r} with {len(points)} points is not supported")
        out.append(Piece("line" if size == 2 else "quadratic", points))
    return tuple(out)


@dataclass(frozen=True)
class _Arcs:
    """The pieces of a path as quadratics ``B(t)``, with the terms of their closed forms.

    ``B'(t) = 2 (a + t c)`` with ``a = p1 - p0`` and ``c = p2 - 2 p1 + p0``; a line is
    the quadratic with its middle control point at the midpoint (``c = 0``).
    """

    a: FloatArray
    c: FloatArray
    #: Lines, and arcs whose control points are collinear: no lateral limit.
    straight: BoolArray
    #: ``|a x c|``, ``c.c``, ``|a|``.
    axc: FloatArray
    cc: FloatArray
    norm_a: FloatArray
    #: Arc length of each piece, and before it (map units).
    lengths: FloatArray
    offsets: FloatArray

    def along(self, k: IntArray, t: FloatArray) -> FloatArray:
        """Return the arc length from the start of pieces ``k`` to parameters ``t``.

        ``|B'| = 2 |c| sqrt(s^2 + h^2)`` with ``s = t + a.c / c.c`` and
        ``h = |a x c| / c.c``; its primitive is ``|c| (s sqrt(s^2 + h^2) + h^2 asinh(s/h))``.
        """
        cc = self.cc[k]
        flat = cc == 0.0
        safe = np.where(flat, 1.0, cc)
        h = self.axc[k] / safe
        s0 = np.einsum("ij,ij->i", self.a[k], self.c[k]) / safe
        h_safe = np.where(h > 0.0, h, 1.0)

        def prim(s: FloatArray) -> FloatArray:
            tail = np.where(h > 0.0, h * h * np.arcsinh(s / h_safe), 0.0)
            return s * np.hypot(s, h) + tail  # type: ignore[no-any-return]

        curved = np.sqrt(safe) * (prim(s0 + t) - prim(s0))
        return np.where(flat, 2.0 * self.norm_a[k] * t, curved)

    def cells(self) -> tuple[IntArray, FloatArray, FloatArray]:
        """Return the cells of the speed caps: piece index and parameter span of each.

        A straight piece is one cell.  On an arc, over a step ``dt`` ``|w|`` changes by
        at most ``|c| dt`` (``w = a + t c``), so the cap ``~ |w|^1.5`` of a cell is within
        ``1.5 |c| dt / min|w|`` of its largest value: the step keeps that below
        ``CAP_LOSS``.
        """
        w_min = np.hypot(*(self.a + self._vertex(0.0, 1.0)[:, None] * self.c).T)
        with np.errstate(divide="ignore", invalid="ignore"):
            want = np.ceil(1.5 * np.sqrt(self.cc) / (CAP_LOSS * w_min))
        want = np.where(w_min > 0.0, want, _MAX_CELLS)
        n = np.where(self.straight, 1, np.clip(want, _MIN_CELLS, _MAX_CELLS)).astype(np.int64)
        k = np.repeat(np.arange(len(n)), n)
        j = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        return k, j / n[k], (j + 1) / n[k]

    def _vertex(self, lo: ArrayLike, hi: ArrayLike, k: IntArray | None = None) -> FloatArray:
        """Where ``|w(t)|`` is smallest on ``[lo, hi]``: the vertex ``-a.c / c.c``, clipped."""
        k = np.arange(len(self.cc)) if k is None else k
        safe = np.where(self.cc[k] > 0.0, self.cc[k], 1.0)
        vertex = -np.einsum("ij,ij->i", self.a[k], self.c[k]) / safe
        return np.clip(vertex, lo, hi)  # type: ignore[no-any-return]

    def min_radius(self, k: IntArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
        """Return the smallest radius of curvature of pieces ``k`` over ``[lo, hi]``.

        ``rho(t) = 2 |w(t)|^3 / |a x c|``; ``|w|`` is convex in ``t``, so it is smallest
        at the vertex clipped into the span.
        """
        w = self.a[k] + self._vertex(lo, hi, k)[:, None] * self.c[k]
        # A straight piece (a x c = 0) divides by 0, or 0 by 0 where w vanishes too:
        # either is replaced by inf below.
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = 2.0 * np.hypot(w[:, 0], w[:, 1]) ** 3 / self.axc[k]
        return np.where(self.straight[k], np.inf, rho)


def _arcs(pieces: Sequence[Piece]) -> _Arcs:
    line = np.array([p.kind == "line" for p in pieces])
    p0 = np.array([p.points[0] for p in pieces])
    p2 = np.array([p.points[-1] for p in pieces])
    p1 = np.array(
        [0.5 * (p.points[0] + p.points[1]) if p.kind == "line" else p.points[1] for p in pieces]
    )
    a = p1 - p0
    # A line's c is 0 exactly (its midpoint would leave rounding noise in it).
    c = np.where(line[:, None], 0.0, p2 - 2.0 * p1 + p0)
    axc = np.abs(a[:, 0] * c[:, 1] - a[:, 1] * c[:, 0])
    cc = np.einsum("ij,ij->i", c, c)
    norm_a = np.hypot(a[:, 0], a[:, 1])
    base = _Arcs(a, c, line | (axc == 0.0), axc, cc, norm_a, np.zeros(0), np.zeros(0))
    k = np.arange(len(pieces))
    lengths = base.along(k, np.ones(len(pieces)))
    offsets = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    return _Arcs(a, c, base.straight, axc, cc, norm_a, lengths, offsets)


@dataclass(frozen=True)
class SpeedProfile:
    """A time-optimal speed profile along a path, in metres and seconds.

    The path is cut into cells ``[stations[i], stations[i+1]]``; in cell ``i`` the
    speed is ``min(caps[i], sqrt(speeds[i]^2 + 2 a x), sqrt(speeds[i+1]^2 + 2 d (L - x)))``
    at distance ``x`` into the cell of length ``L``.

    Attributes
    ----------
    stations : (n + 1,) ndarray
        Arc length of the cell boundaries from the start, metres.
    speeds : (n + 1,) ndarray
        Speed at the cell boundaries, m/s (0 at both ends).
    caps : (n,) ndarray
        Speed cap of each cell, m/s.
    node_times : (n + 1,) ndarray
        Time at the cell boundaries, s.
    accel, decel : float
        m/s^2.
    """

    stations: FloatArray
    speeds: FloatArray
    caps: FloatArray
    node_times: FloatArray
    accel: float
    decel: float

    @property
    def length(self) -> float:
        """Path length, metres."""
        return float(self.stations[-1])

    @property
    def duration(self) -> float:
        """Time from start to arrival, s."""
        return float(self.node_times[-1])

    def _locate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Return, per query: cell index, offset in cell, time and speed at that offset."""
        q = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self.stations, q, side="right") - 1, 0, len(self.caps) - 1)
        x = q - self.stations[i]
        t, v = _cell_motion(
            self.speeds[i],
            self.speeds[i + 1],
            self.caps[i],
            self.stations[i + 1] - self.stations[i],
            self.accel,
            self.decel,
            x,
        )
        return i, x, t, v

    def time_at(self, s: ArrayLike) -> FloatArray:
        """Return the time (s from the start) at which arc length ``s`` (metres) is reached.

        Parameters
        ----------
        s : array_like of float
            Metres from the start of the path, clipped to ``[0, length]``.

        Returns
        -------
        ndarray of float
        """
        i, _, t, _ = self._locate(s)
        return self.node_times[i] + t

    def speed_at(self, s: ArrayLike) -> FloatArray:
        """Return the speed (m/s) at arc length ``s`` (metres).

        Parameters
        ----------
        s : array_like of float

        Returns
        -------
        ndarray of float
        """
        return self._locate(s)[3]


def _cell_motion(
    v0: FloatArray,
    v1: FloatArray,
    cap: FloatArray,
    length: FloatArray,
    a: float,
    d: float,
    x: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Return time and speed at offset ``x`` into cells: accelerate, cruise, brake.

    All arguments broadcast.  The peak is where the acceleration curve from ``v0``
    meets the braking curve into ``v1``, or ``cap`` if that is lower.
    """
    xm = np.clip((v1 * v1 - v0 * v0 + 2.0 * d * length) / (2.0 * (a + d)), 0.0, length)
    peak = np.minimum(cap, np.sqrt(v0 * v0 + 2.0 * a * xm))
    x1 = np.clip((peak * peak - v0 * v0) / (2.0 * a), 0.0, length)
    x2 = np.clip(length - (peak * peak - v1 * v1) / (2.0 * d), x1, length)
    va = np.sqrt(v0 * v0 + 2.0 * a * np.minimum(x, x1))
    t_acc = (va - v0) / a
    vp = np.sqrt(v0 * v0 + 2.0 * a * x1)  # the peak as reached (equal to ``peak`` up to rounding)
    # Cruise time; a zero-length cruise has no time even at zero speed.
    cruise = np.clip(x, x1, x2) - x1
    t_cru = np.divide(cruise, vp, out=np.zeros_like(cruise), where=cruise > 0.0)
    v2 = np.sqrt(v1 * v1 + 2.0 * d * (length - x2))
    vb = np.sqrt(np.maximum(0.0, v1 * v1 + 2.0 * d * (length - np.maximum(x, x2))))
    t_dec = (v2 - vb) / d
    speed = np.where(x <= x1, va, np.where(x <= x2, vp, vb))
    return t_acc + t_cru + t_dec, speed


def arc_positions(pieces: Sequence[Piece], index: int, t: ArrayLike) -> FloatArray:
    """Return the arc length (map units) from the path's start to parameters of one piece.

    Parameters
    ----------
    pieces : sequence of Piece
    index : int
        Which piece.
    t : array_like of float
        Parameters in ``[0, 1]`` on that piece.

    Returns
    -------
    ndarray of float

    Examples
    --------
    >>> line = Piece("line", np.array([[0., 0.], [4., 0.]]))
    >>> arc_positions((line, line), 1, [0.5]).tolist()
    [6.0]
    """
    arcs = _arcs(pieces)
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    k = np.full(len(tt), index)
    return arcs.offsets[index] + arcs.along(k, tt)  # type: ignore[no-any-return]


#: Stations of :func:`profile_stations` along a path.
_PACE_STATIONS = 129


def profile_stations(pieces: Sequence[Piece], motion: Motion) -> tuple[FloatArray, FloatArray]:
    """Return a path's time-optimal profile at evenly spaced stations, for pacing.

    Parameters
    ----------
    pieces : sequence of Piece
        The exact path, in map units.
    motion : Motion

    Returns
    -------
    stations : ndarray
        Arc lengths in map units, from 0 to the length, increasing.
    times : ndarray
        Seconds from the start (at rest) to each station, increasing.

    Examples
    --------
    >>> line = Piece("line", np.array([[0., 0.], [10., 0.]]))
    >>> s, t = profile_stations([line], Motion(2.0, 1.0, 1.0, 1.0))
    >>> float(s[-1]), round(float(t[-1]), 9)
    (10.0, 7.0)
    """
    profile = speed_profile(pieces, motion)
    stations = np.linspace(0.0, profile.length * motion.units_per_meter, _PACE_STATIONS)
    times = np.asarray(profile.time_at(stations / motion.units_per_meter), dtype=float)
    return stations, times


def speed_profile(pieces: Sequence[Piece], motion: Motion) -> SpeedProfile:
    """Return the time-optimal speed profile along a path, starting and ending at rest.

    Parameters
    ----------
    pieces : sequence of Piece
        The exact path, end to end, in map units.
    motion : Motion

    Returns
    -------
    SpeedProfile

    Notes
    -----
    Forward pass: with node caps ``u`` (0 at both ends), the fastest speed reachable at
    node ``i`` is ``min_j<=i (u_j^2 + 2 a (s_i - s_j))``, a running minimum; the backward
    pass is the same with ``d`` from the end.  Both are vectorised.

    Examples
    --------
    A 10 m line at 2 m/s with 1 m/s^2: 2 s to speed up, 3 s cruising, 2 s braking.

    >>> line = Piece("line", np.array([[0., 0.], [10., 0.]]))
    >>> speed_profile([line], Motion(2.0, 1.0, 1.0, 1.0)).duration
    7.0
    """
    return _profile(_arcs(pieces), motion, np.zeros(0, dtype=np.int64))[0]


def _profile(
    arcs: _Arcs, motion: Motion, stops: IntArray, v0: float = 0.0
) -> tuple[SpeedProfile, IntArray]:
    """Return the profile along pieces laid end to end, at rest where ``stops`` begin.

    ``stops`` are indices of pieces that begin a new path: so the paths of many robots
    are timed in one vectorised pass, one after the other on a single arc-length axis
    (a stop at rest between two paths cuts every influence of one on the other).
    Also returns the node index where each stop's path begins.  ``v0`` (m/s) is the
    speed at the very start (a robot already driving), capped by the first cell's
    limit and by what the brakes allow before the next stop.
    """
    upm = motion.units_per_meter
    k, lo, hi = arcs.cells()
    s = np.concatenate([[0.0], (arcs.offsets[k] + arcs.along(k, hi)) / upm])
    radius = arcs.min_radius(k, lo, hi) / upm
    c = np.minimum(motion.max_speed, np.sqrt(motion.max_lateral_accel * radius))
    # Node caps: the smaller of the two cells they join; at rest at both ends.
    u = np.concatenate([[min(v0, float(c[0]))], np.minimum(c[:-1], c[1:]), [0.0]])
    # Node i begins cell i: the first cell of each stop's first piece.
    starts = np.searchsorted(k, stops)
    u[starts] = 0.0
    a, d = motion.max_accel, motion.max_decel
    fwd = 2.0 * a * s + np.minimum.accumulate(u * u - 2.0 * a * s)
    bwd = -2.0 * d * s + np.minimum.accumulate((u * u + 2.0 * d * s)[::-1])[::-1]
    v = np.sqrt(np.maximum(0.0, np.minimum(fwd, bwd)))
    v[-1] = 0.0
    if v0 <= 0.0:
        v[0] = 0.0
    v[starts] = 0.0
    lengths = np.diff(s)
    dt, _ = _cell_motion(v[:-1], v[1:], c, lengths, a, d, lengths)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    return SpeedProfile(s, v, c, times, a, d), starts


@dataclass(frozen=True, slots=True)
class RobotTiming:
    """When one planned robot moves.

    Attributes
    ----------
    robot_id : str
    wave : int
        1-based.
    start_s : float
        When it leaves its source, s after the first start.
    duration_s : float
        From leaving its source to arriving at rest, s (holds included).
    times : tuple of float
        One time per ``geometry`` coordinate, s from the robot's own start.
    holds : tuple of (float, float, float)
        Where it stands still part way and when: ``(at, from_s, until_s)``, arc length
        in map units and times from its own start.
    """

    robot_id: str
    wave: int
    start_s: float
    duration_s: float
    times: tuple[float, ...]
    holds: tuple[tuple[float, float, float], ...] = ()


@dataclass(frozen=True, slots=True)
class Timing:
    """The timing of a whole plan.

    Attributes
    ----------
    robots : dict of str to RobotTiming
        Planned robots only, by id.
    makespan_s : float
        When the last robot arrives (0 if none is planned).
    """

    robots: dict[str, RobotTiming]
    makespan_s: float


def _wave(props: dict[str, Any]) -> int:
    wave = props.get("wave")
    return 1 if wave is None else int(wave)


def timing(body: dict[str, Any], motion: Motion, *, clocks: dict[str, Any] | None = None) -> Timing:
    """Return the speed-profile timing of every planned robot of a response body.

    Parameters
    ----------
    body : dict
        A response body of :func:`nipath.plan_json` (not modified).  Features without a
        ``properties.wave`` count as wave 1.
    motion : Motion
    clocks : dict, optional
        Filled, for a body with waits, with each robot's clock: a function from arc
        lengths (map units, an array) to the times (s from the plan's start) it is
        there, having left every hold before (:func:`nipath.chaining.advance` inverts
        it).

    Returns
    -------
    Timing

    Raises
    ------
    ValueError
        If a feature's ``geometry`` does not sample its ``segments`` the way
        :func:`nipath.pieces.sample_path` does (the times could not be aligned).

    Notes
    -----
    With ``properties.waits`` (every body of :func:`nipath.plan_json`), each robot
    drives its time-optimal profile and stops at rest where a wait holds it (braking as
    late as it can), until every robot it waits for there has reached the wait's
    ``distance``; ``times`` and ``duration_s`` include the holds.  A body without
    waits is timed by waves: wave ``k`` starts when the last robot of the wave before
    it has arrived; the first wave starts at 0.
    """
    chord = float(body["summary"]["chord_error"])
    found: list[tuple[str, int, float, tuple[float, ...]]] = []
    stations: dict[str, FloatArray] = {}
    planned = [
        f for f in body["features"] if f["properties"].get("status") in ("planned", "committed")
    ]
    paths = [pieces_from_segments(f["properties"]["segments"]) for f in planned]
    if paths:
        # Every path in one pass, laid end to end (see _profile).
        first = np.cumsum([0] + [len(p) for p in paths])
        arcs = _arcs([piece for path in paths for piece in path])
        profile, begin = _profile(arcs, motion, first[1:-1])
        begin = np.concatenate([[0], begin, [len(profile.stations) - 1]])
    for r, (feature, pieces) in enumerate(zip(planned, paths, strict=True)):
        props = feature["properties"]
        n = np.array([steps_for(p, chord) for p in pieces])
        if 1 + int(n.sum()) != len(feature["geometry"]["coordinates"]):
            raise ValueError(
                f"robot {props['robot_id']!r}: its geometry has "
                f"{len(feature['geometry']['coordinates'])} points, its segments sample to "
                f"{1 + int(n.sum())}"
            )
        k = first[r] + np.repeat(np.arange(len(n)), n)
        u = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n) + 1) / n[k - first[r]]
        s = np.concatenate([[arcs.offsets[first[r]]], arcs.offsets[k] + arcs.along(k, u)])
        t0, t1 = profile.node_times[begin[r]], profile.node_times[begin[r + 1]]
        t = profile.time_at(s / motion.units_per_meter) - t0
        duration = float(t1 - t0)
        t[0], t[-1] = 0.0, duration
        found.append((str(props["robot_id"]), _wave(props), duration, tuple(t.tolist())))
        stations[str(props["robot_id"])] = s - s[0]  # from its own source (laid end to end)
    if any("waits" in f["properties"] for f in planned):
        return _timing_by_waits(planned, paths, found, stations, motion, clocks)
    starts: dict[int, float] = {}
    clock = 0.0
    for wave in sorted({w for _, w, _, _ in found}):
        starts[wave] = clock
        clock += max(d for _, w, d, _ in found if w == wave)
    robots = {
        rid: RobotTiming(rid, wave, starts[wave], duration, times)
        for rid, wave, duration, times in found
    }
    return Timing(robots, clock)


def arc_stations(pieces: Sequence[Piece], chord_error: float) -> FloatArray:
    """Return the arc length (map units) at every point :func:`sample_path` gives.

    Parameters
    ----------
    pieces : sequence of Piece
    chord_error : float
        As for the response's ``geometry`` (``summary.chord_error``).

    Returns
    -------
    ndarray of float
        One arc length per ``geometry`` coordinate, from 0 to the path's length: what
        ``properties.times`` is aligned with.

    Examples
    --------
    >>> line = Piece("line", np.array([[0.0, 0.0], [10.0, 0.0]]))
    >>> arc_stations([line, line], 0.01).tolist()
    [0.0, 10.0, 20.0]
    """
    arcs = _arcs(pieces)
    n = np.array([steps_for(p, chord_error) for p in pieces])
    k = np.repeat(np.arange(len(n)), n)
    u = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n) + 1) / n[k]
    out: FloatArray = np.concatenate([[0.0], arcs.offsets[k] + arcs.along(k, u)])
    return out


def split_at(pieces: Sequence[Piece], at: Sequence[float]) -> tuple[list[Piece], list[int]]:
    """Cut ``pieces`` at arc lengths ``at`` (map units, ascending, inside the path).

    Parameters
    ----------
    pieces : sequence of Piece
    at : sequence of float

    Returns
    -------
    pieces : list of Piece
        The same path; the two halves of a cut piece share their joining point exactly
        (lines cut exactly, arcs by de Casteljau at the parameter of that length).
    begins : list of int
        Per cut, the index of the piece that begins there.

    Examples
    --------
    >>> line = Piece("line", np.array([[0.0, 0.0], [10.0, 0.0]]))
    >>> parts, begins = split_at([line], [4.0])
    >>> [p.points.tolist() for p in parts], begins
    ([[[0.0, 0.0], [4.0, 0.0]], [[4.0, 0.0], [10.0, 0.0]]], [1])
    """
    src = list(pieces)
    if not at:
        return src, []
    # Every cut's piece and parameter on the pieces as given, from one measure of them.
    arcs = _arcs(src)
    ends = arcs.offsets + arcs.lengths
    where: list[tuple[int, float | None]] = []  # (piece, parameter; None: at its start)
    inside: list[tuple[int, int, float]] = []  # (cut, piece, arc length into the piece)
    for a in at:
        k = int(np.searchsorted(ends, a, side="left"))
        k = min(k, len(src) - 1)
        rest = a - float(arcs.offsets[k])
        if rest <= 0.0:
            where.append((k, None))
        elif rest >= float(arcs.lengths[k]):
            where.append((k + 1, None))
        else:
            inside.append((len(where), k, rest))
            where.append((k, 0.0))
    if inside:
        # The parameters at those arc lengths, every cut at once: bracketed on a grid
        # (the length grows with t), then Newton's steps with the exact speed
        # |B'(t)| = 2 |a + t c|.
        ks = np.array([k for _, k, _ in inside])
        rests = np.array([r for _, _, r in inside])
        grid = np.linspace(0.0, 1.0, 129)
        along = arcs.along(np.repeat(ks, len(grid)), np.tile(grid, len(ks)))
        along = along.reshape(len(ks), len(grid))
        j = np.clip([int(np.searchsorted(row, r)) for row, r in zip(along, rests, strict=True)],
                    1, len(grid) - 1)  # fmt: skip
        rows = np.arange(len(ks))
        lo, hi = along[rows, j - 1], along[rows, j]
        span = hi - lo
        frac = np.divide(rests - lo, span, out=np.zeros(len(ks)), where=span > 0)
        t = grid[j - 1] + frac * (grid[j] - grid[j - 1])
        live = np.ones(len(ks), dtype=bool)
        for _ in range(4):
            speed = 2.0 * np.hypot(*(arcs.a[ks] + t[:, None] * arcs.c[ks]).T)
            live &= speed > 0.0
            step = np.divide(arcs.along(ks, t) - rests, speed, out=np.zeros(len(ks)),
                             where=live)  # fmt: skip
            t = np.clip(t - step, 0.0, 1.0)
        for (n, k, _), tk in zip(inside, t.tolist(), strict=True):
            where[n] = (k, tk)
    cuts: dict[int, list[float]] = {}
    for k, tk in where:
        if tk is not None and 0.0 < tk < 1.0:
            cuts.setdefault(k, []).append(tk)
    out: list[Piece] = []
    first: list[int] = []  # where each given piece begins in ``out``
    at_param: dict[tuple[int, float], int] = {}
    for k, piece in enumerate(src):
        first.append(len(out))
        done = 0.0  # the parameter where what is left of the piece begins
        p = piece.points
        for t in sorted(set(cuts.get(k, []))):
            # What is left is the piece on [done, 1], parametrised again from 0.
            u = (t - done) / (1.0 - done)
            if piece.kind == "line":
                m = p[0] + u * (p[1] - p[0])
                head, p = np.array([p[0], m]), np.array([m, p[1]])
            else:
                q1 = (1 - u) * p[0] + u * p[1]
                r1 = (1 - u) * p[1] + u * p[2]
                m = (1 - u) * q1 + u * r1
                head, p = np.array([p[0], q1, m]), np.array([m, r1, p[2]])
            out.append(Piece(piece.kind, head))
            at_param[(k, t)] = len(out)
            done = t
        out.append(piece if done == 0.0 else Piece(piece.kind, p))
    first.append(len(out))
    begins = []
    for k, tk in where:
        if tk is None or tk <= 0.0:
            begins.append(first[k])
        elif tk >= 1.0:
            begins.append(first[k + 1])
        else:
            begins.append(at_param[(k, tk)])
    return out, begins


def _timing_by_waits(
    planned: list[dict[str, Any]],
    paths: list[tuple[Piece, ...]],
    found: list[tuple[str, int, float, tuple[float, ...]]],
    stations: dict[str, FloatArray],
    motion: Motion,
    clocks: dict[str, Any] | None = None,
) -> Timing:
    """Time the nominal execution of the waits.

    Every robot drives its time-optimal profile and stops where a wait holds it,
    braking as late as it can, until it is released.

    Robots are settled in the order of their waits (a certified plan has no cycle).  A
    robot's holds that bind (it would pass the point before its release) become stops
    at rest in its profile; a stop can delay it past a later hold, which may then bind
    too, so the stops are found again until none is added.
    """
    upm = motion.units_per_meter
    ids = [str(f["properties"]["robot_id"]) for f in planned]
    pieces = dict(zip(ids, paths, strict=True))
    wave = {rid: w for rid, w, _, _ in found}
    waits = {
        str(f["properties"]["robot_id"]): [
            (float(w["at"]), str(w["robot_id"]), float(w["distance"]))
            for w in f["properties"]["waits"] or []
        ]
        for f in planned
    }
    # A committed robot may be driving already (its speed now, m/s).
    moving = {
        str(f["properties"]["robot_id"]): float(f["properties"].get("speed") or 0.0)
        for f in planned
        if f["properties"].get("status") == "committed"
    }
    clock: dict[str, Any] = {}  # rid -> function of arc length (map units) to time
    memo: dict[str, tuple[Any, Any, RobotTiming]] = {}  # rid -> (releases, clock, timing)

    def settle(rid: str) -> RobotTiming:
        s = stations[rid]
        length = float(s[-1])
        release: dict[float, float] = {}
        # When each robot waited for is where the waits say, asked once per robot.
        asked: dict[str, list[tuple[float, float]]] = {}
        for at, other, d in waits[rid]:
            asked.setdefault(other, []).append((at, d))
        for other, pairs in asked.items():
            # Not timed yet: no later than 0 for now (raised when it is).
            dist = np.array([d for _, d in pairs])
            when = clock[other](dist) if other in clock else np.zeros(len(pairs))
            for (at, _), t_other in zip(pairs, when.tolist(), strict=True):
                release[at] = max(release.get(at, 0.0), t_other)
        start = release.pop(0.0, 0.0)
        # Held where it is now: it stands, whatever its speed was.
        v0 = moving.get(rid, 0.0) if start <= 0.0 else 0.0
        holds = sorted(a for a in release if 0.0 < a < length)
        key = (start, v0, tuple((a, release[a]) for a in holds))
        if memo.get(rid, (None,))[0] == key:
            # The same releases as last time (a robot it waits for changed elsewhere).
            clock[rid] = memo[rid][1]
            return memo[rid][2]
        binding: list[float] = []
        while True:
            cut, begins = split_at(pieces[rid], binding)
            profile, _ = _profile(_arcs(cut), motion, np.array(begins, dtype=np.int64), v0)
            extra = {}
            late = 0.0
            added = False
            drive = profile.time_at(np.array(holds, dtype=float) / upm).tolist() if holds else []
            for a, alone in zip(holds, drive, strict=True):
                arrive = start + late + alone
                if a in binding:
                    leave = max(arrive, release[a])
                    extra[a] = leave - arrive
                    late += leave - arrive
                elif arrive < release[a]:
                    binding = sorted([*binding, a])
                    added = True
                    break
            if not added:
                break
        stops = np.array(sorted(extra), dtype=float)
        waited = np.array([extra[a] for a in sorted(extra)], dtype=float)

        def at_time(xs: FloatArray, profile: SpeedProfile = profile) -> FloatArray:
            # A distance equal to the length (the reported one, which may differ from
            # these stations in the last digits) means arrived.
            xs = np.maximum(np.asarray(xs, dtype=float), 0.0)
            done = xs >= length * (1.0 - 1e-9)
            held = np.concatenate([[0.0], np.cumsum(waited)])
            passed = held[np.searchsorted(stops, xs, side="left")] if len(stops) else 0.0
            driving = start + passed + profile.time_at(np.minimum(xs, length) / upm)
            out: FloatArray = np.where(
                done, start + float(waited.sum()) + profile.duration, driving
            )
            return out

        clock[rid] = at_time
        t = profile.time_at(s / upm)
        if len(stops):
            # The holds passed before each station (stops sorted, strictly before).
            held = np.concatenate([[0.0], np.cumsum(waited)])
            t = t + held[np.searchsorted(stops, s, side="left")]
        # At rest at both ends: the last time is the profile's own end (near rest a
        # rounding of the last station's length would move it by far more).
        duration = profile.duration + float(waited.sum())
        t[0], t[-1] = 0.0, duration
        arrive = profile.time_at(stops / upm) if len(stops) else np.zeros(0)
        before = np.concatenate([[0.0], np.cumsum(waited)])[: len(stops)]
        stood = tuple(
            (float(a), float(t0 + b), float(t0 + b + w))
            for a, t0, b, w in zip(stops, arrive, before, waited, strict=True)
            if w > 0.0
        )
        done = RobotTiming(rid, wave[rid], start, duration, tuple(t.tolist()), stood)
        memo[rid] = (key, at_time, done)
        return done

    # Robots may wait for each other at different places (A for B here, B for A
    # further on): time them until nothing changes.  Release times only grow, so this
    # reaches the earliest timing the waits allow; the waits of a certified plan admit
    # one, and a cycle of waits is caught by the bound on the rounds.
    robots: dict[str, RobotTiming] = {}
    waiting_on: dict[str, set[str]] = {rid: set() for rid in ids}
    for rid in ids:
        for _, other, _ in waits[rid]:
            waiting_on[other].add(rid)
    # First in an order where robots come after those they wait for (Kahn's, taking
    # the first left where a cycle of robots waiting at different places stops it), so
    # that most are timed once.
    todo: list[str] = []
    blocking = {rid: {o for _, o, _ in waits[rid] if o != rid and o in waiting_on} for rid in ids}
    missing = {rid: len(blocking[rid]) for rid in ids}  # robots it waits for, not placed
    ready = [rid for rid in ids if not missing[rid]]
    placed: set[str] = set()
    rest = list(ids)
    while len(todo) < len(ids):
        if ready:
            rid = ready.pop(0)
        else:
            # A cycle of robots waiting at different places: the one waiting for the
            # fewest robots not placed yet goes next (timed again when they are).
            rest = [r for r in rest if r not in placed]
            rid = min(rest, key=lambda r: missing[r])
        if rid in placed:
            continue
        placed.add(rid)
        todo.append(rid)
        for later in sorted(waiting_on[rid]):
            if later != rid and later not in placed:
                missing[later] -= 1
                if missing[later] == 0:
                    ready.append(later)
    queued = set(todo)
    budget = (len(ids) + 1) * (sum(len(w) for w in waits.values()) + 2)
    while todo:
        budget -= 1
        if budget < 0:
            raise ValueError("the waits form a cycle: no execution brings every robot home")
        rid = todo.pop(0)
        queued.discard(rid)
        new = settle(rid)
        old = robots.get(rid)
        robots[rid] = new
        if old is None or old.start_s != new.start_s or old.times != new.times:
            for later in sorted(waiting_on[rid]):
                if later not in queued:
                    todo.append(later)
                    queued.add(later)
    makespan = max((r.start_s + r.duration_s for r in robots.values()), default=0.0)
    if clocks is not None:
        clocks.update(clock)
    return Timing({rid: robots[rid] for rid in ids}, makespan)


def add_timing(body: dict[str, Any], motion: Motion) -> None:
    """Write the timing into a response body, in place.

    Every feature gets ``properties.start_s``, ``properties.duration_s``,
    ``properties.times`` and ``properties.holds`` (``null`` for discarded robots), and
    the summary gets ``makespan_s``.

    Parameters
    ----------
    body : dict
        A response body of :func:`nipath.plan_json`; modified.
    motion : Motion

    Examples
    --------
    >>> body = {"summary": {"chord_error": 0.01}, "features": [{"geometry": {
    ...     "coordinates": [[0, 0], [10, 0]]}, "properties": {"robot_id": "a",
    ...     "status": "planned", "segments": [{"type": "line", "points": [[0, 0], [10, 0]]}]}}]}
    >>> add_timing(body, Motion(2.0, 1.0, 1.0, 1.0))
    >>> body["features"][0]["properties"]["times"], body["summary"]["makespan_s"]
    ([0.0, 7.0], 7.0)
    """
    result = timing(body, motion)
    for feature in body["features"]:
        props = feature["properties"]
        r = result.robots.get(str(props.get("robot_id")))
        props["start_s"] = None if r is None else r.start_s
        props["duration_s"] = None if r is None else r.duration_s
        props["times"] = None if r is None else list(r.times)
        props["holds"] = (
            None
            if r is None
            else [
                {"at": a, "from_s": r.start_s + t0, "until_s": r.start_s + t1}
                for a, t0, t1 in r.holds
            ]
        )
    body["summary"]["makespan_s"] = result.makespan_s
