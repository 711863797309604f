"""Any over-actuated vehicle: its validated description and Fossen's model of it (SPEC sec. 8).

- :mod:`.validation`: checks of the quantities (shapes, unit directions, definiteness);
- :mod:`.description`: :class:`Thruster` and :class:`Vehicle`, validated and frozen;
- :mod:`.configuration`: ``E`` (column i ``[d_i; r_i x d_i]``), its rank, the
  fault sets a vehicle tolerates;
- :mod:`.model`: ``M``, ``C(nu)``, ``D(nu)``, ``g(eta)`` and :class:`VehicleModel`.

Everything takes arrays; reading vehicle files is ``co_sim``'s job.
"""

from .configuration import (
    TASK_WITHOUT_ROLL_PITCH,
    configuration_rank,
    count_fault_sets,
    thruster_config_matrix,
    tolerable_fault_sets,
)
from .description import Thruster, Vehicle
from .model import VehicleModel

__all__ = [
    "TASK_WITHOUT_ROLL_PITCH",
    "Thruster",
    "Vehicle",
    "VehicleModel",
    "configuration_rank",
    "count_fault_sets",
    "thruster_config_matrix",
    "tolerable_fault_sets",
]
