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


def shared_third_party() -> Path:
    """``<repo>/../shared/third_party`` (next to the clone on CI machines)."""
    return REPO.parent / "shared" / "third_party"
