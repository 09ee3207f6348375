"""The verifier: an independent, conservative check of every promise a plan makes.

It reads a plan in its JSON form (the response body of :func:`nipath.plan_json`) and
checks, on the exact pieces, that every planned path

* starts at its robot's source and ends at its destination,
* is a chain of lines and quadratic arcs with matching ends and, when the turning radius
  is positive, matching tangents (G1; with ``R = 0`` a path is a polyline),
* turns no tighter than the turning radius (``curvature`` smoothing) and reports its
  true minimum radius and length,
* stays inside the bounds and out of every obstacle's interior,
* keeps the separation from every other robot at all times, under every execution
  that honours the waits (``properties.waits``; any speeds, pauses and delays): robots
  that no wait orders must keep their whole paths apart, the others are checked in
  their coordination space by :mod:`nipath.coordination`, which also rejects malformed
  waits and waits that deadlock; ``properties.wave`` is information only, and
* keeps the separation from every robot that is not planned (it stands at its source).

It is written apart from the planner on purpose: it uses the obstacles as given (merged
by shapely, not by the planner's code), measures distances with GEOS rather than the
planner's numpy kernels, and computes curvature with the closed form of Deddi, Everett
and Lazard rather than the planner's.  Arcs are checked through chords whose error is
bounded by ``|p0 - 2 p1 + p2| / (4 n^2)``; a chord too close to call is split until it
is certified or the split budget runs out, so the verifier may reject a valid plan but
never accepts an invalid one (up to ``Tolerance.separation``: a path may touch an
obstacle, and must keep strictly more than that from other paths).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from scipy.integrate import quad

from nipath._types import BoolArray, FloatArray
from nipath.coordination import Closure, Wait, check_pairs, incomplete, parse_waits, path_lengths
from nipath.geometry import Tolerance, polygons, shrink
from nipath.io import load_problem
from nipath.mapcache import part
from nipath.problem import Problem, Smoothing

__all__ = ["Verdict", "Violation", "verify"]

#: Initial chords per arc, how often a doubtful chord may be halved, and how many
#: halves of doubtful chords may be pending at once before they are rejected
#: unexamined.  The first round, every chord of the plan, is never cut short: a plan
#: of 335 paths has more than 50 000 chords, and they were all rejected unexamined.
_CHORDS = 8
_MAX_SPLITS = 24
_MAX_PENDING = 50_000
#: Largest angle between the tangents of two consecutive pieces (radians).
_G1_ANGLE = 1e-7
#: Unit roundoff of a float64.
_EPS = 2.0**-52
#: Relative agreement required of reported lengths and radii.
_REPORT_REL = 1e-6
#: Nodes of the lower of the two Gauss-Legendre rules that measure arcs, and how
#: closely (relative) the two must agree before the adaptive rule is not needed.
_GAUSS_NODES = 24
_GAUSS_AGREE = 1e-11


@dataclass(frozen=True, slots=True)
class Violation:
    """One broken promise: which robot, what kind, and a sentence about it."""

    robot_id: str
    kind: str
    detail: str


@dataclass(frozen=True, slots=True)
class Verdict:
    """The result of :func:`verify`: ``ok`` iff there are no violations."""

    violations: tuple[Violation, ...]

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return not self.violations


@dataclass
class _Chord:
    robot: int
    ctrl: FloatArray  # (2, 2) line or (3, 2) quadratic sub-arc
    err: float
    #: Where the chord's shapely line is in the table all checks share (-1: none).
    line: int = -1


def _del_min_radius(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> tuple[float, float]:
    """Smallest radius of a quadratic arc, after Deddi, Everett and Lazard.

    Returns the radius and the size of ``p1 - m`` (``m`` the midpoint of ``p0 p2``),
    on which the formula's rounding error depends.
    """
    a, b = p0 - p1, p2 - p1
    # In units of a power of two near the legs' size: exact, so the same numbers at any
    # scale, where cubes and squares of lengths near 1e100 (or 1e-100) overflowed.
    size = float(np.abs(np.concatenate([a, b])).max())
    if size == 0.0:
        return math.inf, 0.0
    unit = math.ldexp(1.0, math.frexp(size)[1])
    a, b = a / unit, b / unit
    area = abs(float(a[0] * b[1] - a[1] * b[0])) / 2
    if area == 0.0:
        return math.inf, 0.0
    m = (a + b) / 2.0
    apex = float(np.hypot(*m))
    outside = float(a @ m) > 0 and float(b @ m) > 0
    if outside:
        kappa = apex**3 / area**2
    else:
        kappa = max(area / float(np.hypot(*a)) ** 3, area / float(np.hypot(*b)) ** 3)
    return unit / kappa, apex * unit


def _del_min_radii(quads: list[FloatArray]) -> list[tuple[float, float]]:
    """:func:`_del_min_radius` of every arc of a path, with its arithmetic arc by arc.

    Element-wise array operations are those of one arc at a time; the dot products
    are stacked ``matmul`` (the BLAS dot that ``@`` calls on 2-vectors, usually a fused
    multiply-add, so the same bits) and the powers and the final choice are Python's.
    One call per path, not a dozen numpy calls per arc.
    """
    q = np.array(quads, dtype=float).reshape(-1, 3, 2)
    a, b = q[:, 0] - q[:, 1], q[:, 2] - q[:, 1]
    sizes = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1)).tolist()
    units = [math.ldexp(1.0, math.frexp(size)[1]) if size != 0.0 else 1.0 for size in sizes]
    scale = np.array(units)[:, None]
    a, b = a / scale, b / scale
    areas = (np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) / 2).tolist()
    m = (a + b) / 2.0
    apexes = np.hypot(m[:, 0], m[:, 1]).tolist()
    am = np.matmul(a[:, None, :], m[:, :, None])[:, 0, 0].tolist()
    bm = np.matmul(b[:, None, :], m[:, :, None])[:, 0, 0].tolist()
    la = np.hypot(a[:, 0], a[:, 1]).tolist()
    lb = np.hypot(b[:, 0], b[:, 1]).tolist()
    out = []
    for k, (size, unit, area, apex) in enumerate(zip(sizes, units, areas, apexes, strict=True)):
        if size == 0.0 or area == 0.0:
            out.append((math.inf, 0.0))
            continue
        if am[k] > 0 and bm[k] > 0:
            kappa = apex**3 / area**2
        else:
            kappa = max(area / la[k] ** 3, area / lb[k] ** 3)
        out.append((unit / kappa, apex * unit))
    return out


def _quad_length(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> float:
    """Arc length by adaptive quadrature (QUADPACK) of |B'(t)|, split where it is least."""
    d0, d1 = 2 * (p1 - p0), 2 * (p2 - p1)
    dd = d1 - d0
    den = float(dd @ dd)
    cut = min(1.0, max(0.0, -float(d0 @ dd) / den)) if den > 0 else 0.0
    total = 0.0
    for a, b in ((0.0, cut), (cut, 1.0)):
        if b > a:
            val, _ = quad(
                lambda t: math.hypot(*((1 - t) * d0 + t * d1)),
                a,
                b,
                epsabs=0.0,
                epsrel=1e-12,
                limit=200,
            )
            total += val
    return total


