"""The hung solid as a dynamic system: damping, named-signal state space, harmonic loads.

Built from a :class:`vibmodel.mechanics.platform.Model`; used by the analyses (responses, frequency
response, beating), the FMU bridge and the controllers.
"""
from .damping import Damping, DampingSpec, damping_matrix, modal_damping, modal_ratios, parse_damping
from .harmonic import InputLoad, Loads, Sinusoid, finite_number
from .state_space import OUTPUT_GROUPS, PointLoad, PointOutput, input_matrix, signal_units, statespace

__all__ = ["Damping", "DampingSpec", "damping_matrix", "modal_damping", "modal_ratios", "parse_damping", "InputLoad", "Loads",
           "Sinusoid", "finite_number", "OUTPUT_GROUPS", "PointLoad", "PointOutput", "input_matrix", "signal_units",
           "statespace"]
