"""Read uv.lock for the set-up scripts and the lock test (standard library only).

``python3 scripts/lock_tool.py uv-requirement`` prints a pip requirements file that pins
uv to the release the lock holds, with every hash the lock lists for it, so that
``pip install --require-hashes`` bootstraps exactly that uv.

``python3 scripts/lock_tool.py check`` exits 1, naming the difference, when uv.lock does
not match pyproject.toml's dependencies (a dependency added to one and not the other, or
a range the locked version falls outside).  ``uv lock --check`` says the same but needs
the registry; this needs nothing.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _canonical(name: str) -> str:
    """Return a distribution name as the lock spells it (PEP 503 normalised)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def load_lock(path: Path = ROOT / "uv.lock") -> dict[str, Any]:
    """Return the parsed lock file."""
    with path.open("rb") as f:
        return tomllib.load(f)


def uv_requirement(lock: dict[str, Any]) -> str:
    """Return a hash-pinned requirements line for the uv release in the lock."""
    (pkg,) = [p for p in lock["package"] if p["name"] == "uv"]
    hashes = [w["hash"] for w in pkg.get("wheels", [])]
    if "sdist" in pkg:
        hashes.append(pkg["sdist"]["hash"])
    opts = " ".join(f"--hash={h}" for h in hashes)
    return f"uv=={pkg['version']} {opts}\n"


def _requirement_names(specs: list[str]) -> dict[str, str]:
    """Map each requirement's canonical name to its text (extras and markers kept)."""
    out = {}
    for spec in specs:
        m = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", spec)
        if m is None:
            raise ValueError(f"cannot read requirement {spec!r}")
        out[_canonical(m.group(1))] = spec
    return out


def _locked_requirements(root: dict[str, Any]) -> dict[tuple[str | None, str], str]:
    """Return the lock's copy of the project's requirements: (extra, name) -> specifier."""
    meta = root.get("metadata", {})
    out: dict[tuple[str | None, str], str] = {}
    for req in meta.get("requires-dist", []):
        marker = req.get("marker", "")
        m = re.search(r"extra == '([^']+)'", marker)
        extra = m.group(1) if m else None
        out[(extra, _canonical(req["name"]))] = req.get("specifier", "")
    return out


def check(lock: dict[str, Any], project: dict[str, Any]) -> list[str]:
    """Return the differences between the lock and pyproject.toml (empty when they agree)."""
    proj = project["project"]
    wanted: dict[tuple[str | None, str], str] = {}
    for name, spec in _requirement_names(proj.get("dependencies", [])).items():
        wanted[(None, name)] = spec
    for extra, specs in proj.get("optional-dependencies", {}).items():
        for name, spec in _requirement_names(specs).items():
            wanted[(extra, name)] = spec
    roots = [p for p in lock["package"] if p["name"] == _canonical(proj["name"])]
    if not roots:
        return [f"uv.lock holds no package {proj['name']!r}"]
    locked = _locked_requirements(roots[0])
    problems = []
    for key in sorted(set(wanted) - set(locked), key=str):
        problems.append(f"in pyproject.toml, not in uv.lock: {key[1]} (extra {key[0]})")
    for key in sorted(set(locked) - set(wanted), key=str):
        problems.append(f"in uv.lock, not in pyproject.toml: {key[1]} (extra {key[0]})")
    for key in sorted(set(wanted) & set(locked), key=str):
        spec = re.sub(r"\s+", "", wanted[key][len(key[1]) :].split(";")[0])
        spec = re.sub(r"^\[[^\]]*\]", "", spec)  # extras of the dependency itself
        if spec != re.sub(r"\s+", "", locked[key]):
            problems.append(
                f"{key[1]}: pyproject.toml says {spec!r}, uv.lock was resolved for {locked[key]!r}"
            )
    versions = {p["name"] for p in lock["package"]}
    for _extra, name in wanted:
        if name not in versions:
            problems.append(f"{name} has no locked version")
    return problems


def main(argv: list[str]) -> int:
    """Run one command; see the module docstring."""
    lock = load_lock()
    if argv == ["uv-requirement"]:
        sys.stdout.write(uv_requirement(lock))
        return 0
    if argv == ["check"]:
        with (ROOT / "pyproject.toml").open("rb") as f:
            project = tomllib.load(f)
        problems = check(lock, project)
        for p in problems:
            sys.stderr.write(f"lock: {p}\n")
        if problems:
            sys.stderr.write("lock: run scripts/upgrade (or uv lock) and commit uv.lock\n")
        return 1 if problems else 0
    sys.stderr.write("usage: lock_tool.py uv-requirement | check\n")
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
