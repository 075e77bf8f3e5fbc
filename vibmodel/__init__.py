"""vibmodel — small vibrations of a rigid solid hung by kinematic chains, in screw coordinates.

Stable public API::

    platform = vibmodel.load("platform.toml")            # or vibmodel.paper_platform(...)
    model = platform.model()                              # Model: reduced symmetric M, K
    modes = model.modes()                                 # Modes: eigenpulsations, shapes, blocks
    result = model.static([FX, FY, FZ, MX, MY, MZ])       # statics, chain wrenches, joint motions
    sys = vibmodel.statespace(model, inputs="wrench")     # control.StateSpace with named signals
    r = vibmodel.closed_form(model, vibmodel.paper_loads(4), t)   # exact response on the times t (s)
"""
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

__all__ = [
    "load", "loads", "dumps", "save", "paper_platform", "paper_loads", "closed_form", "hexapod_platform", "statespace", "PointLoad",
    "PointOutput", "Loads", "Platform", "Model", "Body", "Chain", "Bar", "Joint", "Material", "Section",
    "InputError", "MechanismError", "LockedError", "VibmodelError", "sweep", "monte_carlo", "transmissibility",
    "frequency_response",
]
__version__ = "0.1.0"
