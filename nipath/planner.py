"""The multi-robot planner's core: the attempt loop (design 2.6) and what it returns.

``plan(problem)`` is a pure function of a validated :class:`~nipath.problem.Problem`:
the same problem always gives the same :class:`Plan`.  It hands the problem to its
strategy (:mod:`nipath.strategies`: ``thesis``, ``lanes`` or ``timed``), and every
strategy plans each robot with :func:`plan_robot`, the attempt loop (search, smooth,
check, blame an edge, retry), in a :class:`Space` of its own:

* ``thesis``: after a success every graph edge that touches the path, or comes closer
  than two robots may, is deleted for good (the thesis's Stage I, kept bit for bit;
  :class:`nipath.strategies.thesis.DeletedEdges`);
* ``lanes``: the path's corridor becomes an obstacle and the graph grows round it
  (:class:`nipath.strategies.lanes.Corridors`), so later robots can run beside it and
  round its ends;
* ``timed``: every robot on its own, in the corridors' space with no other path in
  it, ordered in time afterwards (:mod:`nipath.strategies.timed`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import shapely

from nipath._types import BoolArray, Coords, IntArray
from nipath.collision import CollisionChecker, Samples, sample_smoothed
from nipath.errors import Stopped
from nipath.geometry import Tolerance, quad_min_radius
from nipath.motion import Motion
from nipath.pieces import Piece, path_length
from nipath.priority import SuccessClass, attempt_budget
from nipath.problem import Options, Problem, Robot, Smoothing
from nipath.rounding import FINE_PIECE_TURN, MAX_PIECE_TURN, round_corners
from nipath.schedule import TimedWait
from nipath.search import Adjacency, shortest_path
from nipath.smoothing import Misfit, Smoothed, shift_path, smooth_path
from nipath.visibility import VisibilityGraph

__all__ = ["Plan", "Reason", "RobotPlan", "Space", "Timer", "plan", "plan_robot"]

Clock = Callable[[], float]


class Reason(StrEnum):
    """Why a robot was discarded."""

    NO_PATH = "no_path"
    ATTEMPTS_EXHAUSTED = "attempts_exhausted"
    TURNING_RADIUS = "turning_radius_unmet"
    #: The verifier rejected the planned path (set by :func:`nipath.plan_json`).
    NOT_CERTIFIED = "not_certified"


@dataclass(frozen=True, slots=True)
class Blocker:
    """What closed a robot's way: a robot, how (``parked``, ``source``, ``path``), where."""

    robot: int
    kind: str
    at: tuple[float, float]


@dataclass(frozen=True)
class RobotPlan:
    """The outcome for one robot."""

    robot: Robot
    priority: int
    success_class: SuccessClass
    budget: int
    attempts: int
    pieces: tuple[Piece, ...] | None
    reference: Coords | None
    min_turn_radius: float | None
    reason: Reason | None
    #: The wave (from 1) the robot drives in; None when discarded.
    wave: int | None = None
    #: Under ``timed``: its waits (set by :mod:`nipath.strategies.timed`), and what closed its way
    #: when discarded there.
    waits: tuple[TimedWait, ...] | None = None
    blocked_by: tuple[Blocker, ...] = ()

    @property
    def planned(self) -> bool:
        """Whether the robot got a path."""
        return self.pieces is not None

    @property
    def length(self) -> float | None:
        """Exact length of the path (None when discarded)."""
        return None if self.pieces is None else path_length(self.pieces)


@dataclass(frozen=True)
class Plan:
    """The outcome for all robots, in request order, with where the time went."""

    robots: tuple[RobotPlan, ...]
    #: Seconds per stage: visibility_graph, order, search, smoothing, collision, lanes.
    timings: dict[str, float] = field(default_factory=dict)
    #: Counters: graph nodes and edges, searches, collision checks, waves.
    stats: dict[str, int] = field(default_factory=dict)
    #: Under ``timed``: every robot planned alone on the map, the strategy's first
    #: pass (what :func:`nipath.strategies.timed.plan_alone` gives), in request order.
    alone: tuple[RobotPlan, ...] | None = None

    @property
    def waves(self) -> int:
        """How many waves the planned robots need (0 if none is planned)."""
        return max((r.wave or 0 for r in self.robots), default=0)


def _no_clock() -> float:
    return 0.0


