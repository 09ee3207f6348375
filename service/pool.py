"""A pool of planner processes with a bounded queue, time budgets and self-healing.

Why not ``concurrent.futures.ProcessPoolExecutor``: it cannot stop one task.  A plan
that runs past its budget must be stopped by killing its process, and a process that
dies (killed, out of memory) must be replaced without taking the others down; here each
worker is a process with its own pipe, driven by one thread, so either is local.

Supervision: an idle driver thread wakes every :data:`_WATCH_SECONDS` to check that
its process is alive and replaces it if not, so ``/readyz`` recovers without traffic;
a busy one sees the death on its pipe at once.  Each worker caps its address space
(``RLIMIT_AS``) so that one huge plan fails with a ``MemoryError`` in that worker, which
then answers "too large" and is replaced, instead of the host running out of memory.
A plan whose client has gone is dropped from the queue, or stopped.

Stopping is cooperative: a worker arms a timer at the job's budget, and the server
signals it (``SIGUSR1``) when the client leaves.  Either sets the flag that the
planner's ``should_stop`` reads between robots, attempts, searches and rounds (it then
raises :class:`nipath.Stopped`); a job still running a tenth of a second later (a map
read, the verifier) gets :class:`_Stopped` raised at its next Python step.  The
worker answers "stopped" and takes the next job, so neither a tiny
``?time_budget`` nor a client leaving mid-plan costs a process start.  Only a worker
that has not answered ``stop_grace`` seconds later (inside compiled code that cannot
be interrupted, such as a graph build) is killed and replaced.

Jobs are plans (``kind="plan"``), map reads for ``POST /map`` (``kind="map"``) or the
fleet at a time for ``POST /plan/advance`` (``kind="advance"``): the
same queue, limits, budget and cancellation.
"""

from __future__ import annotations

import asyncio
import gc
import json
import multiprocessing as mp
import os
import queue
import resource
import signal
import threading
import time
from collections.abc import Awaitable, Callable
from concurrent.futures import Future, InvalidStateError
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

import orjson

__all__ = ["TOO_LARGE", "Outcome", "PlanPool", "QueueFull", "ShuttingDown"]

#: How often a driver waiting on its worker looks whether the client has left.
_ABANDON_POLL = 0.05

#: What a plan that ran out of its worker's memory is told (a 422, not a 500).
TOO_LARGE = (
    "the request is too large to plan within the memory limit of a worker "
    "(NIPATH_WORKER_MEMORY); use fewer obstacles, vertices or robots"
)
# How often an idle driver checks its worker: a dead one is replaced within this
# plus the start-up of a new process.
_WATCH_SECONDS = 0.2


class QueueFull(Exception):
    """Every worker is busy and the queue is full: try again later."""


class ShuttingDown(Exception):
    """The service is stopping: it takes no new plans (another replica may)."""


@dataclass(frozen=True, slots=True)
class Outcome:
    """What a worker made of one job."""

    # "ok", "input_error", "timeout", "crashed", "cancelled", "error", and
    # "unavailable": still unfinished when the service's drain time ran out.
    kind: str
    #: Whether the worker was killed and replaced (a timeout or a cancel that did not
    #: stop within the grace; a crash).
    replaced: bool = False
    body: bytes = b""
    location: str = ""
    message: str = ""
    #: Every part of the map an input error concerns (``InputError.merged``).
    merged: tuple[str, ...] = ()
    seconds: float = 0.0
    robots: tuple[int, int] = (0, 0)  # planned, discarded
    #: The worker's map cache since its last answer: hits, misses, evictions.
    map_cache: tuple[int, int, int] = (0, 0, 0)


@dataclass
class _Job:
    request: dict[str, Any] | bytes
    picture: bool
    budget: float
    limits: dict[str, int] = field(default_factory=dict)
    future: Future[Outcome] = field(default_factory=Future)
    vda5050: bool = False
    abandoned: bool = False
    kind: str = "plan"
    #: When the client left (time.monotonic), for the stop grace.
    abandoned_at: float = 0.0