def _gauss(n: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)  # type: ignore[no-untyped-call]
    return (x + 1.0) / 2.0, w / 2.0


#: Two Gauss-Legendre rules for the arcs' lengths (see :func:`_quad_lengths`).
_GAUSS = (_gauss(_GAUSS_NODES), _gauss(2 * _GAUSS_NODES))


def _quad_lengths(ctrl: FloatArray) -> FloatArray:
    """Lengths of the quadratic arcs ``ctrl[k]`` (``(k, 3, 2)``), all at once.

    The speed ``|B'(t)|`` is the root of a quadratic in ``t``, smooth on each side of
    its minimum: each side is integrated by Gauss-Legendre rules of two orders, and an
    arc on which they disagree by more than :data:`_GAUSS_AGREE` (relative) is
    integrated again by :func:`_quad_length` (adaptive QUADPACK), so the accuracy
    never falls below that of the adaptive rule; only the time does.
    """
    p0, p1, p2 = ctrl[:, 0], ctrl[:, 1], ctrl[:, 2]
    d0, d1 = 2 * (p1 - p0), 2 * (p2 - p1)
    dd = d1 - d0
    den = np.einsum("ij,ij->i", dd, dd)
    raw = -np.einsum("ij,ij->i", d0, dd) / np.where(den > 0, den, 1.0)
    cut = np.where(den > 0, np.clip(raw, 0.0, 1.0), 0.0)
    est = []
    for t, w in _GAUSS:
        total = np.zeros(len(ctrl))
        for lo, hi in ((np.zeros_like(cut), cut), (cut, np.ones_like(cut))):
            # Nodes mapped onto [lo, hi] per arc: (k, n).
            tt = lo[:, None] + (hi - lo)[:, None] * t[None, :]
            vx = (1 - tt) * d0[:, None, 0] + tt * d1[:, None, 0]
            vy = (1 - tt) * d0[:, None, 1] + tt * d1[:, None, 1]
            total += (hi - lo) * (np.hypot(vx, vy) @ w)
        est.append(total)
    coarse, fine = est
    out: FloatArray = fine
    doubt = ~(np.abs(fine - coarse) <= _GAUSS_AGREE * np.abs(fine))
    for k in np.flatnonzero(doubt):
        out[k] = _quad_length(*ctrl[k])
    return out


def _sub(ctrl: FloatArray, t0: float, t1: float) -> FloatArray:
    p0, p1, p2 = ctrl

    def at(u: float, v: float) -> FloatArray:
        return (1 - u) * (1 - v) * p0 + ((1 - u) * v + u * (1 - v)) * p1 + u * v * p2  # type: ignore[no-any-return]

    return np.array([at(t0, t0), at(t0, t1), at(t1, t1)])


class _ChordSet:
    """Every chord of every path, as arrays (one row a chord, in path order).

    ``ctrl[k]`` is the chord's quadratic sub-arc, or for a line its two ends with the
    last repeated (``ctrl[k, 0]`` and ``ctrl[k, -1]`` are the ends either way; a line
    has error 0 and is never split).  ``table[k]`` is its shapely line, built once for
    the three checks to share.  Chords are made objects (:class:`_Chord`) only when
    they are split.
    """

    __slots__ = ("ctrl", "err", "robot", "table")

    def __init__(self, paths: dict[int, list[FloatArray]]) -> None:
        quads: list[FloatArray] = []
        lines: list[FloatArray] = []
        kinds: list[bool] = []
        owner: list[int] = []
        for i, pieces in paths.items():
            for c in pieces:
                if len(c) == 3:
                    quads.append(c)
                    kinds.append(True)
                else:
                    lines.append(c)
                    kinds.append(False)
                owner.append(i)
        is_quad = np.array(kinds, dtype=bool)
        per = np.where(is_quad, _CHORDS, 1).astype(np.int64)
        n = int(per.sum())
        first = np.cumsum(per) - per
        self.robot = np.repeat(np.array(owner, dtype=np.int64), per)
        self.ctrl = np.empty((n, 3, 2))
        self.err = np.zeros(n)
        if lines:
            ln = np.array(lines)
            pos = first[~is_quad]
            self.ctrl[pos, 0] = ln[:, 0]
            self.ctrl[pos, 1] = ln[:, 1]
            self.ctrl[pos, 2] = ln[:, 1]
        if quads:
            # Every arc is cut in one vectorised step (the same arithmetic, element by
            # element, as cutting each arc alone).
            ctrl = np.array(quads)
            ts = np.linspace(0.0, 1.0, _CHORDS + 1)
            u, v = ts[None, :-1, None], ts[None, 1:, None]
            p0, p1, p2 = ctrl[:, None, 0], ctrl[:, None, 1], ctrl[:, None, 2]

            def at(a: FloatArray, b: FloatArray) -> FloatArray:
                return (1 - a) * (1 - b) * p0 + ((1 - a) * b + a * (1 - b)) * p1 + a * b * p2  # type: ignore[no-any-return]

            subs = np.stack([at(u, u), at(u, v), at(v, v)], axis=2)  # (arcs, chords, 3, 2)
            bend = subs[:, :, 0] - 2 * subs[:, :, 1] + subs[:, :, 2]
            errs = np.hypot(bend[..., 0], bend[..., 1]) / 4.0
            pos = (first[is_quad][:, None] + np.arange(_CHORDS)[None, :]).reshape(-1)
            self.ctrl[pos] = subs.reshape(-1, 3, 2)
            self.err[pos] = errs.reshape(-1)
        ends = np.empty((n, 2, 2))
        ends[:, 0] = self.ctrl[:, 0]
        ends[:, 1] = self.ctrl[:, -1]
        self.table = shapely.linestrings(ends) if n else np.empty(0, dtype=object)

    def chord(self, k: int) -> _Chord:
        """Chord ``k`` as an object (for splitting)."""
        return _Chord(int(self.robot[k]), self.ctrl[k], float(self.err[k]), k)


