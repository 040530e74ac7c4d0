"""spfp_core: the ROS-free library of spfp (synchronized closed path following).

Curves and the projection (4), path following outputs (5), the unicycle's and the manipulator's
controllers (6)-(14), synchronization constraints and tangential laws (16)-(27), plants and the embedded
simulator, the team session. SI units throughout.

May import numpy, pinocchio, yaml and mypy_extensions; never rclpy, ament or another spfp package
(tests/test_no_rclpy.py).
"""

from .errors import ConfigError, ControlError, ProjectionError, SpfpError
from .geometry.curve import ClosedCurve, Projection
from .geometry.parametric import Ellipse, Limacon, ParametricCurve
from .sync.constraints import Circle, Constraint, Line, Periodic, VelocityRatio
from .sync.tangential import SyncGains, VelocityProfile, position_sync, tangential_commands, velocity_sync

__all__ = [
    "Circle",
    "ClosedCurve",
    "ConfigError",
    "Constraint",
    "ControlError",
    "Ellipse",
    "Limacon",
    "Line",
    "ParametricCurve",
    "Periodic",
    "Projection",
    "ProjectionError",
    "SpfpError",
    "SyncGains",
    "VelocityProfile",
    "VelocityRatio",
    "position_sync",
    "tangential_commands",
    "velocity_sync",
]
