"""Any over-actuated vehicle: its validated description and Fossen's model of it (SPEC sec. 8).

- :mod:`.validation`: checks of the quantities (shapes, unit directions, definiteness);
- :mod:`.description`: :class:`Thruster` and :class:`Vehicle`, validated and frozen;
- :mod:`.configuration`: ``E`` (column i ``[d_i; r_i x d_i]``), its rank, the
  fault sets a vehicle tolerates;
- :mod:`.thruster_curve`: :class:`ThrusterCurve`, a thruster's measured command ->
  thrust and current table, its inverse with deadband compensation, a slew limiter;
- :mod:`.model`: ``M``, ``C(nu)``, ``D(nu)``, ``g(eta)`` and :class:`VehicleModel`;
- :mod:`.source_terms`: the model's terms as source of float literals, for the
  compiled fast paths (the controller's step, the Python plant's field);
- :mod:`.stability`: whether roll and pitch left unheld stay passively upright
  (stable at rest, and not tipped over by the thrusters' by-product moment);
- :mod:`.degradation`: the degradation order (:data:`DEGRADATION_ORDER`), as it
  applies to a vehicle, and the task each fault set leaves held
  (:func:`held_task_axes`).

Everything takes arrays; reading vehicle files is ``co_sim``'s job.
"""

from .configuration import (
    MAX_COUNTED_FAULT_SETS,
    TASK_WITHOUT_ROLL_PITCH,
    configuration_rank,
    count_fault_sets,
    counted_sizes,
    thruster_config_matrix,
    tolerable_fault_sets,
)
from .degradation import (
    DEGRADATION_ORDER,
    DegradationStep,
    HoldableFaultSet,
    count_holdable_fault_sets,
    degradation_order,
    degradation_steps,
    held_task_axes,
    held_task_axes_by_rank,
    holdable_fault_sets,
)
from .description import DEFAULT_LOST_CURRENT_FRACTION, Thruster, Vehicle
from .model import VehicleModel
from .stability import (
    MAX_TILT_LOAD,
    PASSIVE_STABILITY_MARGIN,
    PassiveStability,
    StaticTilt,
    passive_stability,
    passively_upright,
    restoring_stiffness,
    static_tilt,
)
from .thruster_curve import (
    MAX_CURVE_ROWS,
    MIN_CURVE_ROWS,
    ThrusterCurve,
    curve_commands,
    curve_currents,
    curve_thrusts,
    slew_limit,
)

__all__ = [
    "DEFAULT_LOST_CURRENT_FRACTION",
    "DEGRADATION_ORDER",
    "MAX_COUNTED_FAULT_SETS",
    "MAX_CURVE_ROWS",
    "MIN_CURVE_ROWS",
    "MAX_TILT_LOAD",
    "PASSIVE_STABILITY_MARGIN",
    "TASK_WITHOUT_ROLL_PITCH",
    "DegradationStep",
    "HoldableFaultSet",
    "PassiveStability",
    "StaticTilt",
    "Thruster",
    "ThrusterCurve",
    "Vehicle",
    "VehicleModel",
    "configuration_rank",
    "count_fault_sets",
    "counted_sizes",
    "curve_commands",
    "curve_currents",
    "curve_thrusts",
    "count_holdable_fault_sets",
    "degradation_order",
    "degradation_steps",
    "held_task_axes",
    "held_task_axes_by_rank",
    "holdable_fault_sets",
    "passive_stability",
    "passively_upright",
    "restoring_stiffness",
    "slew_limit",
    "static_tilt",
    "thruster_config_matrix",
    "tolerable_fault_sets",
]
