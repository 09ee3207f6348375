# nipath service: slim Python, the exact versions of uv.lock in their own layer,
# kernels compiled at build time, non-root, health-checked.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    NIPATH_HOST=0.0.0.0 \
    NIPATH_PORT=8000 \
    UV_PROJECT_ENVIRONMENT=/app/.venv \
    UV_NO_CACHE=1 \
    NUMBA_CACHE_DIR=/app/.numba-cache \
    PATH=/app/.venv/bin:$PATH

WORKDIR /app

# Dependencies first, so code changes do not reinstall them: uv at the lock's own
# release and hashes, then exactly the lock's service set (no dev, no bench).
COPY pyproject.toml uv.lock README.md ./
COPY scripts/lock_tool.py ./scripts/
RUN python scripts/lock_tool.py uv-requirement > /tmp/uv.txt \
    && pip install --no-cache-dir --require-hashes -r /tmp/uv.txt \
    && rm /tmp/uv.txt \
    && uv sync --frozen --no-install-project --extra service

COPY nipath ./nipath
COPY service ./service
# The project itself, then every kernel compiled into the cache, readable by the
# non-root user: a container is ready in seconds, not after a minute of compiling.
RUN uv sync --frozen --no-editable --extra service \
    && python -c "import nipath; nipath.warm_up()" \
    && chmod -R a+rX "$NUMBA_CACHE_DIR"

RUN useradd --create-home --uid 10001 nipath
USER nipath

EXPOSE 8000
HEALTHCHECK --interval=15s --timeout=3s --start-period=20s --retries=3 \
    CMD python -c "import urllib.request,sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status == 200 else 1)"

CMD ["python", "-m", "service"]