def _split_err(ch: _Chord) -> _Chord:
    p0, p1, p2 = ch.ctrl
    ch.err = float(np.hypot(*(p0 - 2 * p1 + p2))) / 4.0
    return ch


def _halves(ch: _Chord) -> list[_Chord]:
    return [
        _split_err(_Chord(ch.robot, _sub(ch.ctrl, 0.0, 0.5), 0.0)),
        _split_err(_Chord(ch.robot, _sub(ch.ctrl, 0.5, 1.0), 0.0)),
    ]


def _lines(chords: list[_Chord], table: Any) -> Any:
    """Return the chords as shapely lines: from ``table`` where built, else built now."""
    idx = np.array([c.line for c in chords], dtype=np.int64)
    out = np.empty(len(chords), dtype=object)
    have = idx >= 0
    out[have] = table[idx[have]]
    todo = np.flatnonzero(~have)
    if len(todo):
        ends = np.empty((len(todo), 2, 2))
        ends[:, 0] = [chords[k].ctrl[0] for k in todo]
        ends[:, 1] = [chords[k].ctrl[-1] for k in todo]
        out[todo] = shapely.linestrings(ends)
    return out


def _line(ch: _Chord) -> Any:
    return shapely.linestrings([ch.ctrl[0], ch.ctrl[-1]])


def _parse(feature: Any, where: str) -> list[FloatArray] | str:
    props = feature.get("properties") or {}
    segs = props.get("segments")
    if not isinstance(segs, list) or not segs:
        return f"{where}: a planned path needs a non-empty 'segments' list"
    out = []
    for k, s in enumerate(segs):
        kind = s.get("type") if isinstance(s, dict) else None
        pts = np.asarray(s.get("points"), dtype=float) if isinstance(s, dict) else None
        want = {"line": 2, "quadratic": 3}.get(str(kind))
        if want is None or pts is None or pts.shape != (want, 2) or not np.isfinite(pts).all():
            return f"{where}: segments[{k}] must be a line (2 points) or quadratic (3 points)"
        out.append(pts)
    return out


def verify(problem: Problem | dict[str, Any], plan: dict[str, Any]) -> Verdict:
    """Check a plan against its problem, conservatively.

    Parameters
    ----------
    problem : Problem or dict
        The problem, or the request body it came from.
    plan : dict
        The response body of :func:`nipath.plan_json` (a GeoJSON FeatureCollection).

    Returns
    -------
    Verdict

    Raises
    ------
    InputError
        If ``problem`` is a request body that does not validate.

    Examples
    --------
    >>> req = {"map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    ...        "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}]}
    >>> straight = {"type": "FeatureCollection", "features": [{"id": "a", "properties": {
    ...     "status": "planned", "segments": [{"type": "line", "points": [[0, 0], [10, 0]]}]}}]}
    >>> verdict = verify(req, straight)
    >>> verdict.ok, sorted(v.kind for v in verdict.violations)
    (False, ['obstacle', 'report'])
    """
    prob = problem if isinstance(problem, Problem) else load_problem(problem)
    robots = prob.robots
    bad: list[Violation] = []
    features = plan.get("features") if isinstance(plan, dict) else None
    # Then one per committed robot and one per parked robot, in request order.
    others = [c.id for c in prob.committed] + [p.id for p in prob.parked]
    if not isinstance(features, list) or len(features) != len(robots) + len(others):
        return Verdict((Violation("", "structure", "the plan needs one feature per robot"),))
    for k, rid in enumerate(others):
        feat = features[len(robots) + k]
        if not isinstance(feat, dict) or feat.get("id") != rid:
            bad.append(
                Violation(rid, "structure", f"features[{len(robots) + k}] must be robot {rid!r}")
            )
    radius = prob.options.turning_radius
    paths: dict[int, list[FloatArray]] = {}
    pending: list[tuple[int, int, dict[str, Any]]] = []
    for i, (robot, feat) in enumerate(zip(robots, features[: len(robots)], strict=True)):
        rid = robot.id
        if not isinstance(feat, dict) or feat.get("id") != rid:
            bad.append(Violation(rid, "structure", f"features[{i}] must be robot {rid!r}"))
            continue
        props = feat.get("properties") or {}
        if props.get("status") != "planned":
            continue
        wave = props.get("wave", 1)
        if wave is None:
            wave = 1
        if not isinstance(wave, int) or isinstance(wave, bool) or wave < 1:
            bad.append(Violation(rid, "structure", f"features[{i}]: wave must be an integer >= 1"))
            continue
        parsed = _parse(feat, f"features[{i}]")
        if isinstance(parsed, str):
            bad.append(Violation(rid, "structure", parsed))
            continue
        paths[i] = parsed
        # Checked below, in this place of the list, once every path's arcs are known.
        pending.append((len(bad), i, feat))
    # The radii and lengths of every path's arcs in one batch each (the same per-arc
    # arithmetic; a call per path cost more than the arcs).
    quads = [c for _, i, _ in pending for c in paths[i] if len(c) == 3]
    arcs = _del_min_radii(quads) if quads else []
    lengths = _quad_lengths(np.array(quads)).tolist() if quads else []
    done = 0
    found: list[tuple[int, list[Violation]]] = []
    for at, i, feat in pending:
        k = done + sum(len(c) == 3 for c in paths[i])
        r = robots[i]
        found.append(
            (at, _check_path(r.id, r.source, r.destination, paths[i], feat, prob, radius,
                             arcs[done:k], lengths[done:k]))
        )  # fmt: skip
        done = k
    for at, more in reversed(found):
        bad[at:at] = more
    # The chords of every path, built once for the three checks below.
    chords = _ChordSet(paths)
    bad += _check_obstacles(prob, paths, chords)
    bad += _check_pinches(prob, paths, chords)
    bad += _check_time(prob, paths, features, chords)
    bad += _check_standing(prob, paths, chords)
    bad += _check_fleet_standing(prob, paths)
    return Verdict(tuple(bad))


