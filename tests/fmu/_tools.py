"""Tools the FMU tests need: skipped locally when missing, a failure in CI (``CI=true``).

The policy lives in ``tests/ci_tools.py``; this module adds what only the FMU tests use.
"""
from __future__ import annotations

from pathlib import Path

from ci_tools import in_ci, missing, require_tool, shared_dir

__all__ = ["in_ci", "missing", "require_tool", "shared_third_party"]


def shared_third_party() -> Path:
    """``third_party`` of the shared test material (Reference-FMUs' fmusim source and its build script)."""
    return shared_dir("third_party") / "third_party"
