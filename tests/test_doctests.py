"""The ``Examples`` sections of the public docstrings run and print what they claim (doctest).

Every module of ``vibmodel``, ``fmu`` and ``controllers`` is collected, so examples that any team writes
run here too; a module without examples is not listed.
"""
from __future__ import annotations

import doctest
import importlib
import pkgutil

import numpy as np
import pytest

PACKAGES = ("vibmodel", "fmu", "controllers")


def modules_with_examples() -> list[str]:
    names = []
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        names.append(pkg_name)
        names += [info.name for info in pkgutil.walk_packages(pkg.__path__, pkg_name + ".")]
    finder = doctest.DocTestFinder()
    return [n for n in names if any(t.examples for t in finder.find(importlib.import_module(n)))]


MODULES = modules_with_examples()


def test_the_public_api_has_examples():
    for name in ("vibmodel.config.reading", "vibmodel.mechanics.platform", "vibmodel.mechanics.screws",
                 "vibmodel.system.state_space", "vibmodel.presets.paper", "vibmodel.analysis.sweep.execution",
                 "vibmodel.system.paths", "fmu", "controllers.design"):
        assert name in MODULES, name


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(name)
    with np.printoptions(legacy=False):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
                                 extraglobs={"np": np}, verbose=False, report=True)
    assert result.attempted > 0
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} failed (see the output)"