def _check_fleet_standing(prob: Problem, paths: dict[int, list[FloatArray]]) -> list[Violation]:
    """No committed robot drives into a robot standing still: parked, or new and not planned.

    A committed robot waits for no new one, so a robot standing on its way (a parked
    robot, or a new robot that got no path and stays at its source) would be hit: the
    floor as planned is not safe, whatever the new robots do.  Only committed robots
    whose path's box comes near a standing robot are looked at closely.
    """
    fleet = prob.committed
    if not fleet:
        return []
    n = len(prob.robots)
    still = [(p.position, p.id) for p in prob.parked]
    still += [(r.source, r.id) for i, r in enumerate(prob.robots) if i not in paths]
    if not still:
        return []
    pts = np.array([xy for xy, _ in still], dtype=float)
    tol = prob.tolerance
    sep = prob.options.separation
    gap = sep - tol.separation if sep > 0 else tol.separation
    reach = gap + 4.0 * tol.separation
    near: dict[int, list[int]] = {}
    for k, c in enumerate(fleet):
        ctrl = np.concatenate([p.points for p in c.pieces])
        lo, hi = ctrl.min(axis=0) - reach, ctrl.max(axis=0) + reach
        hit = np.flatnonzero(np.all((pts >= lo) & (pts <= hi), axis=1))
        if len(hit):
            near[n + k] = hit.tolist()
    if not near:
        return []
    mine = {i: [p.points for p in fleet[i - n].pieces] for i in near}
    chords = _ChordSet(mine)
    out = []
    for i in sorted(near):
        failed = _clear(chords, {i: shapely.multipoints(pts[near[i]])}, gap, tol.separation)
        if i in failed:
            # Name the nearest of the robots standing in the way.
            line = shapely.linestrings(np.concatenate(mine[i]))
            d = shapely.distance(shapely.points(pts[near[i]]), line)
            who = still[near[i][int(np.argmin(d))]][1]
            out.append(
                Violation(
                    fleet[i - n].id,
                    "standing",
                    f"committed {fleet[i - n].id!r} drives within the separation of "
                    f"{who!r}, standing still: it waits for no one",
                )
            )
    return out


def _names(prob: Problem) -> list[str]:
    """Every robot's id by index: the new robots, then committed, then parked ones."""
    return (
        [r.id for r in prob.robots] + [c.id for c in prob.committed] + [p.id for p in prob.parked]
    )


def _check_time(
    prob: Problem, paths: dict[int, list[FloatArray]], features: list[Any], chords: _ChordSet
) -> list[Violation]:
    """Check the waits: well formed, free of deadlock, and keeping every pair apart.

    Robots ordered by no wait, directly or through others, may meet at any time: their
    whole paths must keep apart (:func:`_check_separation`).  The others are checked in
    their coordination space (:func:`nipath.coordination.check_pairs`).
    """
    tol = prob.tolerance
    n = len(prob.robots)
    names = _names(prob)
    ids = {r: i for i, r in enumerate(names[: n + len(prob.committed)])}
    # Committed robots drive the rest of their certified paths, with their waits (on
    # each other only): checked with the new robots, not again among themselves, and
    # only those a new robot can come near or depends on (the rest cannot meet one).
    fleet = {
        n + k: [p.points for p in prob.committed[k].pieces]
        for k in _relevant_fleet(prob, paths, features)
    }
    if fleet:
        paths = {**paths, **fleet}
        chords = _ChordSet(paths)
    lengths = path_lengths(paths)
    waits: dict[int, list[Wait]] = {}
    out: list[Violation] = []
    for i in paths:
        if i >= n:
            waits[i] = _fleet_waits(prob.committed[i - n].waits, ids, lengths, tol.linear)
            continue
        props = features[i].get("properties") or {}
        ws, problems = parse_waits(
            props.get("waits"), i, ids, set(paths), lengths, slack=tol.linear
        )
        waits[i] = ws
        out += [Violation(names[i], "wait", p) for p in problems]
    for i, at in sorted(incomplete(waits, lengths).items()):
        on = sorted({names[w.robot] for w in waits[i] if w.at <= at})
        out.append(
            Violation(
                names[i],
                "deadlock",
                f"no execution of the waits brings it home: it stays at {at:.9g} "
                f"waiting for {', '.join(repr(r) for r in on)}",
            )
        )
    related = Closure(waits).related(n + len(prob.committed))
    either = related | related.T
    apart = ~either
    if fleet:
        related[n:, n:] = False
        apart[n:, n:] = False
    out += _check_separation(prob, paths, chords, apart=apart)
    if either.any():
        sep = prob.options.separation
        gap = sep - tol.separation if sep > 0 else tol.separation
        step = max(2.0 * gap, tol.scale / 64.0)
        res = tol.separation / 8.0
        for i, j in sorted(check_pairs(paths, waits, related, gap, step, res)):
            ri, rj = names[i], names[j]
            out.append(
                Violation(
                    ri,
                    "time_collision",
                    f"{ri!r} and {rj!r} can meet: their waits leave a timing that brings "
                    "them within the separation",
                )
            )
    return out


