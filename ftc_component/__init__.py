"""Fault-tolerant thruster allocation and task-space control for the ODIN AUV."""

from .dynamics import OdinModel, thruster_config_matrix
from .errors import (
    AllocationError,
    ConfigurationError,
    FtcError,
    InfeasibleTaskError,
    KinematicSingularityError,
)
from .fault_detection import CurrentFaultDetector, FdiOutput
from .parameters import N_DOF, N_THRUSTERS, OdinParameters
from .reference_plant import ReferencePlant

__all__ = [
    "AllocationError",
    "ConfigurationError",
    "CurrentFaultDetector",
    "FdiOutput",
    "FtcError",
    "InfeasibleTaskError",
    "KinematicSingularityError",
    "N_DOF",
    "N_THRUSTERS",
    "OdinModel",
    "OdinParameters",
    "ReferencePlant",
    "thruster_config_matrix",
]
