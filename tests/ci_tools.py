"""The one place that decides what a missing test tool means: skipped on a developer's machine, a
failure in CI (``CI=true``), so a test can never pass in CI without running. Also finds the shared test
material (fmusim source, SSP schemas) that is not in the repository.

Importable from every test module as ``ci_tools`` (tests/conftest.py puts ``tests/`` on ``sys.path``).
"""
from __future__ import annotations

import importlib
import os
import shutil
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[1]


def in_ci() -> bool:
    """True when the ``CI`` environment variable is set to a true value (as CI services do)."""
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def missing(what: str) -> None:
    """A tool the test needs is absent: fail in CI, skip otherwise."""
    if in_ci():
        pytest.fail(f"required tool missing in CI: {what}")
    pytest.skip(f"{what} not available")


def require_tool(name: str, path: str | None = None) -> str:
    """Path of an executable: ``path`` if it is a file, else ``shutil.which(name)``; :func:`missing` if neither."""
    exe = path if path and Path(path).is_file() else shutil.which(name)
    if not exe:
        missing(name)
    return str(exe)


def need_module(name: str) -> ModuleType:
    """The imported module ``name``; :func:`missing` when it cannot be imported."""
    try:
        return importlib.import_module(name)
    except ImportError:
        missing(f"Python module {name}")
        raise   # unreachable: missing() always raises


def shared_dir(marker: str = "third_party") -> Path:
    """The shared test material holding ``marker``: ``$VIBMODEL_SHARED``, ``<repo>/../shared`` (a clone
    next to it) or ``/work/shared`` (the workplace's fixed location, where a CI clone may sit anywhere)."""
    candidates = [os.environ.get("VIBMODEL_SHARED", ""), str(REPO.parent / "shared"), "/work/shared"]
    for c in candidates:
        if c and (Path(c) / marker).is_dir():
            return Path(c)
    return Path(candidates[1])