def _check_limits(request: dict[str, Any], limits: dict[str, int]) -> None:
    """Size limits for maps only known once read (SVG, GeoJSON), checked in the worker.

    The readers stop at the first obstacle or vertex over the limit, before any polygon
    is merged or validated; the message then gets the setting's name.
    """
    import nipath

    try:
        nipath.load_problem(
            request,
            max_obstacles=limits.get("max_obstacles"),
            max_vertices=limits.get("max_vertices"),
        )
    except nipath.InputError as err:
        if err.location == "map" and err.message.startswith("has more than"):
            name = "OBSTACLES" if "obstacles" in err.message else "VERTICES"
            raise nipath.InputError(
                "map", f"{err.message} of this service (NIPATH_MAX_{name})"
            ) from err
        raise


class _Stopped(BaseException):
    """Raised in a worker's job at its deadline or when its client left.

    A ``BaseException``, so that no ``except Exception`` of the planner or of a
    library it calls turns the stop into an error of the request.
    """


# Whether the worker is inside a job: a stop signal that comes after the job (its
# answer on its way) is ignored, not raised in the loop that waits for the next one.
_busy = False
# Whether the current job was told to stop: whatever it raises then is the stop.
_fired = False
# Raised again this often until the job has unwound: a stop raised where it is
# swallowed (a __del__, a callback whose caller ignores errors) is not the last.
_AGAIN_SECONDS = 0.1


def _stop_job(signum: int, frame: Any) -> None:
    global _fired
    if _busy:
        signal.setitimer(signal.ITIMER_REAL, _AGAIN_SECONDS)
        if _fired:
            # The planner has not stopped at its next check (or the job has none: a
            # map read, the verifier): stop it here, at its next Python step.
            raise _Stopped
        # First the planner's own termination condition (should_stop, between robots,
        # attempts and searches), which stops it where its state is whole.
        _fired = True


def _stop_asked() -> bool:
    """Return whether this job was told to stop (the planner's ``should_stop``)."""
    return _fired


def _run_job(job: Any, budget: float) -> tuple[Any, ...]:
    """Answer one job, stopped at ``budget`` seconds (or by the server's signal)."""
    global _busy, _fired
    _fired = False
    # Armed inside the try: a budget of a microsecond fires before the next line, and
    # a stop raised outside it would leave the timer armed and the worker "busy" (the
    # next signal then raised in the loop that waits for a job, and the worker died).
    try:
        _busy = True
        signal.setitimer(signal.ITIMER_REAL, budget)
        return _answer(*job)
    finally:
        _busy = False
        signal.setitimer(signal.ITIMER_REAL, 0)


def _worker_main(conn: Connection, memory: int) -> None:
    """Serve jobs from the pipe until it closes (runs in the worker process)."""
    import nipath

    # Compile (or load) the visibility kernels now, not in the first request.
    nipath.warm_up()
    if memory:
        # After the imports, so that a small cap fails plans, not every start-up.
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    signal.signal(signal.SIGALRM, _stop_job)
    signal.signal(signal.SIGUSR1, _stop_job)
    conn.send(("ready",))
    while True:
        try:
            raw, picture, limits, vda5050, kind, budget = conn.recv()
            request = _loads(raw)
        except (EOFError, OSError):
            return
        except _Stopped:  # a late stop of the job before: nothing to stop now
            continue
        except MemoryError:  # the request alone does not fit under the cap
            _out_of_memory(conn)
        full = False
        try:
            conn.send(_run_job((request, picture, limits, vda5050, kind), budget))
        except (_Stopped, nipath.Stopped):
            request = None
            conn.send(("stopped",))
        except nipath.InputError as err:
            # A reader that turned the stop into an error of the input ("cannot be read").
            conn.send(
                ("stopped",)
                if _fired
                else ("input_error", err.location, err.message, tuple(err.merged))
            )
        except MemoryError:
            full = True
        except Exception as err:  # any planner bug becomes a 500 for this request only
            if _fired:
                # The stop raised inside a call from compiled code, which reported it
                # as its own error (numba: "SystemError: ... with an exception set").
                request = None
                conn.send(("stopped",))
            elif "bad_alloc" in str(err):  # GEOS out of memory, as a GEOSException
                full = True
            else:
                conn.send(("error", f"{type(err).__name__}: {err}"))
        if full:
            # Out of the handler, the failed plan's frames (held by the traceback) are
            # gone, and so is the request: room to send the answer, which failed when
            # GEOS ran out in a batch of arrays those frames still held.
            request = None
            _out_of_memory(conn)