class Timer:
    """Seconds per stage of a plan, and the caller's termination condition.

    Every stage of every strategy begins with :meth:`start`, which asks
    ``should_stop`` first: a strategy that starts its stages here stops where the
    caller asks.
    """

    def __init__(self, clock: Clock, should_stop: Callable[[], bool] | None = None) -> None:
        self.clock = clock
        self.should_stop = should_stop
        self.totals = {
            "visibility_graph": 0.0,
            "order": 0.0,
            "search": 0.0,
            "smoothing": 0.0,
            "collision": 0.0,
            "lanes": 0.0,
        }
        self._stage = ""
        self._t = 0.0

    def check(self) -> None:
        """Raise :class:`~nipath.errors.Stopped` if the caller asks to stop."""
        if self.should_stop is not None and self.should_stop():
            raise Stopped("planning stopped: should_stop returned true")

    def start(self, stage: str) -> None:
        """End the current stage and begin ``stage`` (asking ``should_stop`` first)."""
        # Every stage begins here (searches, smoothing, checks, rounds): where the
        # caller's termination condition is asked.
        self.check()
        now = self.clock()
        if self._stage:
            self.totals[self._stage] += now - self._t
        self._stage, self._t = stage, now

    def stop(self) -> None:
        """End the current stage."""
        self.start("")


