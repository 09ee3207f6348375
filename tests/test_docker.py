"""Structural checks of the Dockerfile and compose file (no Docker engine runs here)."""

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def instructions():
    lines = (ROOT / "Dockerfile").read_text().replace("\\\n", " ").splitlines()
    return [line.strip() for line in lines if line.strip() and not line.startswith("#")]


def test_dockerfile_slim_nonroot_healthcheck_and_command():
    ins = instructions()
    assert ins[0].startswith("FROM python:3.11-slim")
    users = [i for i in ins if i.startswith("USER ")]
    assert users and users[-1] != "USER root"
    health = next(i for i in ins if i.startswith("HEALTHCHECK"))
    assert "/healthz" in health
    assert ins[-1] == 'CMD ["python", "-m", "service"]'
    # dependencies are installed before the code is copied
    first_install = next(k for k, i in enumerate(ins) if "pip install" in i)
    code_copy = next(k for k, i in enumerate(ins) if i.startswith("COPY nipath"))
    assert first_install < code_copy


def test_dockerfile_installs_exactly_the_lock_and_compiles_the_kernels_at_build():
    ins = instructions()
    runs = [i for i in ins if i.startswith("RUN ")]
    lock_copy = next(k for k, i in enumerate(ins) if i.startswith("COPY") and "uv.lock" in i)
    syncs = [k for k, i in enumerate(ins) if "uv sync" in i]
    assert syncs and lock_copy < syncs[0]
    for k in syncs:
        assert "--frozen" in ins[k]  # never re-resolved in the image
    # pip only bootstraps uv, at the hashes in the lock
    for i in runs:
        if "pip install" in i:
            assert "--require-hashes" in i and "uv-requirement" in i
    user = max(k for k, i in enumerate(ins) if i.startswith("USER "))
    warm = next(k for k, i in enumerate(ins) if "warm_up()" in i)
    assert warm < user  # compiled at build time, as root, then made readable
    assert "NUMBA_CACHE_DIR" in " ".join(ins) and "a+rX" in ins[warm]
    for path in ("pyproject.toml", "nipath", "service"):
        assert (ROOT / path).exists()


def test_compose_service_port_healthcheck_settings():
    doc = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    svc = doc["services"]["nipath"]
    assert svc["build"] == "."
    assert "8000:8000" in svc["ports"]
    assert "/healthz" in " ".join(svc["healthcheck"]["test"])
    env = svc["environment"]
    assert env["NIPATH_PORT"] == "8000" and env["NIPATH_HOST"] == "0.0.0.0"
    from service.config import Settings

    known = {f"NIPATH_{name.upper()}" for name in Settings.model_fields}
    assert set(env) <= known
    # docker stop waits longer than the service drains
    grace = int(str(svc["stop_grace_period"]).rstrip("s"))
    assert grace > float(env["NIPATH_DRAIN_TIMEOUT"])
