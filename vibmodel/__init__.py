"""vibmodel — small vibrations of a rigid solid hung by kinematic chains, in screw coordinates.

Stable public API::

    platform = vibmodel.load("platform.toml")            # or vibmodel.paper_platform(...)
    model = platform.model()                              # Model: reduced symmetric M, K
    modes = model.modes()                                 # Modes: eigenpulsations, shapes, blocks
    result = model.static([FX, FY, FZ, MX, MY, MZ])       # statics, chain wrenches, joint motions
    sys = vibmodel.statespace(model, inputs="wrench")     # control.StateSpace with named signals
    r = vibmodel.closed_form(model, vibmodel.paper_loads(4), t)   # exact response on the times t (s)

The names are imported on first use (module ``__getattr__``, PEP 562): ``import vibmodel`` costs no
NumPy or SciPy import, so ``vibmodel --version`` starts as fast as the interpreter, and a command pays
only for the modules it uses (docs/architecture.md, "Imports inside functions").
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the static view of the lazy names below (mypy, IDEs); never runs
    from .analysis.calibration import calibrate
    from .analysis.frequency import frequency_response
    from .analysis.montecarlo import monte_carlo
    from .analysis.response import closed_form
    from .analysis.sweep import sweep
    from .analysis.transfer import transmissibility
    from .config import dumps, load, loads, save
    from .errors import InputError, LockedError, MechanismError, VibmodelError
    from .mechanics.bars import Bar, Material, Section
    from .mechanics.body import Body
    from .mechanics.chains import Chain
    from .mechanics.joints import Joint
    from .mechanics.platform import Model, Platform
    from .presets.hexapod import hexapod_platform
    from .presets.paper import paper_loads, paper_platform
    from .system import Loads, PointLoad, PointOutput, statespace

__version__ = "0.1.0"

#: public name → the module that defines it (imported on first access)
_LAZY = {
    "calibrate": ".analysis.calibration", "monte_carlo": ".analysis.montecarlo", "closed_form": ".analysis.response", "sweep": ".analysis.sweep",
    "transmissibility": ".analysis.transfer", "frequency_response": ".analysis.frequency",
    "dumps": ".config", "load": ".config", "loads": ".config", "save": ".config",
    "InputError": ".errors", "LockedError": ".errors", "MechanismError": ".errors", "VibmodelError": ".errors",
    "Bar": ".mechanics.bars", "Material": ".mechanics.bars", "Section": ".mechanics.bars",
    "Body": ".mechanics.body", "Chain": ".mechanics.chains", "Joint": ".mechanics.joints",
    "Model": ".mechanics.platform", "Platform": ".mechanics.platform",
    "hexapod_platform": ".presets.hexapod", "paper_loads": ".presets.paper", "paper_platform": ".presets.paper",
    "Loads": ".system", "PointLoad": ".system", "PointOutput": ".system", "statespace": ".system",
}
#: sub-packages reachable as attributes (``vibmodel.config.to_dict``) without an explicit import
_SUBMODULES = frozenset({"analysis", "cli", "commands", "config", "errors", "exporting", "io", "mechanics",
                         "presets", "report", "system"})

__all__ = [
    "load", "loads", "dumps", "save", "paper_platform", "paper_loads", "closed_form", "hexapod_platform", "statespace",
    "PointLoad", "PointOutput", "Loads", "Platform", "Model", "Body", "Chain", "Bar", "Joint", "Material", "Section",
    "InputError", "MechanismError", "LockedError", "VibmodelError", "sweep", "monte_carlo", "transmissibility",
    "frequency_response", "calibrate",
]


def __getattr__(name: str) -> Any:
    """Import the module of a public name (or a sub-package) on first access and cache the result."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | _SUBMODULES)