def plan(
    problem: Problem,
    *,
    clock: Clock = _no_clock,
    motion: Motion | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Plan:
    """Plan non-intersecting smooth paths for every robot of ``problem``.

    Parameters
    ----------
    problem : Problem
        From :func:`nipath.make_problem`; ``problem.options.strategy`` picks the
        strategy (:func:`nipath.strategies.strategy_for`).
    clock : callable, optional
        Returns seconds; used only to fill ``Plan.timings`` (the core reads no clock
        of its own).
    motion : Motion, optional
        The robots' limits (``nipath.motion.parse_motion``): under ``timed``, who goes
        first at a meeting is judged on each robot's time-optimal profile instead of
        unit speed.
    should_stop : callable, optional
        Asked between robots, attempts, searches and rounds; when it returns true the
        planner raises :class:`~nipath.errors.Stopped` (a deadline is the caller's:
        the planner reads no clock).

    Returns
    -------
    Plan

    Examples
    --------
    >>> from nipath.problem import make_problem
    >>> p = make_problem({"map": {"obstacles": [[[4, -1], [6, -1], [6, 1], [4, 1]]]},
    ...                   "robots": [{"id": "a", "source": [0, 0], "destination": [10, 0]}],
    ...                   "turning_radius": 1})
    >>> r = plan(p).robots[0]
    >>> r.planned, r.attempts, r.wave, r.reference.tolist()
    (True, 1, 1, [[0.0, 0.0], [4.0, -1.0], [6.0, -1.0], [10.0, 0.0]])
    """
    from nipath.strategies import strategy_for  # the strategies build on this module

    timer = Timer(clock, should_stop)
    return strategy_for(problem.options.strategy).plan(problem, timer, motion=motion)


def smooth_reference(
    reference: Coords, opts: Options, tol: Tolerance, *, rescue: bool = False, fine: bool = False
) -> Smoothed | Misfit:
    """Smooth a reference path the way ``opts`` asks.

    Parameters
    ----------
    reference : (m + 1, 2) ndarray of float
    opts : Options
    tol : Tolerance
    rescue : bool, default False
        Curvature smoothing only: where one circle rounds every corner and an
        endpoint lies inside it, try a single arc through both endpoints.  Lanes plans
        ask for it; the thesis strategy keeps its plans as they were.
    fine : bool, default False
        Curvature smoothing only: pieces four times finer, whose circles are 0.5 %
        over ``R`` instead of 8 % (with ``rescue``'s single arcs, either way round).
        Lanes plans try it on a route that misfits with the default pieces, or whose
        arc hits an obstacle or a wall: tighter arcs fit where wider ones had no room.

    Returns
    -------
    Smoothed or Misfit
    """
    r = opts.turning_radius
    if r > 0 and opts.smoothing is Smoothing.CURVATURE:
        # Far from the origin the stored control points are rounded by up to the
        # coordinates' noise, which can cost an arc a few millionths of its radius
        # (5e8 extents out); aim that much wider where it is more than the slack.
        wider = tol.noise / r
        if wider > tol.curvature:
            r *= 1.0 + wider
        turn = FINE_PIECE_TURN if fine else MAX_PIECE_TURN
        out = round_corners(
            reference, turning_radius=r, tolerance=tol, piece_turn=turn, single_arc=rescue
        )
        least = opts.turning_radius * (1.0 - tol.curvature)
        if isinstance(out, Smoothed) and out.min_radius is not None and out.min_radius < least:
            # What the verifier would refuse (rounding far out, which round_corners
            # guards against where it can see it) is a misfit here: the robot tries
            # another route instead of coming back not_certified.
            k = next(
                k
                for k, p in enumerate(out.pieces)
                if p.kind == "quadratic" and quad_min_radius(*p.points) < least
            )
            return Misfit(out.edges[k][0])
        return out
    shifted = shift_path(reference, turning_radius=r, mode=opts.smoothing, tolerance=tol)
    return smooth_path(shifted, turning_radius=r, mode=opts.smoothing, tolerance=tol)


class Space:
    """Where one wave's robots search, and what they must avoid: the strategy's part.

    The common part: robots standing (during wave k the robots of earlier waves stand
    at their destinations for good; every other robot is at its source and may still
    drive to its destination in this wave, so both of its points stay free until it
    is planned), a collision checker of its own, and the robots still to be planned.
    A strategy's space says how the graph looks now (:meth:`search_graph`), what an
    accepted path does to it (:meth:`accept`) and what it may add for one robot's
    searches (waypoints round its endpoints, detours round robots in its way).

    Parameters
    ----------
    problem : Problem
    graph : VisibilityGraph
        The graph the wave starts from.
    checker : CollisionChecker
        The map's checker (:func:`nipath.strategies.map_checker`); the space gets a
        fresh one with its own robots standing.
    arrived : set of int
        Robots of earlier waves, at their destinations.
    avoid : array of (x, y), optional
        Paths alone (``timed``): only these points stand, and accepted paths are no
        obstacle to later ones.
    """

    #: Whether curvature smoothing may fall back to single arcs and finer pieces.
    rescue: bool = False
    #: Whether routes that run into robots standing still earn detour nodes.
    detours: bool = False

    def __init__(
        self,
        problem: Problem,
        graph: VisibilityGraph,
        checker: CollisionChecker,
        arrived: set[int],
        avoid: Coords | None = None,
    ) -> None:
        self.problem = problem
        robots = problem.robots
        self.independent = avoid is not None
        standing: list[Any] = []
        owner: list[int] = []
        if avoid is not None:
            standing = [tuple(p) for p in np.asarray(avoid, dtype=float).reshape(-1, 2)]
            owner = [-1] * len(standing)
        for j, r in enumerate(robots):
            if avoid is not None:
                break
            if j in arrived:
                standing.append(r.destination)
                owner.append(-1)
            else:
                standing += [r.source, r.destination]
                owner += [j, j]
        self.checker = checker.fresh(np.array(standing, dtype=float), np.array(owner))
        self._standing = np.array(standing, dtype=float).reshape(-1, 2)
        self._standing_owner = np.array(owner, dtype=np.int64)
        #: Standing points no longer kept free (destinations of robots gone home).
        self._standing_free = np.zeros(len(self._standing), dtype=bool)
        self.graph = graph
        self._material: Any = None
        #: Robots of this wave still to be planned after the current one.
        self.pending: set[int] = set()

    def search_graph(self) -> tuple[VisibilityGraph, BoolArray, Adjacency]:
        """Return the graph to search now, which of its edges are alive, its adjacency."""
        raise NotImplementedError

    def accept(self, i: int, nodes: IntArray, smoothed: Smoothed, samples: Samples) -> None:
        """Make an accepted path an obstacle for the rest of the wave."""
        raise NotImplementedError

    def connect(self, i: int, timer: Timer) -> None:
        """Get the graph ready for robot ``i``'s searches (nothing by default)."""

    def add_waypoints(self, i: int) -> IntArray:
        """Add free-space nodes round robot ``i``'s endpoints (none by default)."""
        return np.zeros(0, dtype=np.int64)

    def add_detours(self, i: int, blockers: Coords) -> IntArray:
        """Add free-space nodes round robots standing in ``i``'s way (none by default)."""
        return np.zeros(0, dtype=np.int64)

    def drop_waypoints(self, nodes: IntArray | None) -> None:
        """Remove a robot's waypoints once its attempts are over (none by default)."""

    def finish(self, stats: dict[str, int]) -> None:
        """Add the wave's counters to ``stats`` once its robots are planned."""

    def widen(
        self, usable: BoolArray, i: int
    ) -> tuple[VisibilityGraph, BoolArray, Adjacency, BoolArray]:
        """Return the graph to search after waypoints, and ``usable`` grown to match."""
        graph, alive, adjacency = self.search_graph()
        grown = alive[len(usable) :] & (
            (graph.owner[len(usable) :] == -1) | (graph.owner[len(usable) :] == i)
        )
        return graph, alive, adjacency, np.concatenate([usable, grown])

    def hits_material(self, samples: Samples, hit: int) -> bool:
        """Whether sample ``hit`` comes near the map's obstacles (not only other robots).

        Always false in a space that keeps no obstacles of its own (the thesis's).
        """
        if self._material is None or self._material.is_empty:
            return False
        seg = shapely.linestrings([samples.a[hit], samples.b[hit]])
        reach = float(samples.err[hit]) + 4.0 * self.problem.tolerance.separation
        return bool(shapely.dwithin(seg, self._material, reach + self.problem.options.clearance))

    def release_destination(self, i: int) -> None:
        """Let later paths of this wave pass robot ``i``'s destination (it stays home)."""
        dst = np.asarray(self.problem.robots[i].destination, dtype=float)
        mine = np.flatnonzero((self._standing_owner == i) & (self._standing == dst).all(axis=1))
        self.checker.release(mine)
        self._standing_free[mine] = True

    def others(self, i: int) -> Coords:
        """Where robots other than ``i`` stand (or may stand) now."""
        pts: Coords = self._standing[(self._standing_owner != i) & ~self._standing_free]
        return pts

    def blockers(self, samples: Samples, hit: int, i: int) -> Coords:
        """Return the robots standing still (not robot ``i``) that sample ``hit`` comes near.

        Those whose separation (with the sample's error and a few tolerances) the
        sample enters: the collision check's reason, when it was a standing robot.
        """
        pts = self.others(i)
        if not len(pts):
            return pts
        a, b = samples.a[hit], samples.b[hit]
        ab = b - a
        ll = float(ab @ ab)
        t = np.clip(((pts - a) @ ab) / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(pts))
        d = np.hypot(*(a + t[:, None] * ab - pts).T)
        reach = self.problem.options.separation + float(samples.err[hit])
        near: Coords = pts[d <= reach + 4.0 * self.problem.tolerance.separation]
        return near


def plan_robot(
    problem: Problem,
    state: Space,
    i: int,
    rank: int,
    success_class: SuccessClass,
    wave: int,
    timer: Timer,
    stats: dict[str, int],
    max_length: float | None = None,
) -> RobotPlan:
    """Plan robot ``i`` in ``state``: search, smooth, check, blame an edge, retry.

    Up to the robot's attempt budget (its success class), each attempt searches the
    shortest route on the edges still usable, smooths it, and checks it against the
    map and what stands in ``state``.  A misfit (an arc with no room) or a collision
    makes the edge it happened on unusable for this robot, and the next attempt
    searches again; a route that is found and clear is accepted into ``state``.

    Parameters
    ----------
    problem : Problem
    state : Space
        The strategy's space for this wave.
    i : int
        The robot (request order).
    rank : int
        Its place in the priority order.
    success_class : SuccessClass
        Its class, which sets its attempt budget.
    wave : int
        The wave it is planned in (from 1).
    timer : Timer
    stats : dict
        Counters (``searches``, ``checks``), updated.
    max_length : float, optional
        A path that is clear but longer than this is not accepted: the robot is
        discarded (``no_path``) and nothing of its path stays in ``state``.

    Returns
    -------
    RobotPlan
        Planned, or discarded with its reason.
    """
    opts = problem.options
    tol = problem.tolerance
    robot = problem.robots[i]
    budget = attempt_budget(success_class, opts.max_attempts)
    # Lanes plans smooth with single arcs and finer pieces where the default ones fail
    # (curvature smoothing only: the thesis's has no circles to refine).
    rescue = state.rescue and opts.smoothing is Smoothing.CURVATURE and opts.turning_radius > 0
    state.connect(i, timer)
    graph, alive, adjacency = state.search_graph()
    usable = alive & ((graph.owner == -1) | (graph.owner == i))
    src, dst = graph.source_node(i), graph.destination_node(i)
    reference: Coords | None = None
    misfits_only = True
    attempts = 0

    def discard(why: Reason) -> RobotPlan:
        return RobotPlan(robot, rank, success_class, budget, attempts, None, reference, None, why)

    waypoints: IntArray | None = None
    detours: IntArray | None = None
    blockers: list[Coords] = []
    misfits = 0

    def drop_extra() -> None:
        state.drop_waypoints(waypoints)
        state.drop_waypoints(detours)

    while attempts < budget:
        attempts += 1
        timer.start("search")
        stats["searches"] += 1
        nodes = shortest_path(adjacency, src, dst, usable=usable)
        if nodes is None and misfits and waypoints is None:
            # A route turned too sharply (typically at a corner next to an endpoint,
            # where the arc has no room): offer wide loops through free space round
            # both endpoints before giving up (lanes only).
            timer.start("lanes")
            waypoints = state.add_waypoints(i)
            if len(waypoints):
                graph, alive, adjacency, usable = state.widen(usable, i)
                timer.start("search")
                nodes = shortest_path(adjacency, src, dst, usable=usable)
        if nodes is None and blockers and detours is None:
            # Routes ran too near robots standing still, and none is left: offer nodes
            # round those robots (lanes only).
            timer.start("lanes")
            detours = state.add_detours(i, np.unique(np.concatenate(blockers), axis=0))
            if len(detours):
                graph, alive, adjacency, usable = state.widen(usable, i)
                timer.start("search")
                nodes = shortest_path(adjacency, src, dst, usable=usable)
        if nodes is None:
            drop_extra()
            # A robot whose every route failed only because its arcs did not fit is
            # held back by its turning radius, not by the map.
            return discard(
                Reason.TURNING_RADIUS if misfits_only and attempts > 1 else Reason.NO_PATH
            )
        reference = graph.coords[nodes]
        path_edges = adjacency.edge_ids(nodes)
        timer.start("smoothing")
        smoothed = smooth_reference(reference, opts, tol, rescue=rescue)
        fine = False
        if rescue and isinstance(smoothed, Misfit):
            # Circles 8 % over R (pieces of 45 degrees) leave no room; four times as
            # many pieces need only 0.5 %.  Only routes that misfit pay for them.
            finer = smooth_reference(reference, opts, tol, rescue=True, fine=True)
            if isinstance(finer, Smoothed):
                smoothed, fine = finer, True
        if isinstance(smoothed, Misfit):
            misfits += 1
            usable[path_edges[smoothed.edge]] = False
            continue
        samples = sample_smoothed(smoothed, tol.sample)
        timer.start("collision")
        stats["checks"] += 1
        hit = state.checker.first_collision(samples, i)
        if (
            hit is not None
            and rescue
            and not fine
            and samples.err[hit] > 0.0
            and state.hits_material(samples, hit)
        ):
            # The tighter arcs of finer pieces may clear the obstacle or wall an arc
            # hit (a U-turn over a rack under bounds close to it); not what a straight
            # leg, or another robot, is in the way of.
            timer.start("smoothing")
            finer = smooth_reference(reference, opts, tol, rescue=True, fine=True)
            if isinstance(finer, Smoothed):
                timer.start("collision")
                fine_samples = sample_smoothed(finer, tol.sample)
                if state.checker.first_collision(fine_samples, i) is None:
                    smoothed, samples, hit = finer, fine_samples, None
        if hit is not None:
            if fine:
                # The default arcs did not fit and the finer ones run into something:
                # still the turning radius that holds this route back.
                misfits += 1
            else:
                misfits_only = False
            usable[path_edges[int(samples.edge[hit])]] = False
            if opts.smoothing is Smoothing.THESIS and state.hits_material(samples, hit):
                # The thesis's arcs cut inside the corners they round: a route whose
                # arc ran into an obstacle (docking at a rack's end face) is what a
                # misfit is to curvature smoothing, and earns the waypoints too.
                misfits += 1
            if state.detours and detours is None:
                blockers.append(state.blockers(samples, hit, i))
            continue
        if max_length is not None and path_length(smoothed.pieces) > max_length:
            # Clear, but too long a way round: not accepted, so nothing of it stays.
            drop_extra()
            return discard(Reason.NO_PATH)
        timer.start("lanes")
        state.accept(i, nodes, smoothed, samples)
        drop_extra()
        return RobotPlan(
            robot,
            rank,
            success_class,
            budget,
            attempts,
            smoothed.pieces,
            reference,
            smoothed.min_radius,
            None,
            wave,
        )
    drop_extra()
    return discard(Reason.TURNING_RADIUS if misfits_only else Reason.ATTEMPTS_EXHAUSTED)
