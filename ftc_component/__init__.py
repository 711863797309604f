"""Fault-tolerant thruster allocation and task-space control for the ODIN AUV."""

from .allocation import (
    AllocationResult,
    WeightedPseudoinverse,
    allocate_box_qp,
    allocate_pinv,
    allocate_redistributed,
    held_task_axes,
    tolerable_fault_sets,
)
from .controller import ControlOutput, Gains, TaskSpaceController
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
from .trajectory import CircleTrajectory, HoldTrajectory, Trajectory

__all__ = [
    "AllocationError",
    "AllocationResult",
    "CircleTrajectory",
    "ControlOutput",
    "ConfigurationError",
    "CurrentFaultDetector",
    "FdiOutput",
    "FtcError",
    "Gains",
    "HoldTrajectory",
    "InfeasibleTaskError",
    "KinematicSingularityError",
    "N_DOF",
    "N_THRUSTERS",
    "OdinModel",
    "OdinParameters",
    "ReferencePlant",
    "TaskSpaceController",
    "Trajectory",
    "WeightedPseudoinverse",
    "allocate_box_qp",
    "allocate_pinv",
    "allocate_redistributed",
    "held_task_axes",
    "thruster_config_matrix",
    "tolerable_fault_sets",
]