# A top-level key no request has: make_problem refuses it before it checks the map,
# so that load_problem stops once the map has been read within the size limits.
_MAP_ONLY = "\x00map-only"


def _read_map(map_: Any, limits: dict[str, int]) -> dict[str, Any]:
    """Read a map for ``POST /map`` within the size limits: the outline it answers.

    The limits are checked while the map is read (``load_problem``; the outline reader
    takes none), then the outline is read as the viewer draws it.
    """
    import nipath
    from nipath.render import map_outline

    if limits:
        try:
            _check_limits({"map": map_, _MAP_ONLY: True}, limits)
        except nipath.InputError as err:
            if err.location != _MAP_ONLY:
                raise
    outline = map_outline(map_)
    if len(outline["obstacles"]) > limits.get("max_obstacles", len(outline["obstacles"])):
        raise nipath.InputError(
            "map",
            f"{len(outline['obstacles'])} obstacles exceed the limit of "
            f"{limits['max_obstacles']} (NIPATH_MAX_OBSTACLES)",
        )
    return outline


def _answer(
    request: Any, picture: bool, limits: Any, vda5050: bool, kind: str = "plan"
) -> tuple[Any, ...]:
    """Answer one job in the worker: the message for the server."""
    import nipath

    if kind == "map":
        return ("ok", orjson.dumps(_read_map(request.get("map"), limits)), 0, 0)
    if kind == "advance":
        # It times every robot of the plan again: CPU work with the plans' limits.
        state = nipath.advance(request["request"], request["response"], request["t"])
        return ("ok", orjson.dumps(state), 0, 0)
    if limits:
        _check_limits(request, limits)
    body = nipath.plan_json(request, should_stop=_stop_asked)
    s = body["summary"]
    if vda5050:
        data = orjson.dumps(nipath.to_vda5050(request, body))
    elif picture:
        data = nipath.render_svg(request, body).encode()
    else:
        data = orjson.dumps(body)
    return ("ok", data, s["planned"], s["discarded"], _map_cache_counts())


#: The worker's map cache counters when it last answered.
_map_cache_sent = (0, 0, 0)


def _map_cache_counts() -> tuple[int, int, int]:
    """Return the map cache's hits, misses and evictions since the last answer."""
    global _map_cache_sent
    from nipath import mapcache

    s = mapcache.stats()
    now = (s["hits"], s["misses"], s["evictions"])
    delta = (now[0] - _map_cache_sent[0], now[1] - _map_cache_sent[1], now[2] - _map_cache_sent[2])
    _map_cache_sent = now
    return delta


def _loads(raw: bytes) -> Any:
    """Parse a request sent as JSON bytes, with the garbage collector paused.

    JSON, not pickle: orjson writes a 4 MB request in milliseconds where pickle holds
    the server's GIL for half a second.  The worker reads it with the standard library,
    which raises ``MemoryError`` at the memory cap where orjson crashes the process.  A
    JSON tree has no cycles, and collecting while it is built would scan it again and
    again (four times slower).
    """
    gc.disable()
    try:
        return json.loads(raw)
    finally:
        gc.enable()


def _out_of_memory(conn: Connection) -> None:
    """Answer "too large", then exit: the pool replaces a worker whose heap hit the cap."""
    try:
        conn.send(("too_large",))
    finally:
        os._exit(3)


