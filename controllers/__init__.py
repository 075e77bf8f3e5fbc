"""controllers — actuators in the chains, CasADi-designed active damping, closed-loop checks.

Public API::

    from controllers import JointActuator, PointActuator, plant, design, h2_design, closed_loop
    from controllers import strut_plant, design_struts      # IFF / DVF / geophone on a platform's sprung struts
    from controllers import strut_design                   # CasADi structures on the struts' load cells / rates

Generic code: the platform's loads, actuator sites and output points come in as explicit objects
(``PointLoad``, ``PointActuator``, ``PointOutput``, ``Loads``); nothing here knows the paper's data.
"""
from .actuators import JointActuator, PointActuator, prismatic_actuators
from .closedloop import closed_loop
from .design import design
from .dynamic import placement_controller
from .h2 import h2_design, lqr_gain
from .iff import StrutDesign, design_struts
from .nlp import min_damping_ratio
from .plant import Plant, locked_stiffness, plant
from .result import Design
from .root_locus import RootLocus, root_locus
from .strut_casadi import strut_design
from .struts import StrutPlant, strut_plant

__all__ = ["JointActuator", "PointActuator", "prismatic_actuators", "closed_loop", "Design", "design",
           "min_damping_ratio", "placement_controller", "h2_design", "lqr_gain", "Plant", "locked_stiffness", "plant",
           "StrutPlant", "strut_plant", "StrutDesign", "design_struts", "strut_design", "RootLocus", "root_locus"]
