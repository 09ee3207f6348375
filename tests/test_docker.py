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
