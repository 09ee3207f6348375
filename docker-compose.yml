services:
  nipath:
    build: .
    image: nipath:latest
    ports:
      - "8000:8000"
    environment:
      NIPATH_HOST: "0.0.0.0"
      NIPATH_PORT: "8000"
      NIPATH_WORKERS: "2"
      NIPATH_QUEUE_SIZE: "64"
      NIPATH_TIME_BUDGET: "30"
      NIPATH_DRAIN_TIMEOUT: "30"
      NIPATH_MAX_BODY_BYTES: "8388608"
      # NIPATH_API_KEYS: "change-me"      # then every route but health needs a bearer key
      # NIPATH_CORS_ORIGINS: "https://dispatch.example.com"
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request,sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status == 200 else 1)"]
      interval: 15s
      timeout: 3s
      retries: 3
      start_period: 20s
    # Longer than NIPATH_DRAIN_TIMEOUT: the plans in flight finish, or are answered 503.
    stop_grace_period: 40s
    restart: unless-stopped
