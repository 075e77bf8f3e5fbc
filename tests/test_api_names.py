"""Public names are unambiguous: no package of vibmodel exports a function named like one of its submodules.

``from vibmodel import loads`` must give the TOML-text loader, never a module (issue 11, item 5): with a
submodule of the same name, importing that submodule anywhere rebinds the package attribute.
"""
from __future__ import annotations

import importlib
import inspect
import pkgutil

import vibmodel


def packages():
    """vibmodel and every subpackage, imported."""
    out = [vibmodel]
    for info in pkgutil.walk_packages(vibmodel.__path__, "vibmodel."):
        module = importlib.import_module(info.name)
        if info.ispkg:
            out.append(module)
    return out


def test_no_function_shares_its_name_with_a_submodule():
    clashes = []
    for pkg in packages():
        submodules = {info.name for info in pkgutil.iter_modules(pkg.__path__)}
        exported = set(getattr(pkg, "__all__", ())) | {
            name for name, obj in vars(pkg).items() if inspect.isfunction(obj) or inspect.isclass(obj)}
        clashes += [f"{pkg.__name__}.{name}" for name in sorted(exported & submodules)]
    assert clashes == []


def test_top_level_functions_stay_functions_after_every_submodule_is_imported():
    packages()                       # imports every submodule of vibmodel
    for name in ("load", "loads", "dumps", "save", "statespace", "paper_platform", "paper_loads", "sweep",
                 "monte_carlo", "hexapod_platform"):
        assert inspect.isfunction(getattr(vibmodel, name)), name
    model = vibmodel.paper_platform().model()
    assert vibmodel.statespace(model).nstates == vibmodel.statespace(model).nstates == 12   # callable twice
    from vibmodel import loads
    assert not hasattr(loads, "paper_case")
    text = vibmodel.dumps(vibmodel.paper_platform())
    assert loads(text).model().dof == 6                  # the function: text in, platform out
