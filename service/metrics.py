"""Prometheus metrics of one app instance (its own registry, so tests stay independent)."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest

__all__ = ["Metrics"]

_LATENCY = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60)


class Metrics:
    """The service's counters, histograms and gauges."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        self.requests = Counter(
            "nipath_http_requests_total",
            "HTTP requests by route and status",
            ["route", "method", "status"],
            registry=self.registry,
        )
        self.latency = Histogram(
            "nipath_http_request_duration_seconds",
            "HTTP request latency",
            ["route"],
            buckets=_LATENCY,
            registry=self.registry,
        )
        self.plan_seconds = Histogram(
            "nipath_plan_duration_seconds",
            "Time a worker spent on a plan",
            ["outcome"],
            buckets=_LATENCY,
            registry=self.registry,
        )
        self.queue_depth = Gauge(
            "nipath_queue_depth", "Plans waiting for a worker", registry=self.registry
        )
        self.robots = Counter(
            "nipath_robots_total", "Robots by outcome", ["status"], registry=self.registry
        )
        self.worker_restarts = Counter(
            "nipath_worker_restarts_total",
            "Worker processes replaced: died, killed after a time budget, hit the memory "
            "cap, or stopped because their client left",
            registry=self.registry,
        )
        self.map_cache = Counter(
            "nipath_map_cache_total",
            "Map cache lookups of the workers (hit: the map was built already), and "
            "entries evicted to stay within NIPATH_MAP_CACHE_BYTES",
            ["event"],
            registry=self.registry,
        )
        for event in ("hit", "miss", "eviction"):
            self.map_cache.labels(event)  # shown at 0 before the first plan

    def count_map_cache(self, hits: int, misses: int, evictions: int) -> None:
        """Add a worker's map cache counts since its last answer."""
        for event, n in (("hit", hits), ("miss", misses), ("eviction", evictions)):
            if n:
                self.map_cache.labels(event).inc(n)

    def render(self) -> bytes:
        """Return the metrics in the Prometheus text format."""
        return generate_latest(self.registry)
