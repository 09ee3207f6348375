"""``python -m service [--host H] [--port P] [--workers N]``: run the service with uvicorn.

Command-line options override the ``NIPATH_*`` environment.  Logs are JSON lines on
stderr; SIGTERM / Ctrl-C stop accepting connections, finish the requests in flight,
then stop the workers.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys

import uvicorn

from service.config import get_settings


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
    uvicorn.run(
        "service.main:asgi_app",
        factory=True,
        host=cfg.host,
        port=cfg.port,
        log_config=LOG_CONFIG,
        access_log=False,
        timeout_graceful_shutdown=60,
        # uvicorn answers 503 past this many connections and tasks: a flood of idle or
        # slow clients cannot exhaust file descriptors or memory.
        limit_concurrency=cfg.max_connections,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
