"""uv.lock pins what pyproject.toml asks for: a dependency added to one and not the other
fails here (scripts/setup, CI and the image all install from the lock)."""

from __future__ import annotations

import copy
import importlib.util
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("lock_tool", ROOT / "scripts" / "lock_tool.py")
assert _spec is not None and _spec.loader is not None
lock_tool = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lock_tool)


@pytest.fixture(scope="module")
def lock():
    return lock_tool.load_lock()


@pytest.fixture(scope="module")
def project():
    with (ROOT / "pyproject.toml").open("rb") as f:
        return tomllib.load(f)


def test_the_committed_lock_matches_pyproject(lock, project):
    assert lock_tool.check(lock, project) == []


def test_a_dependency_added_to_pyproject_only_is_caught(lock, project):
    p = copy.deepcopy(project)
    p["project"]["dependencies"].append("rich>=13")
    problems = lock_tool.check(lock, p)
    assert any("rich" in m and "not in uv.lock" in m for m in problems)


def test_a_dependency_dropped_from_pyproject_only_is_caught(lock, project):
    p = copy.deepcopy(project)
    p["project"]["optional-dependencies"]["dev"].remove("pytest>=8")
    problems = lock_tool.check(lock, p)
    assert any("pytest" in m and "not in pyproject.toml" in m for m in problems)


def test_a_changed_range_is_caught(lock, project):
    p = copy.deepcopy(project)
    deps = p["project"]["dependencies"]
    deps[deps.index("numpy>=1.26")] = "numpy>=1.27"
    assert any(m.startswith("numpy:") for m in lock_tool.check(lock, p))


def test_every_locked_package_has_hashes(lock):
    for pkg in lock["package"]:
        if pkg.get("source", {}).get("editable") or pkg.get("source", {}).get("virtual"):
            continue
        files = pkg.get("wheels", []) + ([pkg["sdist"]] if "sdist" in pkg else [])
        assert files, pkg["name"]
        assert all(f.get("hash", "").startswith("sha256:") for f in files), pkg["name"]


def test_the_installed_environment_is_the_lock(lock):
    # scripts/setup installs the lock exactly: what runs the tests is what CI pins.
    # (A package may be locked at two versions, one per Python range: numpy is.)
    pinned: dict[str, set[str]] = {}
    for p in lock["package"]:
        pinned.setdefault(p["name"], set()).add(p.get("version", ""))
    for name in ("numpy", "shapely", "fastapi", "mypy", "numba", "uv"):
        assert metadata.version(name) in pinned[name], name


def test_the_uv_bootstrap_pins_the_locked_release_with_its_hashes(lock):
    line = lock_tool.uv_requirement(lock)
    (uv,) = [p for p in lock["package"] if p["name"] == "uv"]
    assert line.startswith(f"uv=={uv['version']} ")
    assert line.count("--hash=sha256:") == len(uv["wheels"]) + ("sdist" in uv)
