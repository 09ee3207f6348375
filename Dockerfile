# nipath service: slim Python, dependencies in their own layer, non-root, health-checked.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    NIPATH_HOST=0.0.0.0 \
    NIPATH_PORT=8000

WORKDIR /app

# Dependencies first, so code changes do not reinstall them.
COPY pyproject.toml README.md ./
RUN mkdir -p nipath service \
    && touch nipath/__init__.py service/__init__.py \
    && pip install --no-cache-dir '.[service]' \
    && pip uninstall -y nipath

COPY nipath ./nipath
COPY service ./service
RUN pip install --no-cache-dir --no-deps '.[service]'

RUN useradd --create-home --uid 10001 nipath
USER nipath

EXPOSE 8000
HEALTHCHECK --interval=15s --timeout=3s --start-period=20s --retries=3 \
    CMD python -c "import urllib.request,sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status == 200 else 1)"

CMD ["python", "-m", "service"]