class _Worker:
    def __init__(self, ctx: Any, memory: int) -> None:
        self._ctx = ctx
        self._memory = memory
        self.process: Any = None
        self.conn: Connection | None = None
        self.ready = False
        self.restarts = 0
        self.on_restart: Callable[[], None] = lambda: None
        self.job: _Job | None = None
        # Set once the pool stops: the process is never started again.
        self.stopped = False
        self.start()

    def start(self) -> None:
        self.ready = False
        parent, child = self._ctx.Pipe()
        self.process = self._ctx.Process(
            target=_worker_main, args=(child, self._memory), daemon=True
        )
        self.process.start()
        child.close()
        self.conn = parent

    def kill(self) -> None:
        if self.process is not None and self.process.is_alive():
            self.process.kill()
        if self.process is not None:
            self.process.join(5)
        if self.conn is not None:
            self.conn.close()

    def restart(self) -> None:
        self.kill()
        if self.stopped:
            return
        self.restarts += 1
        self.on_restart()
        self.start()

    def wait_ready(self, timeout: float = 120.0) -> None:
        """Block until the worker has imported nipath (or died)."""
        if self.ready or self.conn is None or self.stopped:
            return
        try:
            if self.conn.poll(timeout) and self.conn.recv() == ("ready",):
                self.ready = True
        except (EOFError, OSError):
            self.ready = False


