"""Tools the FMU tests need: skipped locally when missing, a failure in CI (``CI=true``).

The policy lives in ``tests/ci_tools.py``; this module adds what only the FMU tests use.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

from ci_tools import in_ci, missing, require_tool, shared_dir

import fmu

__all__ = ["in_ci", "missing", "require_tool", "shared_third_party", "compile_driver", "valgrind_run"]

HERE = Path(__file__).parent


def shared_third_party() -> Path:
    """``third_party`` of the shared test material (Reference-FMUs' fmusim source and its build script)."""
    return shared_dir("third_party") / "third_party"


def compile_driver(source: str, exe: Path) -> Path:
    """Compile the C driver ``tests/fmu/<source>`` against the shipped FMI headers with gcc into ``exe``."""
    cc = require_tool("gcc")
    subprocess.run([cc, "-O1", "-g", "-std=c99", "-I", str(fmu.fmi_headers_dir()), str(HERE / source),
                    "-o", str(exe), "-ldl"], check=True, capture_output=True, timeout=120)
    return exe


def valgrind_run(exe: Path, *args: str) -> subprocess.CompletedProcess:
    """``exe args`` under valgrind memcheck: any error or definite/indirect/possible leak exits 1."""
    valgrind = require_tool("valgrind")
    return subprocess.run([valgrind, "--error-exitcode=1", "--leak-check=full",
                           "--errors-for-leak-kinds=definite,indirect,possible", "-q", str(exe), *map(str, args)],
                          capture_output=True, text=True, timeout=280)
