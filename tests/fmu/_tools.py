"""Tools a test needs: skipped locally when missing, a failure in CI (``CI=true``)."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def missing(what: str) -> None:
    """Fail in CI, skip otherwise."""
    if in_ci():
        pytest.fail(f"required tool missing in CI: {what}")
    pytest.skip(f"{what} not available")


def require_tool(name: str, path: str | None = None) -> str:
    """Path of an executable (``shutil.which(name)`` or the given path)."""
    exe = path if path and Path(path).is_file() else shutil.which(name)
    if not exe:
        missing(name)
    return str(exe)


def shared_dir() -> Path:
    """The project's shared test material (fmusim source, SSP schemas), which is not in the repository.

    Looked up in order: ``$VIBMODEL_SHARED``, ``<repo>/../shared`` (a clone next to it), ``/work/shared``
    (the workplace's fixed location, also on CI machines, where the clone may sit anywhere)."""
    candidates = [os.environ.get("VIBMODEL_SHARED", ""), str(REPO.parent / "shared"), "/work/shared"]
    for c in candidates:
        if c and (Path(c) / "third_party").is_dir():
            return Path(c)
    return Path(candidates[1])


def shared_third_party() -> Path:
    """``third_party`` of :func:`shared_dir` (Reference-FMUs' fmusim source and its build script)."""
    return shared_dir() / "third_party"
