"""controllers — actuators in the chains, CasADi-designed active damping, closed-loop checks (issue 5).

Public API::

    from controllers import JointActuator, PointActuator, plant, design, h2_design, closed_loop
"""
from .actuators import JointActuator, PointActuator, paper_point_actuators, prismatic_actuators
from .closedloop import closed_loop
from .design import Design, HarmonicLoads, design, min_damping_ratio, paper_loads, placement_controller
from .h2 import h2_design, lqr_gain
from .plant import Plant, locked_stiffness, paper_performance_points, plant

__all__ = ["JointActuator", "PointActuator", "paper_point_actuators", "prismatic_actuators", "closed_loop",
           "Design", "HarmonicLoads", "design", "min_damping_ratio", "paper_loads", "placement_controller",
           "h2_design", "lqr_gain", "Plant", "locked_stiffness", "paper_performance_points", "plant"]
