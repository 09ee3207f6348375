"""A pool of planner processes with a bounded queue, time budgets and self-healing.

Why not ``concurrent.futures.ProcessPoolExecutor``: it cannot stop one task.  A plan
that runs past its budget must be stopped by killing its process, and a process that
dies (killed, out of memory) must be replaced without taking the others down; here each
worker is a process with its own pipe, driven by one thread, so either is local.
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

import orjson

__all__ = ["Outcome", "PlanPool", "QueueFull"]


class QueueFull(Exception):
    """Every worker is busy and the queue is full: try again later."""


@dataclass(frozen=True, slots=True)
class Outcome:
    """What a worker made of one job."""

    kind: str  # "ok", "input_error", "timeout", "crashed", "error"
    body: bytes = b""
    location: str = ""
    message: str = ""
    seconds: float = 0.0
    robots: tuple[int, int] = (0, 0)  # planned, discarded


@dataclass
class _Job:
    request: dict[str, Any]
    picture: bool
    budget: float
    limits: dict[str, int] = field(default_factory=dict)
    future: Future[Outcome] = field(default_factory=Future)
    vda5050: bool = False


def _over_limits(request: dict[str, Any], limits: dict[str, int]) -> tuple[str, str] | None:
    """Size limits for maps only known once read (SVG, GeoJSON), checked in the worker."""
    import nipath

    problem = nipath.load_problem(request)
    obstacles = len(problem.obstacles)
    vertices = sum(len(o) for o in problem.obstacles)
    if obstacles > limits.get("max_obstacles", obstacles):
        return "map", (
            f"{obstacles} obstacles exceed this service's limit of "
            f"{limits['max_obstacles']} (NIPATH_MAX_OBSTACLES)"
        )
    if vertices > limits.get("max_vertices", vertices):
        return "map", (
            f"{vertices} vertices exceed this service's limit of "
            f"{limits['max_vertices']} (NIPATH_MAX_VERTICES)"
        )
    return None


def _worker_main(conn: Connection) -> None:
    """Serve jobs from the pipe until it closes (runs in the worker process)."""
    import nipath

    conn.send(("ready",))
    while True:
        try:
            request, picture, limits, vda5050 = conn.recv()
        except (EOFError, OSError):
            return
        try:
            if limits:
                over = _over_limits(request, limits)
                if over is not None:
                    conn.send(("input_error", *over))
                    continue
            body = nipath.plan_json(request)
            s = body["summary"]
            if vda5050:
                data = orjson.dumps(nipath.to_vda5050(request, body))
            elif picture:
                data = nipath.render_svg(request, body).encode()
            else:
                data = orjson.dumps(body)
            conn.send(("ok", data, s["planned"], s["discarded"]))
        except nipath.InputError as err:
            conn.send(("input_error", err.location, err.message))
        except Exception as err:  # any planner bug becomes a 500 for this request only
            conn.send(("error", f"{type(err).__name__}: {err}"))


class _Worker:
    def __init__(self, ctx: Any) -> None:
        self._ctx = ctx
        self.process: Any = None
        self.conn: Connection | None = None
        self.ready = False
        self.start()

    def start(self) -> None:
        self.ready = False
        parent, child = self._ctx.Pipe()
        self.process = self._ctx.Process(target=_worker_main, args=(child,), daemon=True)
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
        self.start()

    def wait_ready(self, timeout: float = 120.0) -> None:
        """Block until the worker has imported nipath (or died)."""
        if self.ready or self.conn is None:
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
    """

    def __init__(
        self, workers: int, queue_size: int, on_queue: Callable[[int], None] | None = None
    ) -> None:
        self._ctx = mp.get_context("spawn")
        self._queue: queue.Queue[_Job | None] = queue.Queue(maxsize=queue_size)
        self._on_queue = on_queue or (lambda depth: None)
        self._workers = [_Worker(self._ctx) for _ in range(workers)]
        self._started = [threading.Event() for _ in range(workers)]
        self._threads = [
            threading.Thread(target=self._drive, args=(i,), daemon=True, name=f"nipath-worker-{i}")
            for i in range(workers)
        ]
        self._closed = False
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

    def depth(self) -> int:
        """Return the number of plans waiting for a worker."""
        return self._queue.qsize()

    def submit(
        self,
        request: dict[str, Any],
        *,
        picture: bool,
        budget: float,
        limits: dict[str, int] | None = None,
        vda5050: bool = False,
    ) -> Future[Outcome]:
        """Queue a plan; raise :class:`QueueFull` at once if there is no room.

        ``limits`` (``max_obstacles``, ``max_vertices``) are checked in the worker once
        the map is read, for maps whose size is unknown before (SVG, GeoJSON).
        ``vda5050`` answers the VDA 5050 orders (:func:`nipath.to_vda5050`) instead.
        """
        job = _Job(request, picture, budget, limits or {}, vda5050=vda5050)
        try:
            self._queue.put_nowait(job)
        except queue.Full:
            raise QueueFull from None
        self._on_queue(self._queue.qsize())
        return job.future

    def wait_ready(self, timeout: float = 120.0) -> bool:
        """Block until every worker has started (or ``timeout``); return whether all did."""
        deadline = time.monotonic() + timeout
        return all(e.wait(max(0.0, deadline - time.monotonic())) for e in self._started)

    def _drive(self, i: int) -> None:
        self._workers[i].wait_ready()
        self._started[i].set()
        while True:
            job = self._queue.get()
            self._on_queue(self._queue.qsize())
            if job is None:
                return
            try:
                job.future.set_result(self._run(self._workers[i], job))
            except Exception as err:  # a driver thread must never die with its job
                job.future.set_result(Outcome("error", message=repr(err)))

    def _run(self, worker: _Worker, job: _Job) -> Outcome:
        t0 = time.perf_counter()
        if worker.conn is None or not worker.process.is_alive():
            worker.restart()
        worker.wait_ready()
        conn = worker.conn
        if conn is None or not worker.ready:
            return Outcome("crashed", message="the worker could not start")
        try:
            conn.send((job.request, job.picture, job.limits, job.vda5050))
            ready = conn.poll(job.budget)
        except (OSError, EOFError):
            ready = True
        if not ready:
            worker.restart()
            worker.wait_ready()
            return Outcome("timeout", seconds=time.perf_counter() - t0)
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            worker.process.join(1)
            code = worker.process.exitcode
            worker.restart()
            worker.wait_ready()
            return Outcome("crashed", message=f"exit code {code}", seconds=time.perf_counter() - t0)
        elapsed = time.perf_counter() - t0
        if msg[0] == "ok":
            return Outcome("ok", body=msg[1], seconds=elapsed, robots=(msg[2], msg[3]))
        if msg[0] == "input_error":
            return Outcome("input_error", location=msg[1], message=msg[2], seconds=elapsed)
        return Outcome("error", message=msg[1], seconds=elapsed)

    def close(self) -> None:
        """Let queued plans finish, then stop the workers."""
        if self._closed:
            return
        self._closed = True
        for _ in self._threads:
            self._queue.put(None)
        for t in self._threads:
            t.join(timeout=60)
        for w in self._workers:
            if w.conn is not None:
                w.conn.close()
            w.process.join(5)
            w.kill()
