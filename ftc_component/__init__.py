"""Fault-tolerant thruster allocation and task-space control for the ODIN AUV.

The names below are imported from their modules on first use (PEP 562), so that
``import ftc_component.errors`` (every command line's error handling) does not pull
in numpy, the QP solver and the rest of the control block.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "allocation": (
        "AllocationResult",
        "WeightedPseudoinverse",
        "allocate_box_qp",
        "allocate_pinv",
        "allocate_redistributed",
        "held_task_axes",
        "tolerable_fault_sets",
    ),
    "controller": ("ControlOutput", "Gains", "TaskSpaceController"),
    "dynamics": ("OdinModel", "thruster_config_matrix"),
    "errors": (
        "AllocationError",
        "ConfigurationError",
        "FtcError",
        "InfeasibleTaskError",
        "KinematicSingularityError",
    ),
    "fault_detection": ("CurrentFaultDetector", "FdiOutput"),
    "parameters": ("N_DOF", "N_THRUSTERS", "OdinParameters"),
    "reference_plant": ("ReferencePlant",),
    "trajectory": ("CircleTrajectory", "HoldTrajectory", "Trajectory"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str):
    module = _MODULE_OF.get(name)
    if module is None:
        msg = f"module {__name__!r} has no attribute {name!r}"
        raise AttributeError(msg)
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