def _fleet_waits(
    given: Any, ids: dict[str, int], lengths: dict[int, float], slack: float
) -> list[Wait]:
    """Return a committed robot's waits ``(at, robot_id, distance)`` as :class:`Wait`.

    The fleet's distances were measured by the planner: one that is the other robot's
    arrival may exceed this verifier's measure of its length in the last digits
    (within ``slack``), and is then arrival here too, as for a new robot's waits
    (:func:`nipath.coordination.parse_waits`); left longer, no execution would meet it
    and the fleet would be a deadlock.

    Examples
    --------
    >>> _fleet_waits([(0.0, "d", 10.000000000001)], {"d": 3}, {3: 10.0}, 1e-9)
    [Wait(at=0.0, robot=3, distance=10.0)]
    """
    out = []
    for a, rid, d in given:
        j = ids[rid]
        if d <= lengths[j] + slack:
            d = min(d, lengths[j])
        out.append(Wait(a, j, d))
    return out


def _relevant_fleet(
    prob: Problem, paths: dict[int, list[FloatArray]], features: list[Any]
) -> list[int]:
    """Return the committed robots (by position in ``prob.committed``) to check.

    Those whose path's box (of its control points, which holds the curve) comes within
    the separation, and a margin, of a new path's box, those a new robot's waits name,
    and every committed robot those wait for, through others: a set closed under the
    waits, so that the deadlock and coordination checks on it need nothing outside
    it, while a committed robot outside it is never near a new one.
    """
    fleet = prob.committed
    if not fleet:
        return []
    n = len(prob.robots)
    index = {c.id: k for k, c in enumerate(fleet)}
    reach = prob.options.separation + 4.0 * prob.tolerance.separation
    lo = np.array([np.concatenate([p.points for p in c.pieces]).min(axis=0) for c in fleet])
    hi = np.array([np.concatenate([p.points for p in c.pieces]).max(axis=0) for c in fleet])
    todo: set[int] = set()
    for i, ctrl in paths.items():
        pts = np.concatenate(ctrl)
        a, b = pts.min(axis=0) - reach, pts.max(axis=0) + reach
        hit = np.all((lo <= b) & (hi >= a), axis=1)
        todo.update(np.flatnonzero(hit).tolist())
        for w in (features[i].get("properties") or {}).get("waits") or []:
            if isinstance(w, dict) and w.get("robot_id") in index and i < n:
                todo.add(index[w["robot_id"]])
    out: set[int] = set()
    while todo:
        k = todo.pop()
        if k in out:
            continue
        out.add(k)
        todo.update(index[rid] for _, rid, _ in fleet[k].waits if index[rid] not in out)
    return sorted(out)


def _tangents(ctrl: FloatArray) -> tuple[FloatArray, FloatArray]:
    return ctrl[1] - ctrl[0], ctrl[-1] - ctrl[-2]


def _check_path(
    rid: str,
    source: tuple[float, float],
    destination: tuple[float, float],
    pieces: list[FloatArray],
    feat: dict[str, Any],
    prob: Problem,
    radius: float,
    arcs: list[tuple[float, float]],
    arc_lengths: list[float],
) -> list[Violation]:
    """Check one path's ends, joints, arcs and reported figures.

    ``arcs`` and ``arc_lengths`` are :func:`_del_min_radii` and :func:`_quad_lengths` of
    its quadratic pieces, in order.
    """
    tol = prob.tolerance
    out: list[Violation] = []
    if math.dist(pieces[0][0], source) > tol.linear:
        out.append(
            Violation(rid, "endpoint", f"starts at {pieces[0][0].tolist()}, not at {list(source)}")
        )
    if math.dist(pieces[-1][-1], destination) > tol.linear:
        out.append(
            Violation(
                rid, "endpoint", f"ends at {pieces[-1][-1].tolist()}, not at {list(destination)}"
            )
        )
    # Every piece's first and last tangent, as _tangents gives them, side by side
    # (the same differences, taken on all the pieces' points at once).
    pts = np.concatenate(pieces)
    last_of = np.cumsum([len(c) for c in pieces]) - 1
    first_of = np.concatenate([[0], last_of[:-1] + 1])
    heads = pts[first_of + 1] - pts[first_of]
    tails = pts[last_of] - pts[last_of - 1]
    head_len = np.hypot(heads[:, 0], heads[:, 1])
    tail_len = np.hypot(tails[:, 0], tails[:, 1])
    flat = np.flatnonzero((head_len <= tol.snap) | (tail_len <= tol.snap))
    if len(flat):
        out.append(Violation(rid, "degenerate", f"segments[{flat[0]}] has a zero-length tangent"))
        return out
    if len(pieces) > 1:
        # Joints that pass by a wide margin (half the allowance, far above the
        # rounding of this vectorised arithmetic) need no closer look; every other
        # joint is judged by the exact scalar test below.
        step = pts[first_of[1:]] - pts[last_of[:-1]]
        gap = np.hypot(step[:, 0], step[:, 1])
        u, v = tails[:-1], heads[1:]
        ang = np.arctan2(
            np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1]
        )
        noise = 8.0 * tol.rounding / np.minimum(tail_len[:-1], head_len[1:])
        sure = (gap <= 0.5 * tol.linear) & ((ang <= 0.5 * (_G1_ANGLE + noise)) | (radius <= 0))
        for k in np.flatnonzero(~sure).tolist():
            out += _check_joint(rid, k, pieces[k], pieces[k + 1], tol, radius)
    quads = [c for c in pieces if len(c) == 3]
    if radius > 0:
        # An arc whose control points lie on one line has no area and an infinite
        # radius by the formula; with its middle point beyond an end it drives out and
        # back, a turn of 180 degrees on the spot (its end tangents look fine).
        for k, c in enumerate(pieces):
            if len(c) != 3:
                continue
            a, b = c[0] - c[1], c[2] - c[1]
            if float(a[0] * b[1] - a[1] * b[0]) == 0.0 and float(a @ b) > 0.0:
                out.append(Violation(rid, "kink", f"segments[{k}] doubles back on itself"))
    rmin = min((r for r, _ in arcs), default=math.inf)
    props = feat.get("properties") or {}
    if prob.options.smoothing is Smoothing.CURVATURE and quads:
        # Demand the radius net of this formula's own rounding error.  The stored
        # control points are exact; the legs p0 - p1 and p2 - p1 come out of a
        # correctly rounded subtraction, so the error lives at the legs' scale, and
        # the apex offset (cubed) and the area (squared) inherit it.  (All arcs at
        # once, with the arithmetic of one arc at a time.)
        q = np.array(quads)
        rho = np.array([r for r, _ in arcs])
        apex = np.array([a for _, a in arcs])
        ends = q[:, 0] - q[:, 1], q[:, 2] - q[:, 1]
        legs = np.hypot(ends[0][:, 0], ends[0][:, 1]) + np.hypot(ends[1][:, 0], ends[1][:, 1])
        doubt = np.zeros(len(q))
        bent = apex > 0
        doubt[bent] = 16.0 * _EPS * legs[bent] / apex[bent]
        for k in np.flatnonzero(rho * (1.0 - doubt) < radius * (1.0 - tol.curvature)).tolist():
            r = float(rho[k])
            out.append(
                Violation(rid, "curvature", f"arc {k} turns with radius {r:.9g} < {radius:g}")
            )
    reported = props.get("min_turn_radius")
    # (A NaN compares false with everything: it must fail by being non-finite.)
    if (reported is None) != math.isinf(rmin) or (
        reported is not None
        and (
            not isinstance(reported, int | float)
            or not math.isfinite(reported)
            or abs(reported - rmin) > _REPORT_REL * max(rmin, 1.0)
        )
    ):
        out.append(Violation(rid, "report", f"min_turn_radius {reported} but it is {rmin:.9g}"))
    lengths = iter(arc_lengths)
    length = math.fsum(math.dist(c[0], c[1]) if len(c) == 2 else next(lengths) for c in pieces)
    rl = props.get("length")
    if (
        not isinstance(rl, int | float)
        or not math.isfinite(rl)
        or abs(rl - length) > _REPORT_REL * max(length, 1.0)
    ):
        out.append(Violation(rid, "report", f"length {rl} but it is {length:.9g}"))
    if prob.inner_bounds is not None:
        x0, y0, x1, y1 = prob.inner_bounds
        # pts: the control points, and an arc lies in their hull.
        if (
            (pts[:, 0] < x0).any()
            or (pts[:, 0] > x1).any()
            or (pts[:, 1] < y0).any()
            or (pts[:, 1] > y1).any()
        ):
            out.append(Violation(rid, "bounds", "leaves map.bounds"))
    return out