class PlanPool:
    """Run plans in ``workers`` processes; at most ``queue_size`` wait for one.

    Parameters
    ----------
    workers : int
    queue_size : int
    on_queue : callable, optional
        Called with the queue depth whenever it changes (for metrics).
    memory : int, default 0
        Address-space cap of each worker process in bytes (0: none).
    on_restart : callable, optional
        Called whenever a worker is replaced (for metrics).
    stop_grace : float, default 5.0
        Seconds a worker has to stop a job past its budget, or after its client left,
        before it is killed and replaced.
    """

    def __init__(
        self,
        workers: int,
        queue_size: int,
        on_queue: Callable[[int], None] | None = None,
        *,
        memory: int = 0,
        on_restart: Callable[[], None] | None = None,
        stop_grace: float = 5.0,
    ) -> None:
        self._ctx = mp.get_context("spawn")
        self._grace = stop_grace
        self._queue: queue.Queue[_Job | None] = queue.Queue(maxsize=queue_size)
        self._on_queue = on_queue or (lambda depth: None)
        self._workers = [_Worker(self._ctx, memory) for _ in range(workers)]
        for w in self._workers:
            w.on_restart = on_restart or (lambda: None)
        self._started = [threading.Event() for _ in range(workers)]
        self._threads = [
            threading.Thread(target=self._drive, args=(i,), daemon=True, name=f"nipath-worker-{i}")
            for i in range(workers)
        ]
        # The job of each future not yet done, for abandon().
        self._jobs: dict[Future[Outcome], _Job] = {}
        self._closed = False
        self._draining = False
        self._lock = threading.Lock()
        for t in self._threads:
            t.start()

    @property
    def size(self) -> int:
        """Number of worker processes."""
        return len(self._workers)

    def pids(self) -> list[int]:
        """Return the process ids of the workers (for operators and tests)."""
        return [w.process.pid for w in self._workers]

    def alive(self) -> bool:
        """Whether every worker process is running."""
        return not self._closed and all(w.ready and w.process.is_alive() for w in self._workers)

    def restarts(self) -> int:
        """Return how many times a worker was replaced (timeouts, deaths, memory)."""
        return sum(w.restarts for w in self._workers)

    def depth(self) -> int:
        """Return the number of plans waiting for a worker."""
        return self._queue.qsize()

    def submit(
        self,
        request: dict[str, Any] | bytes,
        *,
        picture: bool,
        budget: float,
        limits: dict[str, int] | None = None,
        vda5050: bool = False,
        kind: str = "plan",
    ) -> Future[Outcome]:
        """Queue a plan; raise :class:`QueueFull` at once if there is no room.

        ``request`` is the request body, parsed or as JSON bytes (what waits in the
        queue is then only bytes, which no garbage collection scans).

        ``limits`` (``max_obstacles``, ``max_vertices``) are checked in the worker once
        the map is read, for maps whose size is unknown before (SVG, GeoJSON).
        ``vda5050`` answers the VDA 5050 orders (:func:`nipath.to_vda5050`) instead.
        ``kind="map"`` reads ``request["map"]`` into the outline ``POST /map`` answers.
        """
        if self._draining or self._closed:
            raise ShuttingDown
        job = _Job(request, picture, budget, limits or {}, vda5050=vda5050, kind=kind)
        self._jobs[job.future] = job  # before the queue: a driver may finish it at once
        try:
            self._queue.put_nowait(job)
        except queue.Full:
            del self._jobs[job.future]
            raise QueueFull from None
        self._on_queue(self._queue.qsize())
        return job.future

    def abandon(self, future: Future[Outcome]) -> None:
        """Drop a plan nobody waits for: from the queue, or by stopping its worker.

        A queued plan is skipped when its turn comes; a running one is signalled to
        stop, and its driver kills the worker only if it has not stopped within the
        stop grace.
        """
        job = self._jobs.get(future)
        if job is None or future.done():
            return
        job.abandoned_at = time.monotonic()
        job.abandoned = True
        for worker in self._workers:
            if worker.job is job and worker.process.is_alive():
                try:
                    os.kill(worker.process.pid, signal.SIGUSR1)
                except ProcessLookupError:
                    pass

    async def outcome(self, future: Future[Outcome], gone: Awaitable[object]) -> Outcome | None:
        """Wait for a plan, or for ``gone`` (the client leaving): then abandon it, None."""
        plan: asyncio.Future[Any] = asyncio.wrap_future(future)
        left: asyncio.Future[Any] = asyncio.ensure_future(gone)
        try:
            done, _ = await asyncio.wait({plan, left}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            left.cancel()
        if plan in done:
            result: Outcome = plan.result()
            return result
        self.abandon(future)
        return None

    def wait_ready(self, timeout: float = 120.0) -> bool:
        """Block until every worker has started (or ``timeout``); return whether all did.

        Returns at once, False, when :meth:`stop` ran while a worker was starting.
        """
        deadline = time.monotonic() + timeout
        return all(e.wait(max(0.0, deadline - time.monotonic())) for e in self._started)

    def drain(self, timeout: float) -> None:
        """Begin stopping: take no new plans, and give the ones in flight ``timeout`` s.

        A worker still starting (importing, compiling the kernels) has no plan to finish
        and is stopped at once.  Plans not finished when the time is up are answered
        ``"unavailable"`` and their workers stopped.  Returns at once; :meth:`close`
        then waits for the rest.
        """
        with self._lock:
            if self._draining:
                return
            self._draining = True
        for w in self._workers:
            if not w.ready:
                w.stopped = True
                w.kill()
        timer = threading.Timer(timeout, self.stop)
        timer.daemon = True
        timer.start()

    def stop(self) -> None:
        """Stop now: every plan not finished is answered ``"unavailable"``, workers killed."""
        self._draining = True
        for w in self._workers:
            w.stopped = True
        for future, job in list(self._jobs.items()):
            job.abandoned = True
            _settle(future, Outcome("unavailable"))
        while True:  # the queued jobs are answered above; make room for the sentinels
            try:
                self._queue.get_nowait()
            except queue.Empty:
                break
        for w in self._workers:
            w.kill()

    def _drive(self, i: int) -> None:
        worker = self._workers[i]
        worker.wait_ready()
        self._started[i].set()
        while True:
            try:
                job = self._queue.get(timeout=_WATCH_SECONDS)
            except queue.Empty:
                if worker.stopped:
                    return
                if not self._closed and not worker.process.is_alive():
                    worker.restart()  # died while idle: replace it before any plan needs it
                if not self._closed and not worker.ready:
                    worker.wait_ready()
                continue
            self._on_queue(self._queue.qsize())
            if job is None:
                return
            # Claim the job before looking at ``abandoned``: abandon() sets that flag
            # before it looks for the worker, so one of the two always sees the other.
            worker.job = job
            try:
                if job.abandoned or not job.future.set_running_or_notify_cancel():
                    _settle(job.future, Outcome("cancelled"))
                    continue
                _settle(job.future, self._run(worker, job))
            except Exception as err:  # a driver thread must never die with its job
                _settle(job.future, Outcome("error", message=repr(err)))
            finally:
                worker.job = None
                self._jobs.pop(job.future, None)

    def _run(self, worker: _Worker, job: _Job) -> Outcome:
        t0 = time.perf_counter()
        if worker.conn is None or not worker.process.is_alive():
            worker.restart()
        worker.wait_ready()
        if worker.stopped:
            return Outcome("unavailable", seconds=time.perf_counter() - t0)
        if job.abandoned:  # its client left while the worker was being replaced
            return Outcome("cancelled", seconds=time.perf_counter() - t0)
        conn = worker.conn
        if conn is None or not worker.ready:
            return Outcome("crashed", message="the worker could not start")
        try:
            raw = job.request if isinstance(job.request, bytes) else orjson.dumps(job.request)
            conn.send((raw, job.picture, job.limits, job.vda5050, job.kind, job.budget))
            ready = self._wait(conn, job)
        except (OSError, EOFError):
            ready = True
        if not ready:
            # Answered at once; the new process warms up while its driver is idle.
            worker.restart()
            kind = "cancelled" if job.abandoned else "timeout"
            return Outcome(kind, replaced=True, seconds=time.perf_counter() - t0)
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            worker.process.join(1)
            code = worker.process.exitcode
            worker.restart()
            worker.wait_ready()
            kind = "cancelled" if job.abandoned else "crashed"
            return Outcome(
                kind, message=f"exit code {code}", replaced=True, seconds=time.perf_counter() - t0
            )
        elapsed = time.perf_counter() - t0
        if msg[0] == "stopped":
            return Outcome("cancelled" if job.abandoned else "timeout", seconds=elapsed)
        if msg[0] == "too_large":
            worker.restart()
            worker.wait_ready()
            return Outcome(
                "input_error", location="", message=TOO_LARGE, replaced=True, seconds=elapsed
            )
        if msg[0] == "ok":
            counts = msg[4] if len(msg) > 4 else (0, 0, 0)
            return Outcome(
                "ok", body=msg[1], seconds=elapsed, robots=(msg[2], msg[3]), map_cache=counts
            )
        if msg[0] == "input_error":
            merged = tuple(msg[3]) if len(msg) > 3 else ()
            return Outcome(
                "input_error", location=msg[1], message=msg[2], merged=merged, seconds=elapsed
            )
        return Outcome("error", message=msg[1], seconds=elapsed)

    def _wait(self, conn: Connection, job: _Job) -> bool:
        """Wait for the worker's answer; False once it is late past the stop grace.

        The worker stops itself at the budget; the server's own deadline is the budget
        plus the grace, or the grace after the client left.
        """
        deadline = time.monotonic() + job.budget + self._grace
        while True:
            if job.abandoned:
                deadline = min(deadline, job.abandoned_at + self._grace)
            left = deadline - time.monotonic()
            if left <= 0:
                return bool(conn.poll(0))
            if conn.poll(min(left, _ABANDON_POLL)):
                return True

    def close(self, timeout: float = 60.0) -> None:
        """Let queued plans finish (for at most ``timeout`` s), then stop the workers.

        Plans still unfinished then are answered ``"unavailable"``.
        """
        if self._closed:
            return
        self.drain(timeout)
        self._closed = True
        for _ in self._threads:
            try:
                self._queue.put(None, timeout=timeout)
            except queue.Full:
                self.stop()
                self._queue.put(None)
        deadline = time.monotonic() + timeout + 1.0
        for t in self._threads:
            t.join(timeout=max(0.0, deadline - time.monotonic()))
        self.stop()
        for w in self._workers:
            w.process.join(1)


def _settle(future: Future[Outcome], outcome: Outcome) -> None:
    """Give ``future`` its outcome unless it has one (a stopped pool answers first)."""
    try:
        future.set_result(outcome)
    except InvalidStateError:
        pass
