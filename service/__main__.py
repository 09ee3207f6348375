"""``python -m service [--host H] [--port P] [--workers N]``: run the service with uvicorn.

Command-line options override the ``NIPATH_*`` environment.  Logs are JSON lines on
stderr; SIGTERM / Ctrl-C stop accepting connections and new plans (503), give the
plans in flight ``NIPATH_DRAIN_TIMEOUT`` seconds (then 503), then stop the workers.
During start-up they stop it at once, compiling included.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
from types import FrameType

import uvicorn
from fastapi import FastAPI

from service.config import get_settings
from service.main import begin_stop, create_app


class _JsonFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        msg = record.getMessage()
        if msg.startswith("{"):
            try:
                payload = json.loads(msg)
            except ValueError:
                payload = {"message": msg}
        else:
            payload = {"message": msg}
        payload = {
            "ts": round(record.created, 3),
            "level": record.levelname.lower(),
            "logger": record.name,
            **payload,
        }
        if record.exc_info:
            payload["exception"] = self.formatException(record.exc_info)
        return json.dumps(payload)


LOG_CONFIG = {
    "version": 1,
    "disable_existing_loggers": False,
    "formatters": {"json": {"()": _JsonFormatter}},
    "handlers": {
        "stderr": {
            "class": "logging.StreamHandler",
            "formatter": "json",
            "stream": "ext://sys.stderr",
        }
    },
    "loggers": {
        "nipath": {"handlers": ["stderr"], "level": "INFO", "propagate": False},
        "uvicorn": {"handlers": ["stderr"], "level": "INFO", "propagate": False},
        "uvicorn.access": {"handlers": [], "level": "WARNING", "propagate": False},
    },
}


def main(argv: list[str] | None = None) -> int:
    """Parse the options and serve until stopped."""
    ap = argparse.ArgumentParser(prog="nipath serve", description="Run the nipath service.")
    ap.add_argument("--host", help="address to bind (NIPATH_HOST, default 127.0.0.1)")
    ap.add_argument("--port", type=int, help="port (NIPATH_PORT, default 8000)")
    ap.add_argument("--workers", type=int, help="planner processes (NIPATH_WORKERS)")
    args = ap.parse_args(argv)
    for name in ("host", "port", "workers"):
        value = getattr(args, name)
        if value is not None:
            os.environ[f"NIPATH_{name.upper()}"] = str(value)
    get_settings.cache_clear()
    cfg = get_settings()
    app = create_app(cfg)
    config = uvicorn.Config(
        app.state.asgi,
        host=cfg.host,
        port=cfg.port,
        log_config=LOG_CONFIG,
        access_log=False,
        # The pool answers what is left 503 after the drain time; the margin lets those
        # answers go out before uvicorn cancels the connections.
        timeout_graceful_shutdown=math.ceil(cfg.drain_timeout) + 5,
        # uvicorn answers 503 past this many connections and tasks: a flood of idle or
        # slow clients cannot exhaust file descriptors or memory.
        limit_concurrency=cfg.max_connections,
    )
    _Server(config, app).run()
    return 0


class _Server(uvicorn.Server):
    """uvicorn's server, telling the app when a stop signal arrives.

    uvicorn only looks at its stop flag once the app has started, and the app starts
    when its workers are ready: without this a SIGTERM during start-up (the workers
    compiling the kernels) would wait for them.
    """

    def __init__(self, config: uvicorn.Config, app: FastAPI) -> None:
        super().__init__(config)
        self._app = app

    def handle_exit(self, sig: int, frame: FrameType | None) -> None:
        super().handle_exit(sig, frame)
        begin_stop(self._app)


if __name__ == "__main__":
    sys.exit(main())