def _check_joint(
    rid: str, k: int, a: FloatArray, b: FloatArray, tol: Tolerance, radius: float
) -> list[Violation]:
    """Check the joint of pieces ``k`` and ``k + 1``: no gap and, when ``R > 0``, no kink."""
    out = []
    gap = math.dist(a[-1], b[0])
    if gap > tol.linear:
        out.append(Violation(rid, "gap", f"segments[{k}] and [{k + 1}] are {gap:.3g} apart"))
    u, v = _tangents(a)[1], _tangents(b)[0]
    ang = math.atan2(abs(float(u[0] * v[1] - u[1] * v[0])), float(u @ v))
    # A direction taken from two stored points is only known to the rounding of
    # those points over their distance: far from the origin that is the floor.
    noise = 8.0 * tol.rounding / min(float(np.hypot(*u)), float(np.hypot(*v)))
    if ang > _G1_ANGLE + noise and radius > 0:
        out.append(
            Violation(
                rid,
                "kink",
                f"the tangent turns by {math.degrees(ang):.4g} deg "
                f"between segments[{k}] and [{k + 1}]",
            )
        )
    return out


def _first_round(
    chords: _ChordSet, idx: Any, dist: FloatArray, reach: float, floor: float
) -> tuple[set[int], list[_Chord]]:
    """Run the first round of a check on rows ``idx`` of ``chords``, all at once.

    A chord farther than its error plus ``reach`` is clear; a closer one whose error
    is at most ``floor`` fails its robot, any other is halved.  Returns the failed
    robots and the halves, in the order the chord-by-chord rounds would give them.
    """
    err = chords.err[idx]
    close = ~(dist > err + reach)
    low = err <= floor
    failed = set(chords.robot[idx[close & low]].tolist())
    nxt: list[_Chord] = []
    for k in idx[close & ~low].tolist():
        nxt += _halves(chords.chord(k))
    return failed, nxt


def _check_obstacles(
    prob: Problem, paths: dict[int, list[FloatArray]], chords: _ChordSet
) -> list[Violation]:
    if not prob.obstacles or not paths:
        return []
    tol = prob.tolerance
    radius = prob.options.robot_radius
    reach = radius - tol.separation if radius > 0 else 0.0
    # The map's own part, kept with the map between plans (nipath.mapcache).
    material = part(prob.map_entry, "verify.material", lambda: _material(prob))
    if material is None:
        return []
    parts, tree = material
    # The first round, every chord of every path, on the arrays at once.
    idx = np.arange(len(chords.err))
    d0 = _distance_within(tree, parts, chords.table, chords.err + reach, tol.separation)
    failed, pending = _first_round(chords, idx, d0, reach, tol.separation / 4.0)
    for _round in range(1, _MAX_SPLITS + 1):
        pending = [c for c in pending if c.robot not in failed]
        if not pending or len(pending) > _MAX_PENDING:
            break
        lines = _lines(pending, chords.table)
        reach_of = np.array([c.err for c in pending]) + reach
        d = _distance_within(tree, parts, lines, reach_of, tol.separation)
        nxt: list[_Chord] = []
        for ch, dist in zip(pending, d, strict=True):
            if dist > ch.err + reach:
                continue
            # A chord too close to call, whose error is already below the tolerance,
            # cannot be certified: reject rather than split forever.
            if ch.err <= tol.separation / 4.0:
                failed.add(ch.robot)
            else:
                nxt += _halves(ch)
        pending = nxt
    failed |= {c.robot for c in pending}
    what = (
        f"comes closer than robot_radius {radius:g} to an obstacle"
        if radius > 0
        else "enters the interior of an obstacle"
    )
    return [Violation(prob.robots[i].id, "obstacle", what) for i in sorted(failed)]


