"""vibmodel — small vibrations of a rigid solid hung by kinematic chains, in screw coordinates."""
from .presets.paper import paper_platform

__all__ = ["paper_platform"]
__version__ = "0.1.0"
