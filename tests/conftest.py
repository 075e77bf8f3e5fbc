"""Shared test setup.

* ``tests/reference`` (the independent FE models) is importable as ``reference``.
* Hypothesis runs without its per-example deadline: speed is measured in benchmarks/, never asserted by
  tests (a loaded machine made the 200 ms default fail correct code).
* ``run_cli``: a fixture running ``vibmodel.cli.main(argv)`` in-process → ``(exit status, stdout, stderr)``.
* ``require_tool``: a fixture returning a function that gives the path of an external command; when it is
  missing the test is skipped on a developer's machine but FAILS in CI (``CI=true``), so a test whose tool
  is absent can never pass there without running.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Callable

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # makes `reference` importable

import ci_tools  # noqa: E402  (needs the sys.path entry above)
import pytest
from hypothesis import settings

from vibmodel.cli import main

settings.register_profile("vibmodel", deadline=None)
settings.load_profile("vibmodel")


@pytest.fixture
def require_tool() -> Callable[[str], str]:
    """``require_tool(name)`` → absolute path of the command ``name``; skip (fail in CI) when absent."""
    return ci_tools.require_tool


@pytest.fixture
def run_cli(capsys: pytest.CaptureFixture[str]) -> Callable[[list[str]], tuple[int, str, str]]:
    """``run_cli(argv)`` → ``(exit status, stdout, stderr)`` of the ``vibmodel`` command run in-process."""
    def run(argv: list[str]) -> tuple[int, str, str]:
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse exits on usage errors
            rc = exc.code if isinstance(exc.code, int) else 2
        out, err = capsys.readouterr()
        return rc, out, err
    return run