def _material(prob: Problem) -> tuple[Any, shapely.STRtree] | None:
    """Return what a path is measured against, and its tree (None: nothing to miss).

    It depends on the map, the robot's radius and the tolerances alone.
    """
    tol = prob.tolerance
    if prob.options.robot_radius > 0:
        # The robot's disk must not overlap an obstacle: its centre keeps >= radius
        # from the obstacles as given (not from the planner's grown polygons).  The
        # distance to their union is the least distance to any of them, so they are
        # not merged (a floor of racks: the union was most of this check).
        parts = np.array(polygons(prob.obstacles), dtype=object)
    else:
        # The interior shrunk by the tolerance: of the union, since two obstacles that
        # touch share no boundary a path may run along.  Far out about a point of the
        # map: GEOS shrank far-off walls to nothing in place, and with no core left no
        # obstacle was checked at all.
        region = shapely.unary_union(polygons(prob.obstacles))
        x, y = (float(v) for v in prob.obstacles[0][0])
        core = shrink(region, tol.separation, origin=(x, y) if tol.noisy else None)
        if core.is_empty:
            return None
        parts = shapely.get_parts(core)
    return parts, shapely.STRtree(parts)


def _contacts(prob: Problem) -> Any:
    """Where two pieces of material meet, or come within the tolerance: one geometry.

    The material is the obstacles as given and, with bounds, the outside of them.  A
    contact is the part of the plane within ``Tolerance.separation`` of both pieces, or
    of two rings of one piece (two holes sharing a vertex, a hole touching the outer
    ring).  None if there is none.
    """
    sep = prob.tolerance.separation
    pieces = polygons(prob.obstacles)
    if prob.bounds is not None:
        x0, y0, x1, y1 = prob.bounds
        pad = max(x1 - x0, y1 - y0)
        frame = shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
        pieces.append(frame.difference(shapely.box(x0, y0, x1, y1)))
    if not pieces:
        return None
    parts = list(shapely.get_parts(shapely.unary_union(pieces)))
    found = []
    for group in [parts, *([p.exterior, *p.interiors] for p in parts if p.interiors)]:
        if len(group) < 2:
            continue
        tree = shapely.STRtree(group)
        qi, ti = tree.query(group, predicate="dwithin", distance=sep)
        for i, j in zip(qi.tolist(), ti.tolist(), strict=True):
            if i < j:
                near_i = shapely.buffer(group[i], sep, join_style="mitre")
                near_j = shapely.buffer(group[j], sep, join_style="mitre")
                found.append(shapely.intersection(near_i, near_j))
    found = [g for g in found if not g.is_empty]
    return shapely.unary_union(found) if found else None


def _check_pinches(
    prob: Problem, paths: dict[int, list[FloatArray]], chords: _ChordSet
) -> list[Violation]:
    """Reject point robots that pass where two pieces of material meet (touching is fine).

    With ``robot_radius`` > 0 the distance check already keeps a robot off such points.
    """
    if prob.options.robot_radius > 0 or not paths:
        return []
    where = part(prob.map_entry, "verify.contacts", lambda: _contacts(prob))
    if where is None:
        return []
    failed = _clear(chords, dict.fromkeys(paths, where), 0.0, prob.tolerance.separation)
    what = "passes where two pieces of material meet (a gap of no width)"
    return [Violation(prob.robots[i].id, "obstacle", what) for i in sorted(failed)]


def _distance_within(
    tree: shapely.STRtree, parts: Any, lines: Any, reach: FloatArray, slack: float
) -> FloatArray:
    """GEOS distance from each line to the nearest of ``parts``, where that is near.

    Equals ``shapely.distance(union of parts, line)`` wherever that is at most
    ``reach`` (a distance to a collection is the least distance to its parts); a line
    with no part within ``reach`` (and some slack, so that rounding in the index
    query cannot hide one) gets infinity, which is just as far for the caller.
    """
    out = np.full(len(lines), np.inf)
    # Candidates by boxes grown by the reach (the index's own dwithin predicate would
    # compute each distance twice).
    grow = reach * (1.0 + 1e-6) + slack
    x0, y0, x1, y1 = shapely.bounds(lines).T
    qi, ti = tree.query(shapely.box(x0 - grow, y0 - grow, x1 + grow, y1 + grow))
    if len(qi):
        np.minimum.at(out, qi, shapely.distance(parts[ti], lines[qi]))
    return out


def _clear(chords: _ChordSet, targets: dict[int, Any], reach: float, tol_sep: float) -> set[int]:
    """Robots one of whose chords cannot be certified farther than ``reach`` from its target.

    ``targets[robot]`` is a shapely geometry; a chord whose distance exceeds its error
    plus ``reach`` is clear, a doubtful one is halved until it is, or until its error
    is below the tolerance (then it fails).
    """
    if not len(chords.err):
        return set()
    target_of = np.empty(int(chords.robot.max()) + 1, dtype=object)
    for i, g in targets.items():
        if i < len(target_of):
            target_of[i] = g
    idx = np.flatnonzero(np.isin(chords.robot, np.array(list(targets), dtype=np.int64)))
    if not len(idx):
        return set()
    d0 = shapely.distance(target_of[chords.robot[idx]], chords.table[idx])
    failed, pending = _first_round(chords, idx, d0, reach, tol_sep / 4.0)
    for _round in range(1, _MAX_SPLITS + 1):
        pending = [c for c in pending if c.robot not in failed]
        if not pending or len(pending) > _MAX_PENDING:
            break
        geoms = [targets[c.robot] for c in pending]
        d = shapely.distance(
            np.array(geoms, dtype=object),
            _lines(pending, chords.table),
        )
        nxt: list[_Chord] = []
        for ch, dist in zip(pending, d, strict=True):
            if dist > ch.err + reach:
                continue
            if ch.err <= tol_sep / 4.0:
                failed.add(ch.robot)
            else:
                nxt += _halves(ch)
        pending = nxt
    return failed | {c.robot for c in pending}


