"""Service settings, read from ``NIPATH_*`` environment variables."""

from __future__ import annotations

import os
from functools import lru_cache
from typing import Annotated

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

__all__ = ["Settings", "default_worker_memory", "get_settings"]


def _cores() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)


def _memory_total() -> int:
    """Physical memory in bytes (0 when the platform does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0


def default_worker_memory(workers: int | None = None) -> int:
    """Half the machine's memory shared by the workers, within 1 to 4 GiB each.

    Half, so that every worker at its cap still leaves the server, the uploads in
    flight and the rest of the host room.
    """
    gib = 1024**3
    share = _memory_total() // (2 * (workers or _cores()))
    return int(min(4 * gib, max(gib, share)))


class Settings(BaseSettings):
    """Every knob of the service; each maps to ``NIPATH_<NAME>`` (e.g. ``NIPATH_PORT``)."""

    model_config = SettingsConfigDict(env_prefix="NIPATH_", env_ignore_empty=True, extra="ignore")

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    workers: int = Field(default_factory=_cores, ge=1, description="planner processes")
    queue_size: int = Field(64, ge=1, description="plans that may wait for a worker")
    time_budget: float = Field(30.0, gt=0, description="seconds a plan may take")
    drain_timeout: float = Field(
        30.0,
        ge=0,
        description="seconds a stopping service gives the plans in flight (then 503)",
    )
    max_body_bytes: int = Field(8 * 1024 * 1024, ge=1024)
    # Sizes today's planner finishes well within the default 30 s budget on a 2-core
    # host (bench/limits.py, README "Limits the service keeps"), with room left for a
    # request near several limits at once.
    max_obstacles: int = Field(1_600, ge=1)
    max_vertices: int = Field(10_000, ge=3)
    max_robots: int = Field(800, ge=1)
    worker_memory: int = Field(
        0, ge=0, description="address-space cap of a worker in bytes (0: sized for the host)"
    )
    read_timeout: float = Field(
        30.0, gt=0, description="seconds a client may take to send its whole body"
    )
    max_uploads: int = Field(16, ge=1, description="request bodies read at the same time")
    map_cache_bytes: int = Field(
        256 * 1024 * 1024,
        ge=0,
        description="bytes each worker keeps of maps already built (0: build every map anew)",
    )
    min_upload_rate: int = Field(
        10 * 1024,
        ge=0,
        description="bytes per second a body must average after upload_grace (0: any)",
    )
    upload_grace: float = Field(
        2.0, ge=0, description="seconds a body may arrive slower than min_upload_rate"
    )
    # 64 MiB of request bodies become about 0.6 GiB of parsed JSON in the server.
    max_pending_bytes: int = Field(
        64 * 1024 * 1024,
        ge=1024,
        description="bytes of request bodies read, parsed or waiting for a worker at once "
        "(503 past it)",
    )
    stop_grace: float = Field(
        5.0,
        ge=0,
        description="seconds a worker has to stop a plan past its budget (or whose client "
        "left) before it is killed and replaced",
    )
    max_connections: int = Field(
        256, ge=1, description="connections and requests served at once (503 past it)"
    )
    api_keys: Annotated[list[str], NoDecode] = Field(default_factory=list)
    cors_origins: Annotated[list[str], NoDecode] = Field(default_factory=list)

    def worker_memory_bytes(self) -> int:
        """Return the memory cap of each worker: the setting, or sized for the host."""
        return self.worker_memory or default_worker_memory(self.workers)

    @field_validator("api_keys", "cors_origins", mode="before")
    @classmethod
    def _split(cls, value: object) -> object:
        if isinstance(value, str):
            return [v.strip() for v in value.split(",") if v.strip()]
        return value


@lru_cache
def get_settings() -> Settings:
    """Return the settings, read once from the environment."""
    return Settings()