def _check_standing(
    prob: Problem,
    paths: dict[int, list[FloatArray]],
    chords: _ChordSet,
) -> list[Violation]:
    """No path comes near a robot that is not planned: it stands at its source throughout.

    (Planned robots waiting at their sources or parked at their destinations are the
    ends of their paths, which the separation and time checks keep apart.)
    """
    robots = prob.robots
    src = np.array([r.source for r in robots], dtype=float).reshape(-1, 2)
    standing = np.array([i not in paths for i in range(len(robots))], dtype=bool)
    # Parked robots stand still too (committed ones are the time check's).
    parked = np.array([p.position for p in prob.parked], dtype=float).reshape(-1, 2)
    still = np.concatenate([src[standing], parked])
    targets = {}
    if len(still):
        spots = shapely.multipoints(still)
        for i in paths:
            targets[i] = spots
    if not targets:
        return []
    tol = prob.tolerance
    # The separation itself, to the tolerance: two endpoints exactly 2 r + c apart are
    # valid, and a path leaving one starts at that distance from the other.  Point
    # robots keep the tolerance from every endpoint, so no path runs over one.
    sep = prob.options.separation
    gap = sep - tol.separation if sep > 0 else tol.separation
    failed = _clear(chords, targets, gap, tol.separation)
    return [
        Violation(robots[i].id, "standing", "comes within the separation of a robot standing still")
        for i in sorted(failed)
    ]


def _check_separation(
    prob: Problem,
    paths: dict[int, list[FloatArray]],
    chords: _ChordSet,
    apart: BoolArray | None = None,
) -> list[Violation]:
    """Pairs of paths that come within the separation (of the pairs ``apart`` marks)."""
    if len(paths) < 2:
        return []
    tol = prob.tolerance
    # Footprints (disks of robot_radius) plus clearance must not overlap, to the
    # tolerance (two robots may start exactly 2 r + c apart); point robots must simply
    # not share a point.
    sep = prob.options.separation
    gap = sep - tol.separation if sep > 0 else tol.separation
    idx = np.flatnonzero(np.isin(chords.robot, np.array(list(paths), dtype=np.int64)))
    lines = chords.table[idx]
    robot = chords.robot[idx]
    err = chords.err[idx]
    tree = shapely.STRtree(lines)
    emax = float(err.max())
    within = gap + 2 * emax
    # Candidates by boxes grown a little more than ``within`` (a superset of what the
    # index's dwithin predicate would test), then, for pairs of different paths only
    # (most of what the index returns is a path with itself), the GEOS distance, kept
    # where it is at most ``within``: exactly the pairs of the dwithin predicate.
    x0, y0, x1, y1 = shapely.bounds(lines).T
    scale = float(np.abs(chords.ctrl[idx]).max()) if len(idx) else 0.0
    grow = within * (1.0 + 1e-6) + 1e-9 * (1.0 + scale)
    qi, ti = tree.query(shapely.box(x0 - grow, y0 - grow, x1 + grow, y1 + grow))
    keep = (qi < ti) & (robot[qi] != robot[ti])
    if apart is not None:
        keep &= apart[robot[qi], robot[ti]]
    qi, ti = qi[keep], ti[keep]
    d0 = shapely.distance(lines[qi], lines[ti])
    near = d0 <= within
    qi, ti, d0 = qi[near], ti[near], d0[near]
    failed: set[tuple[int, int]] = set()

    def key(a: _Chord, b: _Chord) -> tuple[int, int]:
        return (min(a.robot, b.robot), max(a.robot, b.robot))

    # The first round, every candidate pair, on the arrays at once.
    ea, eb = err[qi], err[ti]
    close = ~(d0 > gap + ea + eb)
    # Too close to call once the errors are below a quarter of the tolerance, as for
    # obstacles (a quarter of the gap itself gave up on curves up to 1.25 gap apart).
    floor = tol.separation / 4.0
    low = ea + eb <= floor
    ra, rb = robot[qi], robot[ti]
    lo, hi = np.minimum(ra, rb), np.maximum(ra, rb)
    failed |= set(zip(lo[close & low].tolist(), hi[close & low].tolist(), strict=True))
    pairs: list[tuple[_Chord, _Chord]] = []
    for a, b in zip(qi[close & ~low].tolist(), ti[close & ~low].tolist(), strict=True):
        ca, cb = chords.chord(int(idx[a])), chords.chord(int(idx[b]))
        big, small = (ca, cb) if ca.err >= cb.err else (cb, ca)
        pairs += [(h, small) for h in _halves(big)]
    for _round in range(1, _MAX_SPLITS + 1):
        pairs = [(a, b) for a, b in pairs if key(a, b) not in failed]
        if not pairs or len(pairs) > _MAX_PENDING:
            break
        d = shapely.distance(
            _lines([a for a, _ in pairs], chords.table),
            _lines([b for _, b in pairs], chords.table),
        )
        nxt = []
        for (a, b), dist in zip(pairs, d, strict=True):
            if dist > gap + a.err + b.err:
                continue
            if a.err + b.err <= floor:
                failed.add(key(a, b))
                continue
            big, small = (a, b) if a.err >= b.err else (b, a)
            nxt += [(h, small) for h in _halves(big)]
        pairs = nxt
    failed |= {key(a, b) for a, b in pairs}
    out = []
    for i, j in sorted(failed):
        ri, rj = _names(prob)[i], _names(prob)[j]
        out.append(Violation(ri, "crossing", f"the paths of {ri!r} and {rj!r} meet"))
    return out
